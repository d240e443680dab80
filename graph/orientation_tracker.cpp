#include "graph/orientation_tracker.h"

#include <algorithm>
#include <limits>

namespace microsnap::graph {
namespace {

// q <- q * exp([w]x dt): the body rate turns the camera about its own axes, so
// the step multiplies on the right of the camera-to-world rotation.
void rotateBy(Eigen::Quaterniond& q, const Eigen::Vector3d& rate_rad_s, double dt_s) {
  const double speed_rad_s = rate_rad_s.norm();
  const double angle_rad = speed_rad_s * dt_s;
  // A zero rate has no axis, and the step would be the identity anyway.
  if (!(angle_rad > 0.0)) return;
  q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angle_rad, rate_rad_s / speed_rad_s));
  // Every step renormalises: it costs a few flops and keeps rounding from
  // accumulating into a non-rotation over hours of samples.
  q.normalize();
}

}  // namespace

Eigen::Quaterniond toQuaternion(const features::Orientation& o) {
  // From the matrix itself, so the quaternion cannot disagree with
  // cameraToWorld about axis order or signs.
  const cv::Matx33d r = features::cameraToWorld(o);
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r(i, j);
  }
  return Eigen::Quaterniond(m).normalized();
}

Eigen::Vector3d rotationVectorOf(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd a(q.normalized());
  return a.angle() * a.axis();
}

Eigen::Quaterniond fromRotationVector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (!(angle > 0)) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

Eigen::Quaterniond toQuaternion(const cv::Matx33d& rotation) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = rotation(i, j);
  }
  return Eigen::Quaterniond(m).normalized();
}

cv::Matx33d toMatx(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d m = q.normalized().toRotationMatrix();
  cv::Matx33d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  }
  return r;
}

OrientationTracker::OrientationTracker(const Eigen::Quaterniond& start, std::int64_t start_ns)
    : q_(start.normalized()), now_(start_ns) {}

void OrientationTracker::addGyro(const GyroSample& sample) {
  // A sample before now_ would change a past that has already been handed
  // out; one at or before the last sample (a duplicate or a reordering) has no
  // interval of its own.  Both are dropped rather than guessed at.
  if (sample.t_ns < now_ || (haveSample_ && sample.t_ns <= lastSample_ns_)) {
    ++outOfOrder_;
    return;
  }
  if (haveSample_) {
    const double gap_ns = 1e9 * secondsBetween(lastSample_ns_, sample.t_ns);
    longestGap_ = std::max(longestGap_, gap_ns < 9e18 ? static_cast<std::int64_t>(gap_ns)
                                                      : std::numeric_limits<std::int64_t>::max());
  }
  haveSample_ = true;
  lastSample_ns_ = sample.t_ns;
  pending_.push_back(sample);
  // Readings with no frame asking for them (a gyro-only stream, a replay
  // skipping frames, a flood) must not pile up: the older half is integrated.
  // A later query at or after those times gets the same rotation it would have.
  if (pending_.size() > kMaxPending) orientationAt(pending_[pending_.size() / 2].t_ns);
}

Eigen::Quaterniond OrientationTracker::orientationAt(std::int64_t t_ns) {
  // The state cannot run backwards: an earlier time gets the current state.
  const std::int64_t target_ns = std::max(t_ns, now_);
  while (now_ < target_ns || (!pending_.empty() && pending_.front().t_ns <= now_)) {
    if (pending_.empty()) {
      // Past the last sample its rate holds (zero if there never was one), as
      // a prediction: the state stays at the last sample, so that readings
      // still on their way for this stretch (a gyro that lags the camera)
      // are integrated when they come instead of refused.
      Eigen::Quaterniond predicted = q_;
      if (rateKnown_) rotateBy(predicted, lastRate_, secondsBetween(now_, target_ns));
      return predicted;
    }
    const GyroSample& next = pending_.front();
    // Midpoint rule: the mean of the rates at both ends of the interval, held
    // over all of it, so a split at t_ns gives the same rotation as none.
    if (rateKnown_) {
      const std::int64_t end_ns = std::min(next.t_ns, target_ns);
      rotateBy(q_, 0.5 * (lastRate_ + next.rate_rad_s), secondsBetween(now_, end_ns));
      now_ = end_ns;
    } else {
      now_ = std::min(next.t_ns, target_ns);  // no rate yet: the camera stays put
    }
    if (next.t_ns <= now_) {
      lastRate_ = next.rate_rad_s;
      rateKnown_ = true;
      pending_.pop_front();
    }
  }
  return q_;
}

}  // namespace microsnap::graph
