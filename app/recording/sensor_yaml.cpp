// cam0/ and imu0/sensor.yaml: what their keys say (T_BS, the camera, rate_hz, our stream origin).
#include <algorithm>
#include <map>

#include "app/recording/internal.h"
#include "app/recording/recording.h"
#include "app/recording/yaml_reader.h"
#include "net/limits.h"

namespace microsnap::app {

using namespace recording_detail;

namespace {

// A list of exactly `count` finite numbers, or why not.
std::optional<std::vector<double>> numberList(const YAML::Node& node, std::size_t count,
                                              std::string& why) {
  if (!node.IsSequence()) {
    why = "expected [" + std::to_string(count) + " numbers], got " + excerpt(valueText(node));
    return std::nullopt;
  }
  std::vector<double> numbers;
  for (const YAML::Node& item : node) {
    const std::optional<double> v = item.IsScalar() ? parseDouble(item.Scalar()) : std::nullopt;
    if (!v) {
      why = excerpt(valueText(item)) + " is not a finite number";
      return std::nullopt;
    }
    numbers.push_back(*v);
  }
  if (numbers.size() != count) {
    why = "expected " + std::to_string(count) + " numbers, got " + std::to_string(numbers.size());
    return std::nullopt;
  }
  return numbers;
}

struct YamlFile {
  const YamlMap& map;
  const std::string& path;
  std::vector<std::string>& problems;

  const YamlValue* find(const std::string& key) const {
    const auto it = map.find(key);
    return it == map.end() ? nullptr : &it->second;
  }
  void problem(const YamlValue& v, const std::string& key, const std::string& what) const {
    problems.push_back(at(path, v.line) + ": " + key + ": " + what);
  }
};

// T_BS's rotation; the identity (with a problem) unless it is a proper rotation.
cv::Matx33d rotationBS(const YamlFile& yaml) {
  if (const YamlValue* t = yaml.find("T_BS"); t && !t->node.IsMap() && !t->node.IsNull()) {
    yaml.problem(*t, "T_BS", "expected rows, cols and data under it; identity T_BS used");
    return cv::Matx33d::eye();
  }
  const YamlValue* data = yaml.find("T_BS.data");
  if (!data) return cv::Matx33d::eye();
  for (const char* dim : {"T_BS.rows", "T_BS.cols"}) {
    const YamlValue* v = yaml.find(dim);
    if (v && valueText(v->node) != "4") {
      yaml.problem(*v, dim,
                   "expected 4, got " + excerpt(valueText(v->node)) + "; identity T_BS used");
      return cv::Matx33d::eye();
    }
  }
  std::string why;
  const std::optional<std::vector<double>> m = numberList(data->node, 16, why);
  if (!m) {
    yaml.problem(*data, "T_BS.data", why + "; identity T_BS used");
    return cv::Matx33d::eye();
  }
  const cv::Matx33d R((*m)[0], (*m)[1], (*m)[2], (*m)[4], (*m)[5], (*m)[6], (*m)[8], (*m)[9],
                      (*m)[10]);
  if (!isRotation(R)) {
    yaml.problem(*data, "T_BS.data", "rotation part is not a rotation; identity T_BS used");
    return cv::Matx33d::eye();
  }
  return R;
}

// microsnap_origin_ns and microsnap_start_wxyz: both or neither; a bad one is
// ignored with a problem (the replay then starts from the identity).
void readStreamOrigin(const YamlFile& yaml, CameraInfo& camera) {
  const YamlValue* origin = yaml.find("microsnap_origin_ns");
  const YamlValue* start = yaml.find("microsnap_start_wxyz");
  if (!origin && !start) return;
  if (!origin || !start) {
    const YamlValue& v = origin ? *origin : *start;
    yaml.problem(v, origin ? "microsnap_origin_ns" : "microsnap_start_wxyz",
                 "needs its partner key; ignored");
    return;
  }
  std::string why;
  const std::optional<std::int64_t> t = parseTimestamp(valueText(origin->node), why);
  if (!t) {
    yaml.problem(*origin, "microsnap_origin_ns", why + "; ignored");
    return;
  }
  const std::optional<std::vector<double>> q = numberList(start->node, 4, why);
  if (!q) {
    yaml.problem(*start, "microsnap_start_wxyz", why + "; ignored");
    return;
  }
  const double norm =
      std::sqrt((*q)[0] * (*q)[0] + (*q)[1] * (*q)[1] + (*q)[2] * (*q)[2] + (*q)[3] * (*q)[3]);
  if (std::abs(norm - 1.0) > 1e-6) {
    yaml.problem(*start, "microsnap_start_wxyz", "is not a unit quaternion; ignored");
    return;
  }
  camera.origin_ns = *t;
  camera.originLine = origin->line;
  camera.start = {(*q)[0], (*q)[1], (*q)[2], (*q)[3]};
}

// rate_hz, bounded by what such a sensor can stream (1e300 Hz once made replay spin).
double rateHz(const YamlFile& yaml, double max_hz) {
  const YamlValue* v = yaml.find("rate_hz");
  if (!v) return 0;
  const std::optional<double> rate = parseDouble(valueText(v->node));
  if (!rate || *rate <= 0 || *rate > max_hz) {
    yaml.problem(
        *v, "rate_hz",
        excerpt(valueText(v->node)) + " is not a rate in (0, " + seconds(max_hz) + "] Hz; ignored");
    return 0;
  }
  return *rate;
}

// A value the camera cannot do without: missing or bad ones make the recording unusable.
std::vector<double> requiredList(const YamlFile& yaml, const std::string& key, std::size_t count,
                                 const char* form) {
  const YamlValue* v = yaml.find(key);
  if (!v) throw RecordingError(yaml.path + ": no '" + key + ": " + form + "'");
  std::string why;
  const std::optional<std::vector<double>> list = numberList(v->node, count, why);
  if (!list) throw RecordingError(at(yaml.path, v->line) + ": " + key + ": " + why);
  return *list;
}

void readResolution(const YamlFile& yaml, CameraInfo& camera) {
  const std::vector<double> wh = requiredList(yaml, "resolution", 2, "[width, height]");
  constexpr double kMaxSide_px = net::kMaxImageSide_px;
  for (const double side : wh) {
    if (side < 1 || side > kMaxSide_px || side != std::floor(side)) {
      const YamlValue& v = *yaml.find("resolution");
      throw RecordingError(at(yaml.path, v.line) + ": resolution " + excerpt(valueText(v.node)) +
                           " is not two whole numbers in 1.." +
                           std::to_string(static_cast<int>(kMaxSide_px)));
    }
  }
  camera.width = static_cast<int>(wh[0]);
  camera.height = static_cast<int>(wh[1]);
}

void readIntrinsics(const YamlFile& yaml, CameraInfo& camera) {
  if (const YamlValue* model = yaml.find("camera_model");
      model && valueText(model->node) != "pinhole") {
    throw RecordingError(at(yaml.path, model->line) + ": camera_model " +
                         excerpt(valueText(model->node)) + " is not supported (pinhole only)");
  }
  const std::vector<double> k = requiredList(yaml, "intrinsics", 4, "[fu, fv, cu, cv]");
  if (const std::string why =
          net::cameraProblem(camera.width, camera.height, k[0], k[1], k[2], k[3]);
      !why.empty()) {
    throw RecordingError(at(yaml.path, yaml.find("intrinsics")->line) + ": intrinsics: " + why);
  }
  camera.fx = k[0];
  camera.fy = k[1];
  camera.cx = k[2];
  camera.cy = k[3];
}

void readDistortion(const YamlFile& yaml, CameraInfo& camera) {
  const YamlValue* model = yaml.find("distortion_model");
  if (!model || valueText(model->node) == "none") return;
  if (const std::string name = valueText(model->node);
      name != "radial-tangential" && name != "radtan") {
    yaml.problem(*model, "distortion_model", excerpt(name) + " is not supported; ignored");
    return;
  }
  const YamlValue* coefficients = yaml.find("distortion_coefficients");
  std::string why = "missing";
  const std::optional<std::vector<double>> d =
      coefficients ? numberList(coefficients->node, 4, why) : std::nullopt;
  if (!d) {
    yaml.problem(coefficients ? *coefficients : *model, "distortion_coefficients",
                 why + "; distortion ignored");
    return;
  }
  std::array<double, 4> k{};
  std::copy(d->begin(), d->end(), k.begin());
  if (const std::string bad = net::cameraProblem(camera.width, camera.height, camera.fx, camera.fy,
                                                 camera.cx, camera.cy, &k);
      !bad.empty()) {
    // No lens has such coefficients; undistorting by them would make a different picture.
    throw RecordingError(at(yaml.path, coefficients->line) + ": distortion_coefficients: " + bad);
  }
  camera.radtan = true;
  camera.distortion = k;
}

}  // namespace

CameraInfo parseCameraYaml(std::string_view text, const std::string& path,
                           std::vector<std::string>& problems) {
  const YamlMap map = readYaml(text, path, problems);
  const YamlFile yaml{map, path, problems};
  CameraInfo camera;
  readResolution(yaml, camera);
  readIntrinsics(yaml, camera);
  readDistortion(yaml, camera);
  camera.rate_hz = rateHz(yaml, net::kMaxFrameRate_hz);
  camera.R_BS = rotationBS(yaml);
  readStreamOrigin(yaml, camera);
  return camera;
}

ImuInfo parseImuYaml(std::string_view text, const std::string& path,
                     std::vector<std::string>& problems) {
  YamlMap map;
  try {
    map = readYaml(text, path, problems);
  } catch (const RecordingError& e) {
    // The frames remain replayable, and the gyro with them.
    problems.push_back(std::string(e.what()) +
                       "; IMU assumed aligned with the body (identity T_BS)");
    return ImuInfo{};
  }
  const YamlFile yaml{map, path, problems};
  return ImuInfo{rateHz(yaml, net::kMaxGyroRate_hz), rotationBS(yaml)};
}

cv::Matx33d imuToCamera(const cv::Matx33d& R_BS_cam, const cv::Matx33d& R_BS_imu) {
  if (R_BS_cam == R_BS_imu) return cv::Matx33d::eye();
  return R_BS_cam.t() * R_BS_imu;
}

}  // namespace microsnap::app
