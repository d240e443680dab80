// The gyroscope's prediction and vision's measurement of one frame interval's
// turn, fused on SO(3).  Per interval the (calibrated) gyro predicts the turn,
// vision measures it, and the fused turn is the gyro's moved toward vision's
// along the geodesic by the Kalman gain of their variances:
//   r = Log(gyro^-1 * vision),  turn = gyro * Exp(K r),  K = Pg / (Pg + Pv).
// Both variances are learnt per axis from the innovations, by what each
// sensor's error is like: the gyro's is systematic (a bias or a scale error,
// alike from one interval to the next), vision's is not (each frame's
// features are matched afresh).  So the innovations' running mean is the
// gyro's error (large while its calibration has not applied, small after),
// their scatter about it vision's (at least what vision's own fit claims,
// VisionRotation::sigma_deg, which is optimistic: pixel errors are not
// independent).  An
// innovation far outside both is a wrong measurement (a moving object, a
// mismatched view): vision is then not used for that interval.  A constant
// bias b is corrected by the gain's share of it, b^2 / (b^2 + scatter^2):
// most of it while the calibration (graph/gyro_calibration.h) has not
// applied, and the calibration then removes it from the readings.  The fused
// orientation is the product of the fused turns, so an error of either one
// alone is not carried on.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace microsnap::graph {

struct RotationFusionParams {
  double learning = 0.02;          // weight of a new interval in the innovations' mean square
  double minGyroSigma_deg = 1e-3;  // the gyro's per-interval sigma is at least this
  double gate_sigmas = 5.0;        // an innovation beyond this many sigmas is refused
  double minGate_deg = 0.5;        // and beyond this angle (the gate's floor)
};

struct FusedTurn {
  Eigen::Quaterniond previousFromCurrent = Eigen::Quaterniond::Identity();
  bool visionUsed = false;
  double gain = 0;          // K: 0 the gyro's turn, 1 vision's
  double innovation_deg = 0;  // |Log(gyro^-1 vision)|
  double gyroSigma_deg = 0;   // the gyro's per-interval sigma as learnt so far
};

class RotationFusion {
 public:
  explicit RotationFusion(RotationFusionParams p = {}) : params_(p) {}

  // One interval: the gyro's turn (current frame to previous) and, when
  // vision measured it (visionSigma_deg > 0 finite), vision's.
  FusedTurn fuse(const Eigen::Quaterniond& gyroPreviousFromCurrent,
                 const Eigen::Quaterniond* visionPreviousFromCurrent, double visionSigma_deg);

  [[nodiscard]] int intervals() const { return intervals_; }
  [[nodiscard]] int refused() const { return refused_; }

 private:
  RotationFusionParams params_;
  // The innovations' running mean and mean square per axis (rad, rad^2).
  Eigen::Vector3d mean_ = Eigen::Vector3d::Zero(), square_ = Eigen::Vector3d::Zero();
  int intervals_ = 0, refused_ = 0;
};

}  // namespace microsnap::graph
