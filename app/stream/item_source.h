// A source of stream items: exactly the items a live receiver hands on (hello,
// gyro batches, frames, end), from a recording (EuRoC/ASL; here) or a
// headless script's virtual camera (app/simulation/script_items.h).  Replay,
// headless, the window and the sender all read through one, so every mode
// runs one StreamProcessor.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/pipeline/pipeline.h"
#include "app/pipeline/target_plan.h"
#include "app/recording/recording.h"
#include "app/stream/stream_processor.h"
#include "net/stream.h"

namespace microsnap::app {

// A headless script's ground truth at a frame: where the virtual camera
// really looked (the tests hold the window's words to it).
struct FrameTruth {
  features::Orientation camera;  // camera-to-world, as the script's motion has it
  double yawTurned_deg = 0;      // yaw the motion has turned since its start
  // A script's camera that moves in its room: where it is (metres from the
  // panorama's centre) and the room's radius (0: it only turns).
  cv::Vec3d position_m{0, 0, 0};
  double roomRadius_m = 0;
  int place = 0;  // the script's place (index into its places) the camera is in
};

class ItemSource {
 public:
  virtual ~ItemSource() = default;
  // The hello first; then, for every frame, the gyro readings up to its time
  // (one batch) and the frame; one EndItem last; nullopt after that.  Frames
  // that cannot be read are skipped and said in problems().
  virtual std::optional<net::StreamItem> next() = 0;
  // Whether a nullopt from next() means only that nothing has arrived yet (a
  // live stream that has not ended): then ask again.  Else it is the end.
  [[nodiscard]] virtual bool waiting() const { return false; }
  // Back to before the hello, as if just opened (a seek replays from here);
  // a source that cannot (a live stream) says so in canRewind.
  virtual void rewind() = 0;
  [[nodiscard]] virtual bool canRewind() const { return true; }

  // What the source is, for the window's Source panel: "replay DIR".
  [[nodiscard]] virtual std::string name() const = 0;
  // Frames the source lists (0: not known, a live stream), and how many
  // frames next() has passed so far.
  [[nodiscard]] virtual std::size_t frames() const = 0;
  [[nodiscard]] virtual std::size_t position() const = 0;
  // A frame's time on the source's clock, in seconds after its first frame.
  [[nodiscard]] virtual double secondsOf(std::int64_t capture_ns) const = 0;
  // Lines for the Source panel beyond the position (problems, gyro, truth).
  [[nodiscard]] virtual std::vector<std::string> status() const = 0;
  // The pipeline parameters and target the source itself asks for (a
  // script's); nullopt: the command line's.
  [[nodiscard]] virtual std::optional<PipelineParams> params() const { return std::nullopt; }
  [[nodiscard]] virtual std::optional<TargetPlan> targets() const { return std::nullopt; }
  // The saved map the source starts on (a script's `map` line); empty: none.
  [[nodiscard]] virtual std::string map() const { return {}; }
  // The truth at the frame captured at `capture_ns`: a script's; nullopt for
  // a recording (its true motion is not known).
  [[nodiscard]] virtual std::optional<FrameTruth> truthAt(std::int64_t capture_ns) const {
    (void)capture_ns;
    return std::nullopt;
  }
  // What was skipped while reading, "FILE: what; frame skipped".
  [[nodiscard]] const std::vector<std::string>& problems() const { return problems_; }
  // Frames listed but not yielded: unreadable, or lost by a script's own link.
  [[nodiscard]] virtual int skipped() const { return 0; }
  // Frames stamped with this machine's steady clock as they are taken (a
  // camera): they come when they come, so they are neither paced nor moved
  // onto another clock.
  [[nodiscard]] virtual bool live() const { return false; }

 protected:
  std::vector<std::string> problems_;
};

// A recording's frames in data.csv order, each with the gyro rows up to its
// timestamp.  Frames before first + start_s are not yielded; the gyro before
// them is, so the orientation has integrated it.
class RecordingItems : public ItemSource {
 public:
  // withoutGyro: the recording as a camera without one (replay --no-gyro): no
  // gyro item, and a hello that says so; vision gives the orientation.
  explicit RecordingItems(Recording recording, double start_s = 0, bool withoutGyro = false);

  std::optional<net::StreamItem> next() override;
  void rewind() override;
  [[nodiscard]] std::string name() const override { return "replay " + r_.root(); }
  [[nodiscard]] std::size_t frames() const override { return r_.frames().size(); }
  [[nodiscard]] std::size_t position() const override { return i_; }
  [[nodiscard]] double secondsOf(std::int64_t capture_ns) const override;
  [[nodiscard]] std::vector<std::string> status() const override;

  [[nodiscard]] const Recording& recording() const { return r_; }
  // The time frames are yielded from: the first frame's plus start_s.
  [[nodiscard]] std::int64_t start_ns() const { return start_ns_; }
  [[nodiscard]] int skipped() const override { return skipped_; }

 private:
  Recording r_;
  std::int64_t first_ns_ = 0, start_ns_ = 0;
  bool withoutGyro_ = false;
  bool helloDone_ = false, endDone_ = false, gyroDone_ = false;
  std::size_t i_ = 0, g_ = 0;
  int skipped_ = 0;
};

}  // namespace microsnap::app
