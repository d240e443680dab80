#include "app/send.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <random>
#include <thread>

#include "app/cli.h"
#include "app/recording/recording.h"
#include "app/script.h"
#include "app/scripted_camera.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;

// What a source is, before the first frame.
struct SourceInfo {
  features::PinholeCamera camera;  // at the source's own size
  bool radtan = false;
  std::array<double, 4> distortion{};
  double frameRate_hz = 0;
  double gyroRate_hz = 0;
  std::array<double, 4> start{1, 0, 0, 0};  // w x y z at origin_ns
  std::optional<std::int64_t> origin_ns;    // source clock; unset: the first frame's time
  bool keepSize = false;                    // the script's camera is the truth: no resize
  int quality = 90;
  bool paced = true;  // false: frames come when they come (a live camera)
};

struct SourceFrame {
  std::int64_t t_ns = 0;               // source clock
  cv::Mat image;                       // any depth/channels; empty when `bytes` is set
  std::vector<std::uint8_t> bytes;     // pass through unchanged (already stream-ready JPEG)
  std::vector<net::GyroReading> gyro;  // readings since the previous frame, up to t_ns
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  [[nodiscard]] virtual SourceInfo info() const = 0;
  // The next frame; nullopt at the end.  Skips (and reports) what it cannot read.
  virtual std::optional<SourceFrame> next(SendReport& report) = 0;
};

features::PinholeCamera cameraFromFov(int width, int height, double hfov_deg) {
  return features::PinholeCamera::fromHorizontalFov(width, height, hfov_deg);
}

// The panorama virtual camera driven by a headless script: the same frames,
// drops and gyro readings as `microsnap headless` makes of that script.
class ScriptSource : public FrameSource {
 public:
  explicit ScriptSource(const std::string& path) : script_(loadScript(path)), world_(script_) {}

  [[nodiscard]] SourceInfo info() const override {
    SourceInfo i;
    i.camera = world_.camera();
    i.frameRate_hz = script_.fps;
    i.gyroRate_hz = script_.gyro.rate_hz;
    const Eigen::Quaterniond q = graph::toQuaternion(world_.start());
    i.start = {q.w(), q.x(), q.y(), q.z()};
    i.keepSize = true;
    i.quality = script_.jpegQuality > 0 ? script_.jpegQuality : 90;
    return i;
  }

  std::optional<SourceFrame> next(SendReport& report) override {
    while (auto step = world_.next()) {
      for (const graph::GyroSample& g : step->gyro) {
        pendingGyro_.push_back({g.t_ns, {g.rate_rad_s.x(), g.rate_rad_s.y(), g.rate_rad_s.z()}});
      }
      if (step->dropped) {
        ++report.skipped;  // the script's own frame loss: its gyro goes with the next frame
        continue;
      }
      SourceFrame f;
      f.t_ns = static_cast<std::int64_t>(std::llround(step->t_s * 1e9));
      f.image = world_.render(step->t_s);
      f.gyro = std::move(pendingGyro_);
      pendingGyro_.clear();
      return f;
    }
    return std::nullopt;
  }

 private:
  HeadlessScript script_;
  ScriptedCamera world_;
  std::vector<net::GyroReading> pendingGyro_;
};

// A camera (index or URL) or a video file through cv::VideoCapture.
class CaptureSource : public FrameSource {
 public:
  CaptureSource(const std::string& location, bool camera, const SendConfig& config)
      : live_(camera), config_(config) {
    int index = -1;
    const bool numeric =
        camera && !location.empty() && std::all_of(location.begin(), location.end(), ::isdigit);
    if (numeric) index = std::stoi(location);
    const bool opened = numeric ? capture_.open(index) : capture_.open(location);
    if (!opened || !capture_.isOpened()) {
      throw std::runtime_error(std::string("cannot open ") + (camera ? "camera '" : "video '") +
                               location + "'");
    }
    const double fileFps = capture_.get(cv::CAP_PROP_FPS);
    fps_ = config.fps > 0 ? config.fps : (fileFps > 0 && fileFps < 1000 ? fileFps : 24.0);
    // The first frame tells the source's size (the properties may not, before a read).
    if (!read(first_)) {
      throw std::runtime_error(std::string(camera ? "camera '" : "video '") + location +
                               "' gives no frame");
    }
    size_ = first_.size();
  }

  [[nodiscard]] SourceInfo info() const override {
    SourceInfo i;
    i.camera = cameraFromFov(size_.width, size_.height, config_.hfov_deg);
    i.frameRate_hz = fps_;
    i.paced = !live_;
    return i;
  }

  std::optional<SourceFrame> next(SendReport& report) override {
    SourceFrame f;
    if (!first_.empty()) {
      f.image = std::move(first_);
      first_.release();
    } else if (!read(f.image)) {
      if (live_) report.problems.push_back("the camera stopped delivering frames");
      return std::nullopt;
    }
    f.t_ns =
        live_
            ? std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
                  .count()
            : static_cast<std::int64_t>(std::llround(k_ * 1e9 / fps_));
    ++k_;
    return f;
  }

 private:
  bool read(cv::Mat& image) {
    for (int tries = 0; tries < 3; ++tries) {
      if (capture_.read(image) && !image.empty()) return true;
      if (!live_) return false;  // end of the file
    }
    return false;
  }

  cv::VideoCapture capture_;
  bool live_;
  const SendConfig& config_;
  double fps_ = 24;
  std::int64_t k_ = 0;
  cv::Mat first_;  // read at construction, sent first
  cv::Size size_;  // the source's
};

// Image files of a folder, in name order.
class ImageFolderSource : public FrameSource {
 public:
  ImageFolderSource(const std::string& dir, const SendConfig& config) : config_(config) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) {
      throw std::runtime_error("image folder '" + dir + "' is not a folder");
    }
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (e.is_regular_file() &&
          (ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".pgm" || ext == ".bmp" ||
           ext == ".tif" || ext == ".tiff")) {
        files_.push_back(e.path().string());
      }
    }
    std::sort(files_.begin(), files_.end());
    if (files_.empty()) throw std::runtime_error("image folder '" + dir + "' has no images");
    fps_ = config.fps > 0 ? config.fps : 24.0;
    // The folder's camera is the first readable image's (later ones of
    // another size are resized to it, said once).
    for (const std::string& f : files_) {
      const cv::Mat m = cv::imread(f, cv::IMREAD_UNCHANGED);
      if (!m.empty()) {
        size_ = m.size();
        break;
      }
    }
    if (size_.empty()) throw std::runtime_error("image folder '" + dir + "' has no readable image");
  }

  [[nodiscard]] SourceInfo info() const override {
    SourceInfo i;
    i.camera = cameraFromFov(size_.width, size_.height, config_.hfov_deg);
    i.frameRate_hz = fps_;
    return i;
  }

  std::optional<SourceFrame> next(SendReport& report) override {
    while (i_ < files_.size()) {
      const std::size_t i = i_++;
      SourceFrame f;
      f.image = cv::imread(files_[i], cv::IMREAD_UNCHANGED);
      if (f.image.empty()) {
        report.problems.push_back(files_[i] + ": not a readable image; skipped");
        ++report.skipped;
        continue;
      }
      if (f.image.size() != size_ && !saidResized_) {
        saidResized_ = true;
        report.problems.push_back(files_[i] + ": " + std::to_string(f.image.cols) + "x" +
                                  std::to_string(f.image.rows) + ", not the folder's " +
                                  std::to_string(size_.width) + "x" +
                                  std::to_string(size_.height) +
                                  " (its first image's): such images are resized to it");
      }
      f.t_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(i) * 1e9 / fps_));
      return f;
    }
    return std::nullopt;
  }

 private:
  const SendConfig& config_;
  std::vector<std::string> files_;
  std::size_t i_ = 0;
  double fps_ = 24;
  cv::Size size_;
  bool saidResized_ = false;
};

bool isStreamJpeg(const std::vector<std::uint8_t>& bytes, int width, int height) {
  if (bytes.size() < 3 || bytes[0] != 0xFF || bytes[1] != 0xD8) return false;
  const cv::Mat m = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  return !m.empty() && m.channels() == 1 && m.depth() == CV_8U && m.cols == width &&
         m.rows == height;
}

// An EuRoC/ASL recording: its frames at their timestamps, its gyro between them.
class RecordingSource : public FrameSource {
 public:
  RecordingSource(const std::string& dir, const SendConfig& config)
      : recording_(Recording::open(dir)), config_(config) {
    if (recording_.frames().empty()) {
      throw std::runtime_error("recording '" + dir + "' has no readable frame rows");
    }
  }

  [[nodiscard]] SourceInfo info() const override {
    const CameraInfo& c = recording_.camera();
    SourceInfo i;
    i.camera.width = c.width;
    i.camera.height = c.height;
    i.camera.fx = c.fx;
    i.camera.fy = c.fy;
    i.camera.cx = c.cx;
    i.camera.cy = c.cy;
    i.radtan = c.radtan;
    i.distortion = c.distortion;
    i.frameRate_hz = config_.fps > 0 ? config_.fps : c.rate_hz;
    i.gyroRate_hz = recording_.hasGyro() ? recording_.gyroRate_hz() : 0.0;
    i.origin_ns = c.origin_ns;
    i.start = c.start;
    return i;
  }

  [[nodiscard]] const Recording& recording() const { return recording_; }
  // The stream's size: frames already of it, gray JPEG, pass through unchanged.
  void setStreamSize(const cv::Size& out) { out_ = out; }

  std::optional<SourceFrame> next(SendReport& report) override {
    while (i_ < recording_.frames().size()) {
      const FrameEntry& e = recording_.frames()[i_++];
      SourceFrame f;
      f.t_ns = e.t_ns;
      const auto& gyro = recording_.gyro();
      while (g_ < gyro.size() && gyro[g_].t_ns <= e.t_ns) {
        const Eigen::Vector3d& w = gyro[g_].rate_rad_s;
        f.gyro.push_back({gyro[g_].t_ns, {w.x(), w.y(), w.z()}});
        ++g_;
      }
      std::string error;
      auto bytes = recording_.readFrame(i_ - 1, &error);
      if (!bytes) {
        report.problems.push_back(error + "; skipped");
        ++report.skipped;
        pendingGyro_.insert(pendingGyro_.end(), f.gyro.begin(), f.gyro.end());
        continue;
      }
      f.gyro.insert(f.gyro.begin(), pendingGyro_.begin(), pendingGyro_.end());
      pendingGyro_.clear();
      if (isStreamJpeg(*bytes, out_.width, out_.height)) {
        f.bytes = std::move(*bytes);  // our own recording: the bytes as they came
      } else {
        f.image = cv::imdecode(*bytes, cv::IMREAD_UNCHANGED);
        if (f.image.empty()) {
          report.problems.push_back(e.file + ": not a decodable image; skipped");
          ++report.skipped;
          continue;
        }
      }
      return f;
    }
    return std::nullopt;
  }

 private:
  Recording recording_;
  const SendConfig& config_;
  cv::Size out_;
  std::size_t i_ = 0, g_ = 0;
  std::vector<net::GyroReading> pendingGyro_;
};

std::unique_ptr<FrameSource> openSource(const SendConfig& c) {
  switch (c.source) {
    case SendConfig::Source::Script:
      return std::make_unique<ScriptSource>(c.location);
    case SendConfig::Source::Camera:
      return std::make_unique<CaptureSource>(c.location, true, c);
    case SendConfig::Source::Video:
      return std::make_unique<CaptureSource>(c.location, false, c);
    case SendConfig::Source::Images:
      return std::make_unique<ImageFolderSource>(c.location, c);
    case SendConfig::Source::Recording:
      return std::make_unique<RecordingSource>(c.location, c);
  }
  throw std::logic_error("unknown source");
}

cv::Mat toGray8(const cv::Mat& image) {
  cv::Mat gray = image;
  if (gray.channels() == 3) {
    cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
  } else if (gray.channels() == 4) {
    cv::cvtColor(gray, gray, cv::COLOR_BGRA2GRAY);
  }
  if (gray.depth() == CV_16U) {
    gray.convertTo(gray, CV_8U, 1.0 / 257.0);
  } else if (gray.depth() != CV_8U) {
    cv::normalize(gray, gray, 0, 255, cv::NORM_MINMAX, CV_8U);
  }
  return gray;
}

// The hello for the stream size: intrinsics scaled with the image.
net::Hello helloFor(const SourceInfo& s, const cv::Size& out, const SendConfig& c,
                    std::int64_t origin_ns) {
  net::Hello h;
  h.width = static_cast<std::uint16_t>(out.width);
  h.height = static_cast<std::uint16_t>(out.height);
  const double sx = static_cast<double>(out.width) / s.camera.width;
  const double sy = static_cast<double>(out.height) / s.camera.height;
  h.fx = s.camera.fx * sx;
  h.fy = s.camera.fy * sy;
  // Pixel centres at integers: x' = (x + 0.5) sx - 0.5.
  h.cx = (s.camera.cx + 0.5) * sx - 0.5;
  h.cy = (s.camera.cy + 0.5) * sy - 0.5;
  h.radtan = s.radtan;  // in normalised coordinates: unchanged by the resize
  h.distortion = s.distortion;
  h.frameRate_hz = s.frameRate_hz;
  h.gyroRate_hz = s.gyroRate_hz;
  h.origin_ns = origin_ns;
  h.start = s.start;
  h.name = c.name.substr(0, net::kMaxNameBytes);
  return h;
}

}  // namespace

cv::Size streamSize(const cv::Size& source, const SendConfig& config) {
  if (config.width > 0 && config.height > 0) return {config.width, config.height};
  const double scale = std::min({1.0, static_cast<double>(SendConfig::kFitWidth) / source.width,
                                 static_cast<double>(SendConfig::kFitHeight) / source.height});
  return {std::max(16, static_cast<int>(std::lround(source.width * scale))),
          std::max(16, static_cast<int>(std::lround(source.height * scale)))};
}

SendReport runSend(const SendConfig& config, net::Sender* sender,
                   const std::function<void(const SendReport&)>& progress) {
  std::unique_ptr<FrameSource> source = openSource(config);
  std::unique_ptr<net::Sender> own;
  if (!sender) {
    own = std::make_unique<net::Sender>(config.host, config.port, config.key);
    sender = own.get();
  }
  const SourceInfo info = source->info();
  const cv::Size native(info.camera.width, info.camera.height);
  const cv::Size out = info.keepSize ? native : streamSize(native, config);
  if (auto* r = dynamic_cast<RecordingSource*>(source.get())) r->setStreamSize(out);
  const int quality = config.quality > 0 ? config.quality : info.quality;
  SendReport report;
  report.hasGyro = info.gyroRate_hz > 0;
  const double aspectIn = static_cast<double>(native.width) / native.height;
  const double aspectOut = static_cast<double>(out.width) / out.height;
  if (std::abs(aspectOut / aspectIn - 1.0) > 0.01) {
    report.problems.push_back("--size " + std::to_string(out.width) + "x" +
                              std::to_string(out.height) + " stretches the source's " +
                              std::to_string(native.width) + "x" + std::to_string(native.height) +
                              " (fx and fy are scaled apart to match)");
  }

  // Fragments leave spread over a quarter of the frame interval, not in one
  // burst: gentler on socket buffers and access points, 10 ms of latency at 24 fps.
  const double interval_s =
      info.frameRate_hz > 0 ? 1.0 / (info.frameRate_hz * (info.paced ? config.speed : 1.0)) : 0.0;
  const auto spread = std::chrono::nanoseconds(static_cast<std::int64_t>(0.25e9 * interval_s));
  const auto wallStart = Clock::now();
  std::optional<std::int64_t> firstSource_ns;
  std::int64_t shift_ns = 0;  // source clock -> sender clock
  net::Hello hello;
  auto lastHello = wallStart;
  std::vector<std::uint8_t> jpeg;
  while (config.maxFrames <= 0 || report.frames < config.maxFrames) {
    std::optional<SourceFrame> f = source->next(report);
    if (!f) break;
    if (!firstSource_ns) {
      firstSource_ns = f->t_ns;
      // A paced source's clock starts anywhere; it is moved onto ours.  A live
      // camera is stamped with our clock already.
      shift_ns = info.paced ? net::Sender::now_ns() - f->t_ns : 0;
      hello = helloFor(info, out, config, info.origin_ns.value_or(f->t_ns) + shift_ns);
      sender->hello(hello);
    }
    if (info.paced) {
      const auto due =
          wallStart + std::chrono::nanoseconds(static_cast<std::int64_t>(
                          static_cast<double>(f->t_ns - *firstSource_ns) / config.speed));
      std::this_thread::sleep_until(due);
    }
    if (Clock::now() - lastHello >= std::chrono::duration<double>(config.heartbeat_s)) {
      sender->hello(hello);
      lastHello = Clock::now();
    }
    if (!f->gyro.empty()) {
      for (net::GyroReading& r : f->gyro) r.t_ns += shift_ns;
      sender->gyro(f->gyro);
      report.gyro += static_cast<std::int64_t>(f->gyro.size());
    }
    if (f->bytes.empty()) {
      cv::Mat gray = toGray8(f->image);
      if (gray.size() != out) cv::resize(gray, gray, out, 0, 0, cv::INTER_AREA);
      cv::imencode(".jpg", gray, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality});
    } else {
      jpeg = std::move(f->bytes);
    }
    sender->frame(jpeg, f->t_ns + shift_ns, spread);
    ++report.frames;
    report.net = sender->stats();
    report.seconds = std::chrono::duration<double>(Clock::now() - wallStart).count();
    if (progress) progress(report);
  }
  if (!firstSource_ns) report.problems.push_back("the source gave no frames");
  sender->bye();
  report.net = sender->stats();
  report.seconds = std::chrono::duration<double>(Clock::now() - wallStart).count();
  return report;
}

}  // namespace microsnap::app
