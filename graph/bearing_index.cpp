#include "graph/bearing_index.h"

#include <algorithm>
#include <cmath>

#include "graph/rotation.h"

namespace microsnap::graph {

BearingIndex::BearingIndex(double cell_deg)
    : cell_deg_(cell_deg),
      cols_(static_cast<int>(std::ceil(360.0 / cell_deg))),
      rows_(static_cast<int>(std::ceil(180.0 / cell_deg))),
      cells_(static_cast<std::size_t>(cols_) * rows_) {}

int BearingIndex::cellIndex(const features::Bearing& b) const {
  double az = features::radToDeg(b.azimuth_rad) + 180.0;
  az -= 360.0 * std::floor(az / 360.0);
  const double el = std::clamp(features::radToDeg(b.elevation_rad) + 90.0, 0.0, 179.999);
  const int c = std::min(cols_ - 1, static_cast<int>(az / cell_deg_));
  const int r = std::min(rows_ - 1, static_cast<int>(el / cell_deg_));
  return r * cols_ + c;
}

void BearingIndex::place(int id, const features::Bearing& b) {
  if (id >= static_cast<int>(cellOf_.size())) {
    cellOf_.resize(static_cast<std::size_t>(id) + 1, -1);
    slotInCell_.resize(static_cast<std::size_t>(id) + 1, -1);
  }
  const int cell = cellIndex(b);
  if (cellOf_[id] == cell) return;
  remove(id);
  cellOf_[id] = cell;
  slotInCell_[id] = static_cast<int>(cells_[cell].size());
  cells_[cell].push_back(id);
}

void BearingIndex::remove(int id) {
  if (id < 0 || id >= static_cast<int>(cellOf_.size()) || cellOf_[id] < 0) return;
  std::vector<int>& v = cells_[cellOf_[id]];  // swap-remove from its cell
  const int slot = slotInCell_[id];
  v[slot] = v.back();
  slotInCell_[v[slot]] = slot;
  v.pop_back();
  cellOf_[id] = -1;
  slotInCell_[id] = -1;
}

void BearingIndex::query(const features::Bearing& centre, double radius_deg,
                         std::vector<int>& out) const {
  std::vector<int> cells;
  cellsNear(centre, radius_deg, cells);
  for (const int c : cells) out.insert(out.end(), cells_[c].begin(), cells_[c].end());
}

void BearingIndex::cellsNear(const features::Bearing& centre, double radius_deg,
                             std::vector<int>& out) const {
  const double el = features::radToDeg(centre.elevation_rad);
  const double elLo = std::max(-90.0, el - radius_deg), elHi = std::min(90.0, el + radius_deg);
  const int r0 = std::clamp(static_cast<int>((elLo + 90.0) / cell_deg_), 0, rows_ - 1);
  const int r1 = std::clamp(static_cast<int>((elHi + 90.0) / cell_deg_), 0, rows_ - 1);
  // In the metric of rotation.h yaw and pitch are alike, so the yaw span is the radius.
  const int span = std::min(cols_, static_cast<int>(std::ceil(radius_deg / cell_deg_)) + 1);
  double az = features::radToDeg(centre.azimuth_rad) + 180.0;
  az -= 360.0 * std::floor(az / 360.0);
  const int c = static_cast<int>(az / cell_deg_);
  const int cLo = c - span, cHi = std::min(c + span, cLo + cols_ - 1);
  // A cell whose nearest point lies beyond the radius holds no node within it:
  // left out.  The nearest point of its rectangle (widened by far more than
  // the degrees of a bearing round) in pitch and in wrapped yaw.
  constexpr double kWiden_deg = 1e-3;
  const double azCentre = az - 180.0;
  for (int r = r0; r <= r1; ++r) {
    const double e0 = r * cell_deg_ - 90.0 - kWiden_deg;
    const double e1 = (r == rows_ - 1 ? 90.0 : (r + 1) * cell_deg_ - 90.0) + kWiden_deg;
    const double dpitch = el < e0 ? e0 - el : (el > e1 ? el - e1 : 0.0);
    for (int cc = cLo; cc <= cHi; ++cc) {
      const int col = ((cc % cols_) + cols_) % cols_;
      const double a0 = col * cell_deg_ - 180.0 - kWiden_deg;
      const double a1 = (col == cols_ - 1 ? 180.0 : (col + 1) * cell_deg_ - 180.0) + kWiden_deg;
      // Yaw from the centre to the arc [a0, a1], around the shorter way.
      const double mid = 0.5 * (a0 + a1), half = 0.5 * (a1 - a0);
      const double toMid = std::abs(wrap180(azCentre - mid));
      const double dyaw = std::max(0.0, toMid - half);
      if (std::hypot(dyaw, dpitch) > radius_deg + kWiden_deg) continue;
      out.push_back(r * cols_ + col);
    }
  }
}

}  // namespace microsnap::graph
