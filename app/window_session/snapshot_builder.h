// What the window shows of a processed frame: the pipeline's state copied
// into an immutable ui::ViewSnapshot (the graph as plain arrays, the frame's
// features by state, the route, the Settings panel's parameters) plus a
// rolling history for the plots.  Built on the processing thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/pipeline/pipeline.h"
#include "app/stream/item_source.h"
#include "ui/snapshot.h"

namespace microsnap::app {

// The Settings panel's parameters: the rows of graph::stageParamTable() that
// have a slider, with their values in `now`, defaults, ranges and help.
std::vector<ui::Setting> settingsOf(const graph::MicrosnapshotParams& now);

class SnapshotBuilder {
 public:
  explicit SnapshotBuilder(std::string source) : source_(std::move(source)) {}

  // A fresh map (another source, a seek): counts and history start again;
  // the sequence goes on, so the window sees every snapshot as new.
  void reset(std::string source);

  // The snapshot of frame `f` (route computed) of pipeline `p`; `lines` for
  // the Source panel, `progress` 0..1 or -1 (live); `truth`, a script's, at
  // the frame.  The caller may complete it (the source's position) before
  // publishing; rerouted() starts from it as completed.
  std::shared_ptr<ui::ViewSnapshot> build(const Pipeline& p, const PipelineFrame& f,
                                          const cv::Mat& image, double t_s, double progress,
                                          std::vector<std::string> lines,
                                          const std::optional<FrameTruth>& truth = std::nullopt);

  // The last snapshot again with the route of `f` (the same frame, routed
  // anew to another target): a new sequence number, nothing else counted or
  // pushed (closures, history); the route-length plot's last value becomes
  // this route's.  nullptr before the first build().
  std::shared_ptr<ui::ViewSnapshot> rerouted(const PipelineFrame& f);

  std::string settingsError;  // the last change the processing refused; shown until reset

 private:
  void historyOf(const PipelineFrame& f, ui::ViewSnapshot& s);
  // Stores the patches of the nodes this frame added.
  void thumbnailsOf(const PipelineFrame& f);
  // The truth at the frame (the true bearings of the nodes it added, kept).
  void truthOf(const Pipeline& p, const PipelineFrame& f, const std::optional<FrameTruth>& truth,
               ui::ViewSnapshot& s);
  void targetTruthOf(ui::ViewSnapshot& s) const;

  using Clock = std::chrono::steady_clock;
  std::string source_;
  std::uint64_t sequence_ = 0, processed_ = 0;
  std::shared_ptr<ui::ViewSnapshot> last_;                     // what rerouted() copies
  std::vector<std::optional<features::Bearing>> trueBearing_;  // by node id, where first seen
  std::int64_t closuresAccepted_ = 0, closuresRejected_ = 0, closuresImplausible_ = 0;
  Clock::time_point lastFrame_ = Clock::now();
  std::deque<float> routeLength_, fps_;
  std::deque<ui::StageMs> stageMs_;
  ui::Thumbnails thumbnails_;
};

}  // namespace microsnap::app
