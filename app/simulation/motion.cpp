#include "app/simulation/motion.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace microsnap::app {
namespace {

using features::degToRad;
using features::kPi;

// Yaw, pitch and roll in degrees, or their rates in degrees per second.
struct Angles {
  double yaw_deg = 0.0, pitch_deg = 0.0, roll_deg = 0.0;
};

// Offset from the segment's start angles after u_s seconds into it.
Angles offsetWithin(const MotionSegment& s, double u_s) {
  switch (s.kind) {
    case MotionSegment::Kind::Rotate:
      return {s.yawRate_deg_s * u_s, s.pitchRate_deg_s * u_s, s.rollRate_deg_s * u_s};
    case MotionSegment::Kind::Sway: {
      const double phase_rad = 2.0 * kPi * u_s / s.period_s;
      return {s.yawAmplitude_deg * std::sin(phase_rad),
              s.pitchAmplitude_deg * std::sin(2.0 * phase_rad),
              s.rollAmplitude_deg * std::sin(phase_rad)};
    }
    case MotionSegment::Kind::Hold:
    case MotionSegment::Kind::Move:  // goes, without turning
      break;
  }
  return {};
}

// Time derivative of offsetWithin, degrees per second.
Angles rateWithin(const MotionSegment& s, double u_s) {
  switch (s.kind) {
    case MotionSegment::Kind::Rotate:
      return {s.yawRate_deg_s, s.pitchRate_deg_s, s.rollRate_deg_s};
    case MotionSegment::Kind::Sway: {
      const double omega_rad_s = 2.0 * kPi / s.period_s;
      const double phase_rad = omega_rad_s * u_s;
      return {s.yawAmplitude_deg * omega_rad_s * std::cos(phase_rad),
              s.pitchAmplitude_deg * 2.0 * omega_rad_s * std::cos(2.0 * phase_rad),
              s.rollAmplitude_deg * omega_rad_s * std::cos(phase_rad)};
    }
    case MotionSegment::Kind::Hold:
    case MotionSegment::Kind::Move:  // goes, without turning
      break;
  }
  return {};
}

void checkSegment(const MotionSegment& s) {
  const std::string where = "motion segment at line " + std::to_string(s.line) + ": ";
  if (!(s.duration_s >= 0.0) || !std::isfinite(s.duration_s)) {
    throw std::invalid_argument(where + "duration must be finite and >= 0, got " +
                                std::to_string(s.duration_s));
  }
  if (s.kind == MotionSegment::Kind::Sway && !(s.period_s > 0.0 && std::isfinite(s.period_s))) {
    throw std::invalid_argument(where + "sway period must be finite and > 0, got " +
                                std::to_string(s.period_s));
  }
  if (s.kind == MotionSegment::Kind::Move &&
      !(std::isfinite(s.dx_m) && std::isfinite(s.dy_m) && std::isfinite(s.dz_m))) {
    throw std::invalid_argument(where + "a move's displacement must be finite");
  }
}

// Body angular velocity of R = Ry(yaw) Rx(pitch) Rz(roll).  The yaw and pitch
// turns: dR/dt = [w_world]x R with w_world = yawRate e_y + pitchRate Ry(yaw) e_x,
// and w_body = R^T w_world = Rz^T (yawRate Rx^T e_y + pitchRate e_x): the yaw
// axis seen from the pitched camera is (0, cos p, -sin p), then unrolled.  The
// roll turn is about the camera's own optical axis: + rollRate e_z.
Eigen::Vector3d bodyRateOf(double pitch_rad, double roll_rad, double yawRate_rad_s,
                           double pitchRate_rad_s, double rollRate_rad_s) {
  const Eigen::Vector3d unrolled(pitchRate_rad_s, yawRate_rad_s * std::cos(pitch_rad),
                                 -yawRate_rad_s * std::sin(pitch_rad));
  return Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).inverse() * unrolled +
         Eigen::Vector3d(0.0, 0.0, rollRate_rad_s);
}

// Index of the last segment starting at or before t_s (0 before the first):
// at a boundary the later segment holds, and zero-length ones are stepped over.
std::size_t segmentAt(const std::vector<double>& starts_s, double t_s) {
  const auto after = std::upper_bound(starts_s.begin(), starts_s.end(), t_s);
  return after == starts_s.begin() ? 0 : static_cast<std::size_t>(after - starts_s.begin()) - 1;
}

}  // namespace

MotionProfile::MotionProfile(const features::Orientation& start,
                             std::vector<MotionSegment> segments,
                             const std::vector<Kidnap>& kidnaps)
    : start_(start), segments_(std::move(segments)) {
  double t_s = 0.0;
  double yaw_deg = features::radToDeg(start_.yaw_rad);
  double pitch_deg = features::radToDeg(start_.pitch_rad);
  double roll_deg = features::radToDeg(start_.roll_rad);
  cv::Vec3d position_m(0, 0, 0);
  for (const MotionSegment& s : segments_) {
    checkSegment(s);
    segmentStart_s_.push_back(t_s);
    yawAtStart_deg_.push_back(yaw_deg);
    pitchAtStart_deg_.push_back(pitch_deg);
    rollAtStart_deg_.push_back(roll_deg);
    positionAtStart_m_.push_back(position_m);
    if (s.kind == MotionSegment::Kind::Move) position_m += cv::Vec3d(s.dx_m, s.dy_m, s.dz_m);
    // The next segment carries on from wherever this one ends.
    const Angles end = offsetWithin(s, s.duration_s);
    yaw_deg += end.yaw_deg;
    pitch_deg += end.pitch_deg;
    roll_deg += end.roll_deg;
    t_s += s.duration_s;
  }
  // Each kidnap's jump: from where the motion (and the jumps before) had the
  // camera to where the kidnap puts it, the yaw the short way round.
  double dyaw = 0, dpitch = 0, droll = 0;
  for (const Kidnap& k : kidnaps) {
    if (!std::isfinite(k.at_s) || !std::isfinite(k.yaw_deg) || !std::isfinite(k.pitch_deg) ||
        !std::isfinite(k.roll_deg) || (!jumps_.empty() && k.at_s < jumps_.back().at_s)) {
      throw std::invalid_argument("kidnap at line " + std::to_string(k.line) +
                                  ": finite values, in time order");
    }
    const features::Orientation before = segmentsAt(k.at_s);
    const double yawNow = features::radToDeg(before.yaw_rad) + dyaw;
    const Jump j{k.at_s, std::remainder(k.yaw_deg - yawNow, 360.0),
                 k.pitch_deg - (features::radToDeg(before.pitch_rad) + dpitch),
                 k.roll_deg - (features::radToDeg(before.roll_rad) + droll)};
    dyaw += j.yaw_deg;
    dpitch += j.pitch_deg;
    droll += j.roll_deg;
    jumps_.push_back(j);
  }
}

double MotionProfile::duration_s() const {
  return segments_.empty() ? 0.0 : segmentStart_s_.back() + segments_.back().duration_s;
}

features::Orientation MotionProfile::orientationAt(double t_s) const {
  features::Orientation o = segmentsAt(t_s);
  const double t = segments_.empty() ? t_s : std::clamp(t_s, 0.0, duration_s());
  for (const Jump& j : jumps_) {
    if (j.at_s > t) break;
    o.yaw_rad += degToRad(j.yaw_deg);
    o.pitch_rad += degToRad(j.pitch_deg);
    o.roll_rad += degToRad(j.roll_deg);
  }
  return o;
}

features::Orientation MotionProfile::segmentsAt(double t_s) const {
  if (segments_.empty()) return start_;
  const double t = std::clamp(t_s, 0.0, duration_s());
  const std::size_t i = segmentAt(segmentStart_s_, t);
  const double u_s = std::min(t - segmentStart_s_[i], segments_[i].duration_s);
  const Angles offset = offsetWithin(segments_[i], u_s);
  return {degToRad(yawAtStart_deg_[i] + offset.yaw_deg),
          degToRad(pitchAtStart_deg_[i] + offset.pitch_deg),
          degToRad(rollAtStart_deg_[i] + offset.roll_deg)};
}

cv::Vec3d MotionProfile::positionAt_m(double t_s) const {
  if (segments_.empty()) return {0, 0, 0};
  const double t = std::clamp(t_s, 0.0, duration_s());
  const std::size_t i = segmentAt(segmentStart_s_, t);
  const MotionSegment& s = segments_[i];
  if (s.kind != MotionSegment::Kind::Move || !(s.duration_s > 0)) {
    // Not moving, or a zero-length move: where it ends (the next segment's start).
    return s.kind == MotionSegment::Kind::Move
               ? positionAtStart_m_[i] + cv::Vec3d(s.dx_m, s.dy_m, s.dz_m)
               : positionAtStart_m_[i];
  }
  const double u = std::min(t - segmentStart_s_[i], s.duration_s) / s.duration_s;
  return positionAtStart_m_[i] + u * cv::Vec3d(s.dx_m, s.dy_m, s.dz_m);
}

Eigen::Vector3d MotionProfile::bodyRate_rad_s(double t_s) const {
  // Right-continuous: at a segment boundary the rate of the segment starting
  // there, and zero from the end on, where the camera stays still.
  if (segments_.empty() || t_s < 0.0 || t_s >= duration_s()) return Eigen::Vector3d::Zero();
  const std::size_t i = segmentAt(segmentStart_s_, t_s);
  const Angles rate = rateWithin(segments_[i], t_s - segmentStart_s_[i]);
  const features::Orientation now = orientationAt(t_s);
  return bodyRateOf(now.pitch_rad, now.roll_rad, degToRad(rate.yaw_deg),
                    degToRad(rate.pitch_deg), degToRad(rate.roll_deg));
}

double MotionProfile::yawTurned_deg(double t_s) const {
  return features::radToDeg(orientationAt(t_s).yaw_rad - start_.yaw_rad);
}

namespace {

// Grid index of the first sample time k / rate_hz strictly after t_s.  The
// comparison uses the same expression as the sample times themselves, so
// adjacent intervals split the grid without a gap or an overlap.
std::int64_t firstSampleAfter(double t_s, double rate_hz) {
  auto k = static_cast<std::int64_t>(std::floor(t_s * rate_hz));
  while (static_cast<double>(k) / rate_hz <= t_s) ++k;
  while (static_cast<double>(k - 1) / rate_hz > t_s) --k;
  return k;
}

// One reading; always the same number of draws from rng, whatever the
// outcome, so a run split into several calls matches one call.
std::optional<graph::GyroSample> readGyro(const MotionProfile& motion, const GyroModel& model,
                                          double t_s, std::mt19937_64& rng) {
  const bool dropped =
      model.dropProbability > 0.0 && std::bernoulli_distribution(model.dropProbability)(rng);
  cv::Vec3d noise_deg_s(0.0, 0.0, 0.0);
  if (model.noise_deg_s > 0.0) {
    for (int axis = 0; axis < 3; ++axis) {
      // A fresh distribution per draw: std::normal_distribution keeps a spare
      // value between calls, which would tie a reading to the one before it.
      noise_deg_s[axis] = std::normal_distribution<double>(0.0, model.noise_deg_s)(rng);
    }
  }
  if (dropped) return std::nullopt;
  const cv::Vec3d error_deg_s = model.bias_deg_s + noise_deg_s;
  graph::GyroSample sample;
  sample.t_ns = std::llround((t_s + model.offset_ms / 1000.0) * 1e9);
  sample.rate_rad_s =
      model.scale * motion.bodyRate_rad_s(t_s) +
      Eigen::Vector3d(degToRad(error_deg_s[0]), degToRad(error_deg_s[1]), degToRad(error_deg_s[2]));
  return sample;
}

}  // namespace

std::vector<graph::GyroSample> simulateGyro(const MotionProfile& motion, const GyroModel& model,
                                            double t0_s, double t1_s, std::mt19937_64& rng) {
  if (!(model.rate_hz > 0.0) || !std::isfinite(model.rate_hz)) {
    throw std::invalid_argument("simulateGyro: rate must be finite and > 0 Hz, got " +
                                std::to_string(model.rate_hz));
  }
  if (!std::isfinite(t0_s) || !std::isfinite(t1_s)) {
    throw std::invalid_argument("simulateGyro: times must be finite");
  }
  std::vector<graph::GyroSample> samples;
  if (!(t1_s > t0_s)) return samples;
  const std::int64_t first = firstSampleAfter(t0_s, model.rate_hz);
  const std::int64_t end = firstSampleAfter(t1_s, model.rate_hz);
  samples.reserve(static_cast<std::size_t>(std::max<std::int64_t>(end - first, 0)));
  for (std::int64_t k = first; k < end; ++k) {
    const double t_s = static_cast<double>(k) / model.rate_hz;
    if (auto sample = readGyro(motion, model, t_s, rng)) samples.push_back(*sample);
  }
  return samples;
}

}  // namespace microsnap::app
