// The gyro's bias and scale from vision: fed intervals of a turning camera
// whose gyro reads scale x true + bias, and vision's measure with noise, the
// estimate converges; a still camera shows the bias alone; mismatches are skipped.
#include <gtest/gtest.h>

#include <random>

#include "features/camera_model.h"
#include "graph/gyro_calibration.h"

namespace microsnap::graph {
namespace {

Eigen::Quaterniond fromVector(const Eigen::Vector3d& v) {
  const double a = v.norm();
  return a > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(a, v / a)) : Eigen::Quaterniond::Identity();
}

// 30 s at 24 fps of yaw at 10..50 deg/s with pitch and roll swaying, the gyro
// 2% off in scale and 0.5 deg/s biased on every axis, vision's noise 0.01 deg.
// (At one constant rate scale and bias could not be told apart: see below.)
TEST(GyroCalibration, EstimatesBiasAndScaleFromVisionWithin0_05DegSAnd0_2Percent) {
  GyroCalibration c;
  const double dt = 1.0 / 24;
  const Eigen::Vector3d bias = Eigen::Vector3d::Constant(features::degToRad(0.5));
  const Eigen::Vector3d scale(1.02, 1.02, 1.02);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, features::degToRad(0.01));
  for (int k = 0; k < 720; ++k) {
    const double t = k * dt;
    const Eigen::Vector3d rate(features::degToRad(20 * std::sin(1.3 * t)),  // pitch about x
                               features::degToRad(30 + 20 * std::sin(0.7 * t)),  // yaw about y
                               features::degToRad(15 * std::cos(0.9 * t)));  // roll about z
    const Eigen::Vector3d truth = rate * dt;
    const Eigen::Vector3d gyro = scale.cwiseProduct(truth) + bias * dt;
    const Eigen::Vector3d vision = truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    c.addInterval(fromVector(gyro), fromVector(vision), dt);
  }
  const GyroCalibrationState& s = c.state();
  ASSERT_TRUE(s.applied);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(s.scaleFitted[static_cast<std::size_t>(i)]) << i;
    EXPECT_NEAR(features::radToDeg(s.bias_rad_s[i]), 0.5, 0.05) << "axis " << i;
    EXPECT_NEAR(s.scale[i], 1.02, 0.002) << "axis " << i;
  }
  // A reading is corrected back to the true rate.
  GyroSample raw;
  raw.rate_rad_s = scale.cwiseProduct(Eigen::Vector3d(0.1, 0.5, -0.2)) + bias;
  EXPECT_LT((c.corrected(raw).rate_rad_s - Eigen::Vector3d(0.1, 0.5, -0.2)).norm(), 1e-3);
}

// A turn at one constant rate: scale and bias are one error, estimated as a bias.
TEST(GyroCalibration, AtOneConstantRateScaleAndBiasAreOne) {
  GyroCalibration c;
  const double dt = 1.0 / 24, rate = features::degToRad(30.0);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, features::degToRad(0.01));
  for (int k = 0; k < 480; ++k) {
    const Eigen::Vector3d truth(0, rate * dt, 0);
    const Eigen::Vector3d gyro = 1.02 * truth + Eigen::Vector3d(0, features::degToRad(0.5) * dt, 0);
    c.addInterval(fromVector(gyro), fromVector(truth + Eigen::Vector3d(0, noise(rng), 0)), dt);
  }
  EXPECT_FALSE(c.state().scaleFitted[1]);
  EXPECT_NEAR(features::radToDeg(c.state().bias_rad_s[1]), 0.5 + 0.02 * 30, 0.02)
      << "the bias and the scale's error at that rate";
}

TEST(GyroCalibration, AStillCameraShowsTheBiasAloneAndMismatchesAreSkipped) {
  GyroCalibration c;
  const double dt = 0.05;
  const Eigen::Vector3d bias(0.0, 0.02, 0.08);  // rad/s, as EuRoC's raw gyro
  GyroSample raw;
  raw.rate_rad_s = bias;
  EXPECT_EQ(c.corrected(raw).rate_rad_s, bias) << "nothing applies before it has measured";
  for (int k = 0; k < 60; ++k) c.addInterval(fromVector(bias * dt), Eigen::Quaterniond::Identity(), dt);
  c.addInterval(fromVector(Eigen::Vector3d(0, 0.2, 0)), Eigen::Quaterniond::Identity(), dt);  // 11 deg off
  const GyroCalibrationState& s = c.state();
  EXPECT_TRUE(s.applied);
  EXPECT_EQ(s.intervals, 60);
  EXPECT_EQ(s.skipped, 1);
  EXPECT_FALSE(s.scaleFitted[0] || s.scaleFitted[1] || s.scaleFitted[2]) << "it never turned";
  EXPECT_LT((s.bias_rad_s - bias).norm(), 1e-9);
  EXPECT_LT(c.corrected(raw).rate_rad_s.norm(), 1e-9);
}

}  // namespace
}  // namespace microsnap::graph
