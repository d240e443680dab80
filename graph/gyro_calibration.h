// The gyroscope's bias and scale, estimated online from vision.  Between two
// frames the gyro's integrated rotation (its raw readings) and vision's
// measured rotation are compared axis by axis, as rotation vectors in the
// camera frame: theta_gyro = scale * theta_vision + bias * dt.  A recursive
// least-squares fit over the frame intervals (older ones weighed down, so a
// drifting bias is followed) gives scale and bias per axis; an axis that has
// not turned enough, or only at one rate (then scale and bias cannot be told
// apart), gets its bias alone (scale 1).  Readings
// are then corrected as (rate - bias) / scale before they are integrated.
#pragma once

#include <Eigen/Core>
#include <array>
#include <Eigen/Geometry>
#include <cstdint>

#include "graph/orientation_tracker.h"

namespace microsnap::graph {

struct GyroCalibrationParams {
  int minIntervals = 48;              // frame intervals measured before corrections apply
  double forgetting = 0.999;          // weight of the past, per interval
  double minTurnForScale_deg = 30.0;  // an axis's scale is fitted once it turned this much
  double minRateSpread = 0.1;         // and its rate's variance is this share of its mean square
  double maxDisagreement_deg = 5.0;   // an interval where gyro and vision differ more is skipped
  double maxScaleSigma = 0.01;        // and the scale's standard error is at most this (1%)
};

struct GyroCalibrationState {
  Eigen::Vector3d bias_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  std::array<bool, 3> scaleFitted{false, false, false};  // per axis: else 1
  // Per axis: the fitted scale's standard error (from the fit's residuals),
  // 0 where it could not be fitted at all.
  Eigen::Vector3d scaleSigma = Eigen::Vector3d::Zero();
  int intervals = 0;   // used
  int skipped = 0;     // gyro and vision too far apart
  bool applied = false;  // corrections in force
};

class GyroCalibration {
 public:
  explicit GyroCalibration(GyroCalibrationParams p = {}) : params_(p) {}

  // One frame interval of dt_s: the raw gyro's rotation and vision's, both
  // from the current camera frame to the previous one.
  void addInterval(const Eigen::Quaterniond& gyroPreviousFromCurrent,
                   const Eigen::Quaterniond& visionPreviousFromCurrent, double dt_s);
  // A reading corrected by the estimate (unchanged until it applies).
  [[nodiscard]] GyroSample corrected(const GyroSample& raw) const;
  [[nodiscard]] const GyroCalibrationState& state() const { return state_; }

 private:
  void solve();
  GyroCalibrationParams params_;
  GyroCalibrationState state_;
  // Per axis, the weighted sums of the normal equations of g = s v + b t.
  Eigen::Vector3d vv_ = Eigen::Vector3d::Zero(), vt_ = Eigen::Vector3d::Zero(),
                  tt_ = Eigen::Vector3d::Zero(), gv_ = Eigen::Vector3d::Zero(),
                  gt_ = Eigen::Vector3d::Zero(), gg_ = Eigen::Vector3d::Zero();
  double n_ = 0;  // the weighted count of intervals
  Eigen::Vector3d turned_ = Eigen::Vector3d::Zero();  // |vision's turn| summed per axis, rad
};

}  // namespace microsnap::graph
