// Recording: a recording's files opened, checked and held for replay.
#include <filesystem>

#include "app/recording/internal.h"
#include "app/recording/recording.h"
#include "net/file_read.h"
#include "net/limits.h"

namespace microsnap::app {

using namespace recording_detail;

namespace {

namespace fs = std::filesystem;

// What a recording's files may weigh: a csv far larger than any sequence's, an
// image far larger than a 4096x4096 PNG (and a sensor.yaml: internal.h).
constexpr std::size_t kMaxCsvBytes = std::size_t{1} << 30;
constexpr std::size_t kMaxImageBytes = std::size_t{64} << 20;

}  // namespace

Recording Recording::open(const std::string& dir) {
  const fs::path base = fs::absolute(dir).lexically_normal();
  std::error_code ec;
  fs::path root = base;
  if (!fs::exists(base / "cam0" / "data.csv", ec) && fs::exists(base / "mav0" / "cam0", ec)) {
    root = base / "mav0";
  }
  Recording recording;
  recording.root_ = root.string();
  recording.readCamera((root / "cam0").string());
  recording.readImu((root / "imu0").string());
  return recording;
}

void Recording::readCamera(const std::string& cam0) {
  const std::string yamlPath = cam0 + "/sensor.yaml";
  const std::string csvPath = cam0 + "/data.csv";
  const net::FileRead csv = net::readRegularFile(csvPath, kMaxCsvBytes);
  if (!csv.bytes) throw RecordingError(csvPath + ": " + csv.why);
  const net::FileRead yaml = net::readRegularFile(yamlPath, kMaxYamlBytes);
  if (!yaml.bytes) {
    throw RecordingError(yamlPath + ": " + yaml.why + " (it holds the camera's intrinsics)");
  }
  camera_ = parseCameraYaml(*yaml.bytes, yamlPath, problems_);
  for (FrameEntry& f : parseCameraCsv(*csv.bytes, csvPath, problems_)) {
    std::error_code ec;
    if (fs::is_regular_file(f.file, ec)) {
      frames_.push_back(std::move(f));
    } else {
      problems_.push_back(at(csvPath, f.line) + ": image " + excerpt(f.file, 300) +
                          " is missing or not a file; line skipped");
    }
  }
  if (frames_.empty()) problems_.push_back(csvPath + ": no frames to replay");
  if (camera_.origin_ns && !frames_.empty() &&
      !(near(*camera_.origin_ns, frames_.front().t_ns) &&
        near(*camera_.origin_ns, frames_.back().t_ns))) {
    // INT64_MAX once left every gyro reading "before the origin": a still camera, silently.
    problems_.push_back(at(yamlPath, camera_.originLine) + ": microsnap_origin_ns " +
                        std::to_string(*camera_.origin_ns) +
                        " is more than a day from the recording's frames; ignored (the replay "
                        "starts at the identity with the first frame)");
    camera_.origin_ns.reset();
    camera_.start = {1, 0, 0, 0};
  }
}

void Recording::readImu(const std::string& imu0) {
  const std::string csvPath = imu0 + "/data.csv";
  const std::string yamlPath = imu0 + "/sensor.yaml";
  std::error_code ec;
  if (!fs::exists(csvPath, ec)) {
    notes_.push_back(csvPath + ": absent; the recording has no gyro");
    return;
  }
  const net::FileRead csv = net::readRegularFile(csvPath, kMaxCsvBytes);
  if (!csv.bytes) {
    problems_.push_back(csvPath + ": " + csv.why + "; no gyro");
    return;
  }
  ImuInfo imu;
  if (const net::FileRead yaml = net::readRegularFile(yamlPath, kMaxYamlBytes); yaml.bytes) {
    imu = parseImuYaml(*yaml.bytes, yamlPath, problems_);
  } else if (yaml.refusal == net::FileRefusal::Missing) {
    notes_.push_back(yamlPath + ": missing; IMU assumed aligned with the body (identity T_BS)");
  } else {
    problems_.push_back(yamlPath + ": " + yaml.why +
                        "; IMU assumed aligned with the body (identity T_BS)");
  }
  try {
    gyro_ = parseImuCsv(*csv.bytes, csvPath, problems_);
  } catch (const RecordingError& e) {
    problems_.push_back(std::string(e.what()) + "; no gyro");  // the frames remain replayable
    return;
  }
  const cv::Matx33d R = imuToCamera(camera_.R_BS, imu.R_BS);
  if (R != cv::Matx33d::eye()) {  // skipped for the identity: keeps even -0.0 bit-exact
    Eigen::Matrix3d R_CI;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_CI(r, c) = R(r, c);
    }
    for (GyroEntry& g : gyro_) g.rate_rad_s = R_CI * g.rate_rad_s;
  }
  gyroRate_hz_ = imu.rate_hz;
  if (gyroRate_hz_ == 0 && gyro_.size() > 1) {
    const double mean_hz = 1e9 * static_cast<double>(gyro_.size() - 1) /
                           static_cast<double>(gyro_.back().t_ns - gyro_.front().t_ns);
    if (net::rateProblem(mean_hz, net::kMaxGyroRate_hz).empty()) {
      gyroRate_hz_ = mean_hz;
    } else {
      problems_.push_back(csvPath + ": readings come at " + seconds(mean_hz) +
                          " Hz on average, which no gyroscope streams; no gyro");
      gyro_.clear();
    }
  }
}

std::optional<std::vector<std::uint8_t>> Recording::readFrame(std::size_t i,
                                                              std::string* error) const {
  if (i >= frames_.size()) {
    if (error) {
      *error = root_ + ": frame " + std::to_string(i) + " out of range (" +
               std::to_string(frames_.size()) + " frames)";
    }
    return std::nullopt;
  }
  const net::FileRead image = net::readRegularFile(frames_[i].file, kMaxImageBytes);
  if (!image.bytes) {
    if (error) *error = frames_[i].file + ": " + image.why;
    return std::nullopt;
  }
  return std::vector<std::uint8_t>(image.bytes->begin(), image.bytes->end());
}

}  // namespace microsnap::app
