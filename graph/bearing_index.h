// Nodes by bearing: a grid over azimuth and elevation, so the microsnapshot
// stage can match against the nodes near the current view without scanning
// the whole graph.
#pragma once

#include <vector>

#include "features/camera_model.h"

namespace microsnap::graph {

class BearingIndex {
 public:
  explicit BearingIndex(double cell_deg = 5.0);

  // Places node `id` at `b`, moving it if it was elsewhere.
  void place(int id, const features::Bearing& b);
  // Takes node `id` out (no-op when it is not placed).
  void remove(int id);
  // Appends to `out` the ids of all nodes whose cell may lie within
  // `radius_deg` (yaw wrapped, pitch, the metric of rotation.h) of `centre`;
  // the caller filters by exact distance.  Each id appears once.
  void query(const features::Bearing& centre, double radius_deg, std::vector<int>& out) const;
  // The cells query() reads, in the order it reads them (each once): those
  // that may hold a node within radius_deg of `centre`.
  void cellsNear(const features::Bearing& centre, double radius_deg, std::vector<int>& out) const;
  // The ids placed in cell `c`, in the order query() lists them.
  [[nodiscard]] const std::vector<int>& cell(int c) const { return cells_[c]; }
  // Node `id`'s cell and its position there (-1 when it is not placed).
  [[nodiscard]] int cellOf(int id) const {
    return id >= 0 && id < static_cast<int>(cellOf_.size()) ? cellOf_[id] : -1;
  }
  [[nodiscard]] int slotOf(int id) const {
    return id >= 0 && id < static_cast<int>(slotInCell_.size()) ? slotInCell_[id] : -1;
  }
  [[nodiscard]] int cellCount() const { return static_cast<int>(cells_.size()); }
  [[nodiscard]] int size() const { return static_cast<int>(cellOf_.size()); }

 private:
  [[nodiscard]] int cellIndex(const features::Bearing& b) const;

  double cell_deg_;
  int cols_, rows_;
  std::vector<std::vector<int>> cells_;
  std::vector<int> cellOf_;      // by id; -1 when not placed
  std::vector<int> slotInCell_;  // position of the id in its cell's vector
};

}  // namespace microsnap::graph
