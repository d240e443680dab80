// cam0/ and imu0/sensor.yaml: the flat YAML that EuRoC writes, and what its keys say.
#include <algorithm>
#include <map>

#include "app/recording/internal.h"
#include "app/recording/recording.h"
#include "net/limits.h"

namespace microsnap::app {

using namespace recording_detail;

namespace {

// The flat subset of YAML that EuRoC sensor files use: "key: value" at the top, one level of
// nested keys (stored as "parent.key"), and [flow, sequences] that may span lines.
struct YamlValue {
  std::string text;
  int line = 0;
};
using YamlMap = std::map<std::string, YamlValue>;

// The line without its comment: '#' at the start or after a blank, outside quoted scalars (a
// quote opens one only where a value starts, so "cam0's" in plain text is just a letter).
std::string_view stripComment(std::string_view line) {
  char quote = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    const bool afterBlank = i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t';
    if (quote) {
      if (c == quote) quote = 0;
    } else if ((c == '"' || c == '\'') &&
               (afterBlank || line[i - 1] == '[' || line[i - 1] == ',')) {
      quote = c;
    } else if (c == '#' && afterBlank) {
      return line.substr(0, i);
    }
  }
  return line;
}

std::string_view unquote(std::string_view s) {
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front()) {
    return s.substr(1, s.size() - 2);
  }
  return s;
}

class YamlReader {
 public:
  YamlReader(const std::string& path, std::vector<std::string>& problems)
      : path_(path), problems_(problems) {}

  YamlMap read(std::string_view text) {
    int number = 0;
    while (!text.empty()) {
      const std::size_t eol = text.find('\n');
      readLine(text.substr(0, eol), ++number);
      text.remove_prefix(eol == std::string_view::npos ? text.size() : eol + 1);
    }
    if (open_) problem(open_->line, "'[' is not closed; " + excerpt(openKey_) + " ignored");
    return std::move(map_);
  }

 private:
  void problem(int line, const std::string& what) {
    problems_.push_back(at(path_, line) + ": " + what);
  }

  void readLine(std::string_view raw, int number) {
    const std::string_view line = stripComment(raw);
    const std::string_view content = trim(line);
    const std::size_t indent = line.find_first_not_of(" \t");
    if (open_ && indent == 0 && content.find(':') != std::string_view::npos) {  // a new key
      problem(open_->line, "'[' is not closed before line " + std::to_string(number) + "; " +
                               excerpt(openKey_) + " ignored");
      open_.reset();
    }
    if (open_) return continueSequence(content);
    if (content.empty() || content.front() == '%' || content == "---" || content == "...") return;
    std::size_t colon = content.find(": ");
    if (colon == std::string_view::npos && content.back() == ':') colon = content.size() - 1;
    if (colon == std::string_view::npos || colon == 0) {
      return problem(number, "expected 'key: value', got " + excerpt(content) + "; line ignored");
    }
    const std::string_view key = trim(content.substr(0, colon));
    std::string_view value = trim(content.substr(colon + 1));
    if (value.starts_with("!!") && value.find(' ') == std::string_view::npos) value = {};  // tag
    value = unquote(value);
    if (indent == 0) {
      parent_ = value.empty() ? std::string(key) : std::string();
      store(std::string(key), value, number);
    } else if (parent_.empty()) {
      problem(number, "unexpected indentation before " + excerpt(key) + "; line ignored");
    } else {
      store(parent_ + "." + std::string(key), value, number);
    }
  }

  void store(const std::string& key, std::string_view value, int number) {
    if (value.starts_with('[') && value.find(']') == std::string_view::npos) {
      open_ = YamlValue{std::string(value), number};
      openKey_ = key;
      return;
    }
    if (map_.count(key)) problem(number, excerpt(key) + " repeated; the later value is used");
    map_[key] = YamlValue{std::string(value), number};
  }

  void continueSequence(std::string_view content) {
    open_->text += ' ';
    open_->text += content;
    if (content.find(']') == std::string_view::npos) return;
    const YamlValue value = std::move(*open_);
    open_.reset();
    store(openKey_, value.text, value.line);
  }

  const std::string& path_;
  std::vector<std::string>& problems_;
  YamlMap map_;
  std::string parent_;             // the top-level key whose nested keys follow, if any
  std::optional<YamlValue> open_;  // a '[' sequence still waiting for its ']'
  std::string openKey_;
};

// "[a, b, c]" as exactly `count` finite numbers, or why not.
std::optional<std::vector<double>> numberList(std::string_view text, std::size_t count,
                                              std::string& why) {
  text = trim(text);
  if (text.size() < 2 || text.front() != '[' || text.back() != ']') {
    why = "expected [" + std::to_string(count) + " numbers], got " + excerpt(text);
    return std::nullopt;
  }
  std::vector<double> numbers;
  for (const std::string_view field : splitFields(text.substr(1, text.size() - 2))) {
    const std::optional<double> v = parseDouble(field);
    if (!v) {
      why = excerpt(field) + " is not a finite number";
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
  const YamlValue* data = yaml.find("T_BS.data");
  if (!data) return cv::Matx33d::eye();
  for (const char* dim : {"T_BS.rows", "T_BS.cols"}) {
    const YamlValue* v = yaml.find(dim);
    if (v && v->text != "4") {
      yaml.problem(*v, dim, "expected 4, got " + excerpt(v->text) + "; identity T_BS used");
      return cv::Matx33d::eye();
    }
  }
  std::string why;
  const std::optional<std::vector<double>> m = numberList(data->text, 16, why);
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
  const std::optional<std::int64_t> t = parseTimestamp(origin->text, why);
  if (!t) {
    yaml.problem(*origin, "microsnap_origin_ns", why + "; ignored");
    return;
  }
  const std::optional<std::vector<double>> q = numberList(start->text, 4, why);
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
  const std::optional<double> rate = parseDouble(v->text);
  if (!rate || *rate <= 0 || *rate > max_hz) {
    yaml.problem(*v, "rate_hz",
                 excerpt(v->text) + " is not a rate in (0, " + seconds(max_hz) + "] Hz; ignored");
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
  const std::optional<std::vector<double>> list = numberList(v->text, count, why);
  if (!list) throw RecordingError(at(yaml.path, v->line) + ": " + key + ": " + why);
  return *list;
}

void readResolution(const YamlFile& yaml, CameraInfo& camera) {
  const std::vector<double> wh = requiredList(yaml, "resolution", 2, "[width, height]");
  constexpr double kMaxSide_px = net::kMaxImageSide_px;
  for (const double side : wh) {
    if (side < 1 || side > kMaxSide_px || side != std::floor(side)) {
      const YamlValue& v = *yaml.find("resolution");
      throw RecordingError(at(yaml.path, v.line) + ": resolution " + excerpt(v.text) +
                           " is not two whole numbers in 1.." +
                           std::to_string(static_cast<int>(kMaxSide_px)));
    }
  }
  camera.width = static_cast<int>(wh[0]);
  camera.height = static_cast<int>(wh[1]);
}

void readIntrinsics(const YamlFile& yaml, CameraInfo& camera) {
  if (const YamlValue* model = yaml.find("camera_model"); model && model->text != "pinhole") {
    throw RecordingError(at(yaml.path, model->line) + ": camera_model " + excerpt(model->text) +
                         " is not supported (pinhole only)");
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
  if (!model || model->text == "none") return;
  if (model->text != "radial-tangential" && model->text != "radtan") {
    yaml.problem(*model, "distortion_model", excerpt(model->text) + " is not supported; ignored");
    return;
  }
  const YamlValue* coefficients = yaml.find("distortion_coefficients");
  std::string why = "missing";
  const std::optional<std::vector<double>> d =
      coefficients ? numberList(coefficients->text, 4, why) : std::nullopt;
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
  const YamlMap map = YamlReader(path, problems).read(text);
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
  const YamlMap map = YamlReader(path, problems).read(text);
  const YamlFile yaml{map, path, problems};
  return ImuInfo{rateHz(yaml, net::kMaxGyroRate_hz), rotationBS(yaml)};
}

cv::Matx33d imuToCamera(const cv::Matx33d& R_BS_cam, const cv::Matx33d& R_BS_imu) {
  if (R_BS_cam == R_BS_imu) return cv::Matx33d::eye();
  return R_BS_cam.t() * R_BS_imu;
}

}  // namespace microsnap::app
