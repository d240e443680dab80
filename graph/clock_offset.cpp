#include "graph/clock_offset.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "features/camera_model.h"

namespace microsnap::graph {
namespace {

constexpr int kContrastSteps = 10;

// The gyro's rates, linear between readings, and their integral from the
// first reading: exact for that model at any time inside the span.
class RateIntegral {
 public:
  explicit RateIntegral(const std::vector<GyroSample>& gyro) {
    for (const GyroSample& s : gyro) {
      if (!s.rate_rad_s.allFinite()) continue;
      if (t_.empty()) first_ns_ = s.t_ns;
      const double t = secondsBetween(first_ns_, s.t_ns);
      if (!t_.empty()) {
        if (!(t > t_.back())) continue;  // not after the last reading: left out
        c_.push_back(c_.back() + 0.5 * (rate_.back() + s.rate_rad_s) * (t - t_.back()));
      } else {
        c_.emplace_back(Eigen::Vector3d::Zero());
      }
      t_.push_back(t);
      rate_.push_back(s.rate_rad_s);
    }
  }
  [[nodiscard]] bool usable() const { return t_.size() >= 2; }
  [[nodiscard]] std::int64_t first_ns() const { return first_ns_; }
  [[nodiscard]] double span_s() const { return t_.empty() ? 0.0 : t_.back(); }

  // The integral up to t seconds after the first reading, t inside the span.
  [[nodiscard]] Eigen::Vector3d at(double t) const {
    const auto it = std::upper_bound(t_.begin(), t_.end(), t);
    const std::size_t i =
        std::min<std::size_t>(t_.size() - 2, it == t_.begin() ? 0 : (it - t_.begin()) - 1);
    const double d = t_[i + 1] - t_[i], u = t - t_[i];
    return c_[i] + rate_[i] * u + (rate_[i + 1] - rate_[i]) * (u * u / (2.0 * d));
  }

 private:
  std::int64_t first_ns_ = 0;
  std::vector<double> t_;  // seconds from the first reading
  std::vector<Eigen::Vector3d> rate_, c_;
};

void check(const ClockOffsetParams& p) {
  if (!(p.maxOffset_ms > 0 && p.maxOffset_ms <= 2000)) {
    throw std::invalid_argument("clock offset: maxOffset_ms must be in (0, 2000]");
  }
  if (!(p.step_ms >= 0.1 && p.step_ms <= 50)) {
    throw std::invalid_argument("clock offset: step_ms must be in [0.1, 50]");
  }
  if (!(p.step_ms * 2 * kContrastSteps < 2 * p.maxOffset_ms)) {
    throw std::invalid_argument("clock offset: the range must span more than 20 steps");
  }
  if (!(p.minTurn_deg >= 0 && std::isfinite(p.minTurn_deg)) ||
      !(p.minContrast >= 0 && std::isfinite(p.minContrast))) {
    throw std::invalid_argument("clock offset: minTurn_deg and minContrast must be finite, >= 0");
  }
}

}  // namespace

ClockOffset estimateClockOffset(const std::vector<GyroSample>& gyro,
                                const std::vector<VisionInterval>& vision,
                                const ClockOffsetParams& p) {
  check(p);
  ClockOffset out;
  const RateIntegral g(gyro);
  if (!g.usable()) {
    out.why = "fewer than 2 gyro readings";
    return out;
  }
  // The intervals inside the gyro's span at every shift, as seconds on the
  // gyro's time axis before the shift; the latest kMaxIntervals of them.
  const double max_s = p.maxOffset_ms / 1000.0;
  struct Interval {
    double from, to;
    Eigen::Vector3d turn;
  };
  std::vector<Interval> used;
  double turned = 0;
  for (const VisionInterval& v : vision) {
    if (!(v.to_ns > v.from_ns) || !v.turn_rad.allFinite()) continue;
    const double from = secondsBetween(g.first_ns(), v.from_ns);
    const double to = secondsBetween(g.first_ns(), v.to_ns);
    if (from - max_s < 0 || to + max_s > g.span_s()) continue;
    used.push_back({from, to, v.turn_rad});
  }
  if (used.size() > kMaxClockOffsetIntervals) {
    used.erase(used.begin(), used.end() - static_cast<std::ptrdiff_t>(kMaxClockOffsetIntervals));
  }
  for (const Interval& i : used) turned += i.turn.norm();
  out.intervals = static_cast<int>(used.size());
  if (used.empty()) {
    out.why = "no vision interval lies inside the gyro's readings at every shift";
    return out;
  }
  if (features::radToDeg(turned) < p.minTurn_deg) {
    out.why = "too little turn to compare";
    return out;
  }
  const auto steps = static_cast<int>(std::floor(2 * p.maxOffset_ms / p.step_ms));
  std::vector<double> cost(static_cast<std::size_t>(steps) + 1, 0.0);
  // Per axis the gyro's integral is fitted as scale * vision's turn + bias *
  // dt (an uncalibrated gyro's errors, which would otherwise hide the
  // offset's): what is left is the cost.  Vision's sums do not shift.
  Eigen::Vector3d vv = Eigen::Vector3d::Zero(), vt = Eigen::Vector3d::Zero();
  double tt = 0;
  for (const Interval& i : used) {
    const double dt = i.to - i.from;
    vv += i.turn.cwiseProduct(i.turn);
    vt += i.turn * dt;
    tt += dt * dt;
  }
  for (int j = 0; j <= steps; ++j) {
    const double shift = -max_s + j * p.step_ms / 1000.0;
    Eigen::Vector3d gg = Eigen::Vector3d::Zero(), gv = Eigen::Vector3d::Zero(),
                    gt = Eigen::Vector3d::Zero();
    for (const Interval& i : used) {
      const Eigen::Vector3d d = g.at(i.to + shift) - g.at(i.from + shift);
      gg += d.cwiseProduct(d);
      gv += d.cwiseProduct(i.turn);
      gt += d * (i.to - i.from);
    }
    double c = 0;
    for (int a = 0; a < 3; ++a) {
      const double det = vv[a] * tt - vt[a] * vt[a];
      if (det > 1e-9 * vv[a] * tt) {  // the turn's rate varied: scale and bias apart
        c += gg[a] -
             (gv[a] * (gv[a] * tt - gt[a] * vt[a]) + gt[a] * (gt[a] * vv[a] - gv[a] * vt[a])) / det;
      } else {  // one rate (or none): the bias alone
        c += gg[a] - gt[a] * gt[a] / tt;
      }
    }
    cost[static_cast<std::size_t>(j)] = std::max(0.0, c);
  }
  const auto best = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  const auto at = [&](int j) { return cost[static_cast<std::size_t>(j)]; };
  out.residual_deg = features::radToDeg(std::sqrt(at(best) / static_cast<double>(used.size())));
  if (best < kContrastSteps || best > steps - kContrastSteps) {
    out.why = "the best offset lies at the edge of the searched range";
    return out;
  }
  const double floor = std::max(at(best), std::numeric_limits<double>::min());
  out.contrast = std::min(at(best - kContrastSteps), at(best + kContrastSteps)) / floor - 1.0;
  if (!(out.contrast >= p.minContrast)) {
    out.why = "every offset fits alike: the turn's rate hardly changed";
    return out;
  }
  // A parabola through the best and its neighbours.
  const double a = at(best - 1), b = at(best), c = at(best + 1);
  const double curve = a - 2 * b + c;
  const double sub = curve > 0 ? std::clamp(0.5 * (a - c) / curve, -0.5, 0.5) : 0.0;
  out.offset_ms = -p.maxOffset_ms + (best + sub) * p.step_ms;
  out.ok = true;
  return out;
}

}  // namespace microsnap::graph
