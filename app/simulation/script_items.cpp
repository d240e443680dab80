#include "app/simulation/script_items.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "app/simulation/experiment.h"
#include "app/report/statistics.h"

namespace microsnap::app {

ScriptItems::ScriptItems(const std::string& path) : ScriptItems(loadScript(path)) {}

ScriptItems::ScriptItems(HeadlessScript script) : world_(script) {}

std::optional<net::StreamItem> ScriptItems::next() {
  if (!helloDone_) {
    helloDone_ = true;
    net::Hello h;
    copyIntrinsics(world_.camera(), h);
    h.frameRate_hz = script().fps;
    h.gyroRate_hz = script().gyro.rate_hz;
    h.origin_ns = kScriptEpoch_ns;  // frame 0, where the script's start orientation holds
    const Eigen::Quaterniond q = graph::toQuaternion(world_.start());
    h.start = {q.w(), q.x(), q.y(), q.z()};
    h.name = "headless script";
    return net::HelloItem{h, script().path};
  }
  if (pending_) {
    net::FrameItem f = std::move(*pending_);
    pending_.reset();
    return f;
  }
  net::GyroItem batch;
  while (auto step = world_.next()) {
    ++position_;
    for (const graph::GyroSample& g : step->gyro) {
      batch.readings.push_back(
          {g.t_ns + kScriptEpoch_ns, {g.rate_rad_s.x(), g.rate_rad_s.y(), g.rate_rad_s.z()}});
    }
    if (step->dropped) {
      ++dropped_;  // the script's own link loss: its gyro goes with the next frame
      continue;
    }
    last_s_ = step->t_s;
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat view = world_.render(step->t_s);
    render_ms_ = msSince(t0);
    net::FrameItem f;
    f.frameId = static_cast<std::uint32_t>(step->k);
    f.capture_ns = kScriptEpoch_ns + std::llround(step->t_s * 1e9);
    // A script without a JPEG round trip is handed on losslessly.
    if (script().jpegQuality > 0) {
      cv::imencode(".jpg", view, f.bytes, {cv::IMWRITE_JPEG_QUALITY, script().jpegQuality});
    } else {
      cv::imencode(".png", view, f.bytes);
    }
    if (batch.readings.empty()) return f;
    pending_ = std::move(f);
    gyroReadings_ += static_cast<std::int64_t>(batch.readings.size());
    return batch;
  }
  gyroReadings_ += static_cast<std::int64_t>(batch.readings.size());
  if (!batch.readings.empty()) return batch;
  if (endDone_) return std::nullopt;
  endDone_ = true;
  return net::EndItem{"end of script"};
}

void ScriptItems::rewind() {
  world_.restart();
  helloDone_ = endDone_ = false;
  position_ = 0;
  dropped_ = 0;
  gyroReadings_ = 0;
  last_s_ = 0;
  pending_.reset();
}

double ScriptItems::secondsOf(std::int64_t capture_ns) const {
  const double fps = script().fps;
  return static_cast<double>(
             std::llround(1e-9 * static_cast<double>(capture_ns - kScriptEpoch_ns) * fps)) /
         fps;
}

std::size_t ScriptItems::frames() const {
  return static_cast<std::size_t>(world_.frames());
}

std::vector<std::string> ScriptItems::status() const {
  return {
      std::to_string(dropped_) + " frames lost by the script's link",
      "true view yaw " +
          std::to_string(static_cast<int>(std::lround(world_.motion().yawTurned_deg(last_s_)))) +
          " deg turned"};
}

std::optional<PipelineParams> ScriptItems::params() const {
  return pipelineParamsOf(script());
}

std::optional<TargetPlan> ScriptItems::targets() const {
  return targetPlanOf(script());
}

std::optional<FrameTruth> ScriptItems::truthAt(std::int64_t capture_ns) const {
  const double t_s = secondsOf(capture_ns);
  return FrameTruth{world_.motion().orientationAt(t_s), world_.motion().yawTurned_deg(t_s),
                    world_.motion().positionAt_m(t_s), script().roomRadius_m};
}

std::unique_ptr<ItemSource> openItems(const std::string& path, double start_s,
                                      const std::string& cameraFile, bool withoutGyro) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return std::make_unique<RecordingItems>(Recording::open(path, cameraFile), start_s,
                                            withoutGyro);
  }
  if (!std::filesystem::exists(path, ec)) {
    throw std::runtime_error("'" + path + "': no such file or folder");
  }
  if (!cameraFile.empty() || withoutGyro) {
    throw std::runtime_error("'" + path + "' is a script, which brings its own camera and gyro: "
                             "--camera and --no-gyro are for recordings");
  }
  return std::make_unique<ScriptItems>(path);
}

}  // namespace microsnap::app
