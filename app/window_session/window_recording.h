// The window's Record button: records the items the processing takes, in
// the EuRoC/ASL layout, from the moment it is pressed to the moment it is
// pressed again (or the source changes), into a new
// microsnap-recording-YYYYMMDD-HHMMSS folder, and reports through
// ui::Controls::Status.  A recording started mid-stream keeps the map's world
// frame: its replay's orientation continues the processing's.
#pragma once

#include <Eigen/Geometry>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "app/stream/stream_processor.h"
#include "app/stream/stream_recorder.h"
#include "ui/controls.h"

namespace microsnap::app {

class WindowRecording {
 public:
  // Recordings go into `folder` (empty: the working folder).
  WindowRecording(ui::Controls& c, std::string folder) : c_(c), folder_(std::move(folder)) {}
  ~WindowRecording() { stop("recorded"); }

  // Starts or stops as the user asked.
  void poll(const StreamProcessor& processor) {
    if (c_.record && !recorder_ && processor.hello()) start(processor);  // else once it begins
    if (!c_.record && recorder_) stop("recorded");
  }
  // Called before the processing takes `item`.
  void take(const StreamProcessor& processor, const net::StreamItem& item);
  // After a processed frame: where the recording's world frame would start.
  void frameDone(const PipelineFrame& f);
  // A seek or another source: what was recorded so far stays, closed.
  void stop(const std::string& why);
  // A fresh map (a seek, another source): nothing of the old one carries over.
  void restarted() {
    last_ns_.reset();
    recent_.clear();
  }
  // The user asked to start or stop (a paused replay must wake up for it).
  [[nodiscard]] bool changeWanted() const { return c_.record != (recorder_ != nullptr); }
  // Whether the Record button is enabled: once a stream has begun.
  void canRecord(bool yes) {
    if (status_.canRecord == yes) return;
    status_.canRecord = yes;
    c_.setStatus(status_);
  }
  // Any message for the Source panel (a refused open, a stream warning): the
  // status is one value, kept here.
  void say(const std::string& message, bool error) {
    status_.message = message;
    status_.error = error;
    c_.setStatus(status_);
  }

 private:
  void start(const StreamProcessor& p);

  void report() {
    status_.recordedFrames = recorder_->frames();
    c_.setStatus(status_);
  }
  void fail(const std::string& why) {
    recorder_.reset();
    c_.record = false;
    status_.recording = false;
    say(why, true);
  }

  ui::Controls& c_;
  std::string folder_;
  std::unique_ptr<StreamRecorder> recorder_;
  std::optional<std::int64_t> last_ns_;
  Eigen::Quaterniond last_ = Eigen::Quaterniond::Identity();
  std::deque<net::GyroReading> recent_;  // since the last reading up to the last frame
  ui::Controls::Status status_;
};

}  // namespace microsnap::app
