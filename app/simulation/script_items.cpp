#include "app/simulation/script_items.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "app/report/statistics.h"
#include "app/simulation/experiment.h"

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
  while (auto step = takeStep()) {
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
    net::FrameItem f;
    f.frameId = static_cast<std::uint32_t>(step->k);
    f.capture_ns = kScriptEpoch_ns + std::llround(step->t_s * 1e9);
    f.bytes = std::move(coded_->bytes);
    render_ms_ = coded_->render_ms;
    renderAhead();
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

ScriptItems::Coded ScriptItems::code(double t_s) const {
  Coded c;
  const auto t0 = std::chrono::steady_clock::now();
  const cv::Mat view = world_.render(t_s);
  c.render_ms = msSince(t0);
  // A script without a JPEG round trip is handed on losslessly.
  if (script().jpegQuality > 0) {
    cv::imencode(".jpg", view, c.bytes, {cv::IMWRITE_JPEG_QUALITY, script().jpegQuality});
  } else {
    cv::imencode(".png", view, c.bytes);
  }
  return c;
}

std::optional<ScriptedCamera::Step> ScriptItems::takeStep() {
  std::optional<ScriptedCamera::Step> step;
  coded_.reset();
  if (ahead_) {
    step = std::move(ahead_);
    ahead_.reset();
    if (aheadCoded_.valid()) coded_ = aheadCoded_.get();
  } else {
    step = world_.next();
  }
  if (step && !step->dropped && !coded_) coded_ = code(step->t_s);
  return step;
}

void ScriptItems::renderAhead() {
  ahead_ = world_.next();
  if (ahead_ && !ahead_->dropped) {
    aheadCoded_ = std::async(std::launch::async, [this, t_s = ahead_->t_s] { return code(t_s); });
  }
}

void ScriptItems::rewind() {
  if (aheadCoded_.valid()) aheadCoded_.wait();  // it reads world_, which restarts
  aheadCoded_ = {};
  ahead_.reset();
  coded_.reset();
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
                    world_.motion().positionAt_m(t_s), script().roomRadius_m,
                    script().placeAt(t_s)};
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
    throw std::runtime_error("'" + path +
                             "' is a script, which brings its own camera and gyro: "
                             "--camera and --no-gyro are for recordings");
  }
  return std::make_unique<ScriptItems>(path);
}

}  // namespace microsnap::app
