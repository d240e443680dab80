// RecordingWriter and the sensor.yaml it writes: a killed process leaves a readable recording.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "app/recording/internal.h"
#include "app/recording/recording.h"

namespace microsnap::app {

using namespace recording_detail;

namespace {

namespace fs = std::filesystem;

std::string systemError(const std::string& path, const char* what) {
  return path + ": " + what + ": " + std::strerror(errno);
}

// Written under a temporary name and renamed into place, so a reader never sees half a file.
void writeFileAtomically(const fs::path& path, std::span<const std::uint8_t> bytes) {
  // Appended rather than "." + name: GCC 12 warns falsely (-Wrestrict) on that in this file.
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp";
  const fs::path tmp = path.parent_path() / name;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw RecordingError(systemError(tmp.string(), "cannot create"));
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !written) {
    throw RecordingError(systemError(tmp.string(), "cannot write"));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw RecordingError(systemError(path.string(), "cannot rename into place"));
  }
}

void writeTextAtomically(const fs::path& path, const std::string& text) {
  writeFileAtomically(path, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

std::string fullPrecision(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string yamlList(std::initializer_list<double> values) {
  std::string out = "[";
  for (const double v : values) out += (out.size() > 1 ? ", " : "") + fullPrecision(v);
  return out + "]";
}

std::string transformYaml(const cv::Matx33d& R) {
  std::string out =
      "# Sensor extrinsics wrt. the body-frame (rotation only; no translation).\n"
      "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 3; ++r) {
    out += (r ? ",\n         " : "") + fullPrecision(R(r, 0)) + ", " + fullPrecision(R(r, 1)) +
           ", " + fullPrecision(R(r, 2)) + ", 0.0";
  }
  return out + ",\n         0.0, 0.0, 0.0, 1.0]\n";
}

std::string cameraYaml(const CameraInfo& c) {
  std::string out = "%YAML:1.0\nsensor_type: camera\ncomment: microsnap recording\n\n" +
                    transformYaml(c.R_BS) + "\n";
  if (c.rate_hz > 0) out += "rate_hz: " + fullPrecision(c.rate_hz) + "\n";
  out += "resolution: [" + std::to_string(c.width) + ", " + std::to_string(c.height) + "]\n";
  out += "camera_model: pinhole\nintrinsics: " + yamlList({c.fx, c.fy, c.cx, c.cy}) +
         " #fu, fv, cu, cv\n";
  if (c.origin_ns) {
    out += "microsnap_origin_ns: " + std::to_string(*c.origin_ns) + "\n";
    out += "microsnap_start_wxyz: " + yamlList({c.start[0], c.start[1], c.start[2], c.start[3]}) +
           "\n";
  }
  if (!c.radtan) return out + "distortion_model: none\n";
  const auto& d = c.distortion;
  return out + "distortion_model: radial-tangential\ndistortion_coefficients: " +
         yamlList({d[0], d[1], d[2], d[3]}) + "\n";
}

std::string imuYaml(double rate_hz, const cv::Matx33d& R_BS) {
  return "%YAML:1.0\nsensor_type: imu\ncomment: microsnap recording (gyro only)\n\n" +
         transformYaml(R_BS) + "rate_hz: " + fullPrecision(rate_hz) + "\n";
}

void checkCamera(const CameraInfo& c) {
  const bool finite = std::isfinite(c.fx) && std::isfinite(c.fy) && std::isfinite(c.cx) &&
                      std::isfinite(c.cy) && std::isfinite(c.rate_hz);
  if (c.width < 1 || c.height < 1 || !finite || c.fx <= 0 || c.fy <= 0 || c.rate_hz < 0 ||
      !isRotation(c.R_BS)) {
    // Refused here rather than written: the reader would refuse or ignore them later.
    throw std::invalid_argument(
        "RecordingWriter: camera needs a size, positive focal lengths, a rate >= 0 and a "
        "rotation R_BS");
  }
}

bool plainExtension(std::string_view ext) {
  return !ext.empty() && ext.size() <= 8 && std::all_of(ext.begin(), ext.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c));
  });
}

void checkTimestamp(const char* what, std::int64_t t_ns, std::int64_t last_ns) {
  if (t_ns <= 0 || t_ns <= last_ns) {
    throw std::invalid_argument(std::string("RecordingWriter: ") + what + " timestamp " +
                                std::to_string(t_ns) + " must be positive and after " +
                                std::to_string(last_ns));
  }
}

// Makes what was written survive a power cut too, not only a killed process.
bool fsyncPath(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  return synced;
}

}  // namespace

void RecordingWriter::FileCloser::operator()(std::FILE* f) const {
  std::fclose(f);
}

RecordingWriter::RecordingWriter(const std::string& dir, const CameraInfo& camera,
                                 double gyroRate_hz) {
  checkCamera(camera);
  if (!(gyroRate_hz >= 0) || !std::isfinite(gyroRate_hz)) {
    throw std::invalid_argument("RecordingWriter: gyro rate must be a number >= 0");
  }
  const fs::path root(dir);
  for (const fs::path& existing :
       {root / "cam0" / "data.csv", root / "mav0" / "cam0" / "data.csv"}) {
    std::error_code ec;
    if (fs::exists(existing, ec) || ec) {
      throw RecordingError(existing.string() + ": a recording is already here; not overwriting it");
    }
  }
  hasGyro_ = gyroRate_hz > 0;
  root_ = root.string();
  cam0_ = (root / "cam0").string();
  camCsvPath_ = cam0_ + "/data.csv";
  std::error_code ec;
  fs::create_directories(root / "cam0" / "data", ec);
  if (hasGyro_) fs::create_directories(root / "imu0", ec);
  if (ec) throw RecordingError(dir + ": cannot create folders: " + ec.message());
  writeTextAtomically(root / "cam0" / "sensor.yaml", cameraYaml(camera));
  if (hasGyro_) {
    writeTextAtomically(root / "imu0" / "sensor.yaml", imuYaml(gyroRate_hz, camera.R_BS));
  }
  camCsv_ = createCsv(camCsvPath_, kCameraHeader);
  if (hasGyro_) {
    imuCsvPath_ = (root / "imu0" / "data.csv").string();
    imuCsv_ = createCsv(imuCsvPath_, kImuHeader);
  }
}

RecordingWriter::~RecordingWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // A destructor must not throw; whoever needs to know calls close() first.
  }
}

RecordingWriter::File RecordingWriter::createCsv(const std::string& path, const char* header) {
  // "x": exclusive, so a recording that appeared since the check is not truncated either.
  File file(std::fopen(path.c_str(), "wx"));
  if (!file) throw RecordingError(systemError(path, "cannot create"));
  appendRow(file, path, (std::string(header) + "\n").c_str());
  return file;
}

void RecordingWriter::appendRow(const File& file, const std::string& path, const char* row) {
  if (std::fputs(row, file.get()) < 0 || std::fflush(file.get()) != 0) {
    throw RecordingError(systemError(path, "cannot write"));
  }
}

void RecordingWriter::addFrame(std::int64_t t_ns, std::span<const std::uint8_t> bytes,
                               std::string_view extension) {
  if (closed_) throw std::logic_error("RecordingWriter::addFrame after close()");
  checkTimestamp("frame", t_ns, lastFrame_ns_);
  if (!plainExtension(extension)) {
    throw std::invalid_argument("RecordingWriter: extension " + excerpt(extension) +
                                " is not 1..8 letters or digits");
  }
  const std::string name = std::to_string(t_ns) + "." + std::string(extension);
  // The image first: a row is only ever written for an image that is complete on disk.
  writeFileAtomically(fs::path(cam0_) / "data" / name, bytes);
  appendRow(camCsv_, camCsvPath_, (std::to_string(t_ns) + "," + name + "\n").c_str());
  lastFrame_ns_ = t_ns;
  ++framesWritten_;
}

void RecordingWriter::addGyro(std::int64_t t_ns, const Eigen::Vector3d& rate_rad_s) {
  if (closed_) throw std::logic_error("RecordingWriter::addGyro after close()");
  if (!hasGyro_) throw std::logic_error("RecordingWriter::addGyro: opened with no gyro (rate 0)");
  checkTimestamp("gyro", t_ns, lastGyro_ns_);
  if (!rate_rad_s.allFinite()) {
    throw std::invalid_argument("RecordingWriter: gyro rate at " + std::to_string(t_ns) +
                                " is not finite");
  }
  const std::string row = std::to_string(t_ns) + "," + fullPrecision(rate_rad_s.x()) + "," +
                          fullPrecision(rate_rad_s.y()) + "," + fullPrecision(rate_rad_s.z()) +
                          ",0,0,0\n";
  appendRow(imuCsv_, imuCsvPath_, row.c_str());
  lastGyro_ns_ = t_ns;
  ++gyroWritten_;
}

void RecordingWriter::addTruth(std::int64_t t_ns, const Eigen::Quaterniond& bodyToWorld) {
  if (closed_) throw std::logic_error("RecordingWriter::addTruth after close()");
  checkTimestamp("truth", t_ns, lastTruth_ns_);
  if (!bodyToWorld.coeffs().allFinite() || std::abs(bodyToWorld.norm() - 1.0) > 1e-6) {
    throw std::invalid_argument("RecordingWriter: true orientation at " + std::to_string(t_ns) +
                                " is not a unit quaternion");
  }
  if (!truthCsv_) {
    const fs::path dir = fs::path(root_) / "state_groundtruth_estimate0";
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw RecordingError(dir.string() + ": cannot create: " + ec.message());
    truthCsvPath_ = (dir / "data.csv").string();
    truthCsv_ = createCsv(truthCsvPath_, kTruthHeaderWritten);
  }
  const Eigen::Quaterniond& q = bodyToWorld;
  const std::string row = std::to_string(t_ns) + ",0,0,0," + fullPrecision(q.w()) + "," +
                          fullPrecision(q.x()) + "," + fullPrecision(q.y()) + "," +
                          fullPrecision(q.z()) + "\n";
  appendRow(truthCsv_, truthCsvPath_, row.c_str());
  lastTruth_ns_ = t_ns;
}

void RecordingWriter::close() {
  if (closed_) return;
  closed_ = true;
  std::string failure;
  const auto finish = [&](File& file, const std::string& path) {
    if (!file) return;
    const bool synced = std::fflush(file.get()) == 0 && ::fsync(::fileno(file.get())) == 0;
    const bool closed = std::fclose(file.release()) == 0;
    if ((!synced || !closed) && failure.empty()) failure = systemError(path, "cannot sync");
  };
  finish(camCsv_, camCsvPath_);
  finish(imuCsv_, imuCsvPath_);
  finish(truthCsv_, truthCsvPath_);
  // The renamed images' directory entries, so their rows never point at nothing after a crash.
  if (!fsyncPath(fs::path(cam0_) / "data") && failure.empty()) {
    failure = systemError(cam0_ + "/data", "cannot sync");
  }
  if (!failure.empty()) throw RecordingError(failure);
}

}  // namespace microsnap::app
