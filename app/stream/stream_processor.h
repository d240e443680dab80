// The processing thread's side of live and replay: it takes the stream's
// items in order (hello, gyro, frames, end), builds the Pipeline from the
// sender's hello, and reports every frame as one JSON line.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "app/pipeline/pipeline.h"
#include "app/pipeline/target_plan.h"
#include "app/stream/session_rule.h"
#include "features/camera_model.h"
#include "net/stream.h"

namespace microsnap::app {

class Recording;

// Copies size and pinhole intrinsics between the types that carry them
// (net::Hello, CameraInfo, features::PinholeCamera).
template <typename To, typename From>
void copyIntrinsics(const From& from, To& to) {
  to.width = static_cast<decltype(to.width)>(from.width);
  to.height = static_cast<decltype(to.height)>(from.height);
  to.fx = from.fx;
  to.fy = from.fy;
  to.cx = from.cx;
  to.cy = from.cy;
}

// What a stream's hello means for the pipeline: its camera and its origin.
features::PinholeCamera cameraOf(const net::Hello& h);
StreamOrigin originOf(const net::Hello& h);
// The hello a recording implies (sensor.yaml, the imu rate, our origin keys;
// without them the identity at the first frame).
net::Hello helloOf(const Recording& r);

struct StreamCounts {
  std::int64_t frames = 0;         // processed
  std::int64_t undecodable = 0;    // not an image
  std::int64_t rejected = 0;       // wrong size, or not after the previous frame
  std::int64_t beforeHello = 0;    // frames and gyro before any hello (no camera yet)
  std::int64_t gyroGapFrames = 0;  // frames processed after a gyro gap
  std::int64_t hellos = 0;
  std::int64_t badHellos = 0;    // a camera or rate no device has (the first usable one counts)
  std::int64_t sessions = 0;     // new senders' sessions followed after the first
  std::int64_t otherCamera = 0;  // frames and gyro items of a session with another camera
};

class StreamProcessor {
 public:
  using LineSink = std::function<void(const std::string&)>;
  // `frameLine` gets each frame's JSON line (may be empty: none); `warning`
  // gets one-line problems (the caller prints them; empty: none).
  StreamProcessor(PipelineParams params, TargetPlan targets, LineSink frameLine, LineSink warning);

  // Takes the next item; false once the stream has ended.
  bool consume(net::StreamItem&& item);

  // Called after every processed frame (the window's snapshots, a script's scoring).
  using FrameHook = std::function<void(const Pipeline&, const PipelineFrame&)>;
  void setFrameHook(FrameHook hook) { frameHook_ = std::move(hook); }
  // Called once a pipeline is made, before its first frame (a saved map to start on).
  using StartHook = std::function<void(Pipeline&)>;
  void setStartHook(StartHook hook) { startHook_ = std::move(hook); }
  // A target chosen while the stream runs (a click), replacing the plan; -1 clears it.
  void requestTarget(int node);
  // The last processed frame with its route recomputed for the current target
  // (a click while paused, or after the stream ended, routes at once);
  // nullptr before the first frame.  No frame has come since, so the stage's
  // route sources are still that frame's.  The frame hook is not called.
  const PipelineFrame* reroute();
  // A stage parameter changed while the stream runs (std::invalid_argument if bad).
  void setStageParam(const std::string& name, const std::string& value);

  [[nodiscard]] const StreamCounts& counts() const { return counts_; }
  [[nodiscard]] const Pipeline* pipeline() const { return pipeline_.get(); }
  [[nodiscard]] const std::optional<net::Hello>& hello() const { return hello_; }
  // The rule the items are mapped by (a recording of the stream keeps to it).
  [[nodiscard]] const SessionRule& session() const { return rule_; }
  [[nodiscard]] const std::string& endReason() const { return endReason_; }
  // The run so far as JSON members (no braces): counts, graph, digest.
  [[nodiscard]] std::string summaryMembers() const;

 private:
  void onHello(const net::HelloItem& h);
  void onFrame(const net::FrameItem& f);
  std::string frameJson(const PipelineFrame& f) const;

  PipelineParams params_;
  TargetPlan targets_;
  LineSink frameLine_, warning_;
  FrameHook frameHook_;
  StartHook startHook_;
  std::unique_ptr<Pipeline> pipeline_;
  std::optional<PipelineFrame> last_;  // the last processed frame (moved in), for reroute()
  std::optional<net::Hello> hello_;
  StreamCounts counts_;
  std::string endReason_;
  StageTimes timeSums_;
  int warnings_ = 0;
  SessionRule rule_;  // which hello the items are mapped under
};

}  // namespace microsnap::app
