// Which node the route goes to, and from when: a script's `target` lines (each
// from its time on), the command line's --target or --target-node (from the
// start), a click (at once, replacing what was planned).  The Pipeline applies
// the plan to every frame, so one script routes to the same nodes headless, in
// the window and sent live: every mode sees only the estimated graph.
#pragma once

#include <algorithm>
#include <optional>
#include <utility>
#include <vector>

#include "features/camera_model.h"

namespace microsnap::app {

struct TargetRequest {
  double at_s = 0;  // from this time on, seconds after the stream's origin
  // The node whose estimated bearing is nearest this world bearing, chosen at
  // the first frame from at_s on that has nodes; or, without a bearing, node
  // id `node` from at_s on (until it exists, the route says why it has none).
  std::optional<features::Bearing> bearing;
  int node = -1;
};

class TargetPlan {
 public:
  TargetPlan() = default;
  explicit TargetPlan(std::vector<TargetRequest> requests) : requests_(std::move(requests)) {
    std::stable_sort(
        requests_.begin(), requests_.end(),
        [](const TargetRequest& a, const TargetRequest& b) { return a.at_s < b.at_s; });
  }
  static TargetPlan node(int id) { return TargetPlan({TargetRequest{0, std::nullopt, id}}); }
  static TargetPlan bearing(const features::Bearing& b) {
    return TargetPlan({TargetRequest{0, b, -1}});
  }

  [[nodiscard]] const std::vector<TargetRequest>& requests() const { return requests_; }
  [[nodiscard]] bool empty() const { return requests_.empty(); }

 private:
  std::vector<TargetRequest> requests_;  // in time order
};

}  // namespace microsnap::app
