// Camera orientation from the gyroscope: the angular rates integrated between
// frame times (Eigen quaternions), as the microsnapshot stage needs them to turn
// image positions into world bearings.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <opencv2/core/matx.hpp>

#include "features/camera_model.h"

namespace microsnap::graph {

// One gyroscope reading: angular velocity of the camera in its own frame
// (x right, y down, z forward; right-handed), radians per second, at t_ns.
struct GyroSample {
  std::int64_t t_ns = 0;
  Eigen::Vector3d rate_rad_s = Eigen::Vector3d::Zero();
};

// b - a in seconds: exact while the int64 difference fits, in double when
// far-apart (hostile) times would make it overflow.
inline double secondsBetween(std::int64_t a_ns, std::int64_t b_ns) {
  std::int64_t d = 0;
  if (!__builtin_sub_overflow(b_ns, a_ns, &d)) return 1e-9 * static_cast<double>(d);
  return 1e-9 * (static_cast<double>(b_ns) - static_cast<double>(a_ns));
}

// Camera-to-world rotation as a quaternion, and back to the matrix and the
// yaw/pitch/roll of features::cameraToWorld.
Eigen::Quaterniond toQuaternion(const features::Orientation& o);
cv::Matx33d toMatx(const Eigen::Quaterniond& q);
Eigen::Quaterniond toQuaternion(const cv::Matx33d& rotation);  // normalised
// A rotation's vector (unit axis times angle in [0, pi], radians), and back.
Eigen::Vector3d rotationVectorOf(const Eigen::Quaterniond& q);
Eigen::Quaterniond fromRotationVector(const Eigen::Vector3d& v);

// Integrates gyro samples into the camera-to-world orientation.  Between two
// samples the rate is the mean of both (midpoint rule); after the last sample
// the last rate holds (a lost reading falls back to the last one, as in the
// thesis), as a prediction that a later sample replaces.  Samples must come in
// time order; older ones are ignored and counted.
class OrientationTracker {
 public:
  OrientationTracker(const Eigen::Quaterniond& start, std::int64_t start_ns);

  void addGyro(const GyroSample& sample);
  // Orientation at t_ns >= the last queried time (frames come in order); the
  // tracker advances its state to t_ns, or to its last sample when t_ns is
  // past it (beyond, the orientation is predicted, and a sample that comes
  // later for that stretch is still taken).
  Eigen::Quaterniond orientationAt(std::int64_t t_ns);

  // Samples kept waiting for a query; beyond, the older half is integrated at once.
  static constexpr std::size_t kMaxPending = 1 << 16;
  [[nodiscard]] std::size_t pendingSamples() const { return pending_.size(); }

  [[nodiscard]] std::int64_t outOfOrderSamples() const { return outOfOrder_; }
  // Longest time between two consecutive samples seen so far (0 before two).
  [[nodiscard]] std::int64_t longestGap_ns() const { return longestGap_; }

 private:
  Eigen::Quaterniond q_;  // orientation at now_
  std::int64_t now_;      // time of q_
  Eigen::Vector3d lastRate_ = Eigen::Vector3d::Zero();
  std::int64_t lastSample_ns_ = 0;
  bool haveSample_ = false;
  std::deque<GyroSample> pending_;  // samples after now_
  std::int64_t outOfOrder_ = 0;
  std::int64_t longestGap_ = 0;
  // Whether a sample at or before now_ has been integrated: until then the
  // rate is zero, afterwards lastRate_ is the rate of the latest such sample.
  bool rateKnown_ = false;
};

}  // namespace microsnap::graph
