// A headless script's virtual camera as a source of stream items, and the one
// place a path becomes a source: a folder a recording, a file a script.
#pragma once

#include <cstdint>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/simulation/script.h"
#include "app/simulation/scripted_camera.h"
#include "app/stream/item_source.h"

namespace microsnap::app {

// A headless script's virtual camera: the frames the script renders (JPEG at
// its quality), the readings of its simulated gyro, and its link's drops, as
// `microsnap-send --script` streams them.  Frame k is at k / fps seconds
// after kScriptEpoch_ns on the stream's clock.
// EuRoC timestamps (a recording of the stream) must be positive: a script's
// t = 0 is this time on the stream's clock.
constexpr std::int64_t kScriptEpoch_ns = 1'000'000'000;

class ScriptItems : public ItemSource {
 public:
  // Throws ScriptError (FILE:LINE) or std::runtime_error naming the panorama.
  explicit ScriptItems(const std::string& path);
  explicit ScriptItems(HeadlessScript script);

  std::optional<net::StreamItem> next() override;
  void rewind() override;
  [[nodiscard]] std::string name() const override { return "headless script " + script().path; }
  [[nodiscard]] std::size_t frames() const override;
  [[nodiscard]] std::size_t position() const override { return position_; }
  // On the script's own grid, k / fps exactly (the truth is evaluated there).
  [[nodiscard]] double secondsOf(std::int64_t capture_ns) const override;
  [[nodiscard]] std::vector<std::string> status() const override;
  [[nodiscard]] std::optional<PipelineParams> params() const override;
  [[nodiscard]] std::optional<TargetPlan> targets() const override;
  [[nodiscard]] std::string map() const override { return script().map; }
  [[nodiscard]] std::optional<FrameTruth> truthAt(std::int64_t capture_ns) const override;

  [[nodiscard]] const HeadlessScript& script() const { return world_.script(); }
  [[nodiscard]] const features::PinholeCamera& camera() const { return world_.camera(); }
  // Frames the script's link lost, gyro readings yielded, and how long the
  // last frame yielded took to render (ms).
  [[nodiscard]] int dropped() const { return dropped_; }
  [[nodiscard]] int skipped() const override { return dropped_; }
  [[nodiscard]] std::int64_t gyroReadings() const { return gyroReadings_; }
  [[nodiscard]] double render_ms() const { return render_ms_; }

 private:
  // A frame's JPEG (or PNG) bytes and its render time.
  struct Coded {
    std::vector<unsigned char> bytes;
    double render_ms = 0;
  };
  [[nodiscard]] Coded code(double t_s) const;
  // The next step of the script, with its frame coded: the one rendered
  // ahead if there is one, else coded now.  While the caller works on a
  // frame, the next is rendered and coded on another thread: a render is a
  // function of its time alone, so the frames are the same bytes.
  std::optional<ScriptedCamera::Step> takeStep();
  void renderAhead();

  ScriptedCamera world_;
  std::optional<ScriptedCamera::Step> ahead_;  // taken from world_, not yet from us
  std::future<Coded> aheadCoded_;              // ahead_'s frame, unless dropped
  std::optional<Coded> coded_;                 // the step takeStep() gave last
  bool helloDone_ = false, endDone_ = false;
  std::size_t position_ = 0;
  int dropped_ = 0;
  std::int64_t gyroReadings_ = 0;
  double render_ms_ = 0;
  double last_s_ = 0;
  std::optional<net::FrameItem> pending_;  // yielded after its gyro batch
};

// A folder opens as a recording (from start_s; with the camera file
// `cameraFile` when not empty, without its gyro when `withoutGyro`), a file as
// a script (which takes neither).  Throws std::runtime_error (RecordingError,
// ScriptError) naming what is wrong.
std::unique_ptr<ItemSource> openItems(const std::string& path, double start_s = 0,
                                      const std::string& cameraFile = "", bool withoutGyro = false);

}  // namespace microsnap::app
