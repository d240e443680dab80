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
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "graph/orientation_tracker.h"

namespace microsnap::graph {

struct GyroCalibrationParams {
  int minIntervals = 48;              // frame intervals measured before corrections apply
  double forgetting = 0.999;          // weight of the past, per interval
  double minTurnForScale_deg = 30.0;  // an axis's scale is fitted once it turned this much
  double minRateSpread = 0.1;         // and its rate's variance is this share of its mean square
  double maxDisagreement_deg = 5.0;   // an interval where gyro and vision differ more is skipped
  // Once the corrections apply, an interval is skipped while what the
  // estimate leaves of the gyro's turn, as a rate averaged over the last
  // residualWindow intervals, exceeds residualGate times the recent
  // residuals' RMS (and at least minResidual_deg_s plus scaleSlack of the
  // rate, the window's or the interval's if lower: what a scale error not
  // yet fitted leaves): a bias drifts slowly, so
  // a lasting gap is vision measuring something else (translation's parallax
  // read as a turn, a moving object).  Averaged, because one interval's gap
  // is more often the gyro's own (a rate jump between two readings costs half
  // a reading's step of it) and must not be dropped from the fit alone.
  // An interval enters the fit once the windows it falls in were all judged
  // (residualWindow intervals later): a gap building up drops those awaiting.
  // Skipped for relearnAfter intervals in a row, the gyro itself changed: the
  // fit starts over.
  double residualGate = 4.0;
  double minResidual_deg_s = 0.5;
  double scaleSlack = 0.1;
  int residualWindow = 6;  // intervals, a quarter second at 24 fps
  int relearnAfter = 240;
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
  int skipped = 0;     // gyro and vision too far apart, or apart unlike the estimate's residuals
  int restarts = 0;    // fits started over after a lasting disagreement
  // Judged fit but not yet in it: an interval enters the fit once the
  // residualWindow windows it falls in have all been judged (a gap building
  // up drops those awaiting, so its first intervals do not slip in).
  int pending = 0;
  // The last interval's vision was skipped: not the turn the gyro measured
  // (what the rotation fusion must not take either).
  bool lastSkipped = false;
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
  // Whether an interval's residual (rad/s; its turn's rate beside it) leaves
  // the recent window's mean beyond the gate: the window and the scatter are
  // updated here.
  [[nodiscard]] bool unexplained(const Eigen::Vector3d& residual_rad_s, double rate_rad_s);
  struct Interval {
    Eigen::Vector3d gyro, vision;  // rotation vectors, rad
    double dt_s;
  };
  void take(const Interval& i);  // into the fit
  GyroCalibrationParams params_;
  GyroCalibrationState state_;
  // Per axis, the weighted sums of the normal equations of g = s v + b t.
  Eigen::Vector3d vv_ = Eigen::Vector3d::Zero(), vt_ = Eigen::Vector3d::Zero(),
                  tt_ = Eigen::Vector3d::Zero(), gv_ = Eigen::Vector3d::Zero(),
                  gt_ = Eigen::Vector3d::Zero(), gg_ = Eigen::Vector3d::Zero();
  double n_ = 0;  // the weighted count of intervals
  Eigen::Vector3d turned_ = Eigen::Vector3d::Zero();  // |vision's turn| summed per axis, rad
  double residualSq_ = 0, residualWeight_ = 0;        // the window means taken, (rad/s)^2, weighted
  // The last residualWindow intervals' residual and turn rates (taken or
  // skipped), rad/s, oldest overwritten first.
  struct Recent {
    Eigen::Vector3d residual_rad_s;
    double rate_rad_s;
  };
  std::vector<Recent> recent_;
  std::size_t recentNext_ = 0;
  std::deque<Interval> pending_;  // judged fit, awaiting the later windows' judgement
  int skippedInARow_ = 0;
};

}  // namespace microsnap::graph
