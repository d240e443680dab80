#include "app/window_session/window_recording.h"

#include <algorithm>
#include <ctime>
#include <filesystem>

namespace microsnap::app {

namespace {

// FOLDER/microsnap-recording-20261215-071502 (-2, -3 ... when taken).
std::string recordingName(const std::string& folder) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char stamp[64];
  std::strftime(stamp, sizeof stamp, "microsnap-recording-%Y%m%d-%H%M%S", &tm);
  const std::string base = (folder.empty() ? std::string() : folder + "/") + stamp;
  std::string name = base;
  std::error_code ec;
  for (int n = 2; std::filesystem::exists(name, ec); ++n) name = base + "-" + std::to_string(n);
  return name;
}

}  // namespace

void WindowRecording::start(const StreamProcessor& p) {
  const std::string dir = recordingName(folder_);
  try {
    net::GyroItem already;  // readings the processing has taken that the recording needs
    if (last_ns_) {
      // The recording's world frame: where the processing's tracker was at
      // its last reading up to the last frame (the frame's orientation
      // turned back by that reading's rate), so the replay's tracker
      // integrates exactly what the processing's did from there on.
      std::int64_t origin_ns = *last_ns_;
      Eigen::Quaterniond start = last_;
      auto r0 = std::find_if(recent_.rbegin(), recent_.rend(),
                             [&](const net::GyroReading& r) { return r.t_ns <= *last_ns_; });
      if (r0 != recent_.rend()) {
        const Eigen::Vector3d w(r0->rate_rad_s[0], r0->rate_rad_s[1], r0->rate_rad_s[2]);
        const double angle = w.norm() * 1e-9 * static_cast<double>(*last_ns_ - r0->t_ns);
        if (angle > 0) start = start * Eigen::AngleAxisd(angle, w.normalized()).inverse();
        origin_ns = r0->t_ns;
        already.readings.assign(std::prev(r0.base()), recent_.end());
      }
      recorder_ = std::make_unique<StreamRecorder>(dir, *p.hello(), origin_ns, start);
    } else {
      recorder_ = std::make_unique<StreamRecorder>(dir, *p.hello());
      already.readings.assign(recent_.begin(), recent_.end());
    }
    if (!already.readings.empty()) recorder_->take(already);
  } catch (const std::exception& e) {
    fail(std::string("cannot record: ") + e.what());
    return;
  }
  status_.recording = true;
  status_.recordingDir = recorder_->dir();
  status_.message.clear();
  report();
}

void WindowRecording::take(const StreamProcessor& processor, const net::StreamItem& item) {
  poll(processor);
  // What the processing maps, by its session rule: a session of another
  // camera is not recorded into a recording of the map's.
  if (!std::holds_alternative<net::HelloItem>(item) &&
      processor.session().item() != SessionRule::Item::Take) {
    return;
  }
  if (const auto* g = std::get_if<net::GyroItem>(&item)) {
    recent_.insert(recent_.end(), g->readings.begin(), g->readings.end());
    // A stream of gyro without frames must not grow this without bound.
    constexpr std::size_t kMaxRecent = 1 << 14;
    if (recent_.size() > kMaxRecent) recent_.erase(recent_.begin(), recent_.end() - kMaxRecent);
  }
  if (!recorder_) return;
  try {
    recorder_->take(item);
  } catch (const std::exception& e) {
    fail(std::string("recording stopped: ") + e.what());
    return;
  }
  if (std::holds_alternative<net::FrameItem>(item)) report();
}

void WindowRecording::frameDone(const PipelineFrame& f) {
  // Keep the last reading at or before the frame, and those after it.
  auto upTo = std::find_if(recent_.begin(), recent_.end(),
                           [&](const net::GyroReading& r) { return r.t_ns > f.t_ns; });
  if (upTo != recent_.begin()) recent_.erase(recent_.begin(), std::prev(upTo));
  last_ns_ = f.t_ns;
  last_ = graph::toQuaternion(f.cameraToWorld);
}

void WindowRecording::stop(const std::string& why) {
  if (!recorder_) return;
  try {
    recorder_->close();
    status_.message = why + " " + std::to_string(recorder_->frames()) + " frames to " +
                      recorder_->dir();
    status_.error = false;
  } catch (const std::exception& e) {
    status_.message = std::string("recording failed: ") + e.what();
    status_.error = true;
  }
  recorder_.reset();
  c_.record = false;
  status_.recording = false;
  c_.setStatus(status_);
}

}  // namespace microsnap::app
