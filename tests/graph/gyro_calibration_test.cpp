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
  EXPECT_EQ(s.skipped, 0) << "an unfitted scale's residual is no reason to skip";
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
  EXPECT_EQ(s.intervals + s.pending, 60) << "taken (the last awaiting their windows' judgement)";
  EXPECT_EQ(s.skipped, 1);
  EXPECT_FALSE(s.scaleFitted[0] || s.scaleFitted[1] || s.scaleFitted[2]) << "it never turned";
  EXPECT_LT((s.bias_rad_s - bias).norm(), 1e-9);
  EXPECT_LT(c.corrected(raw).rate_rad_s.norm(), 1e-9);
}

// A still camera whose vision, once the bias is known, reads a slow turn the
// gyro does not show (a moving camera's parallax read as a turn): skipped,
// and said so, from the second interval on (the gap's window mean has grown
// past the gate), the first dropped with it; the bias stays as it was.
// Agreement again is taken again.
TEST(GyroCalibration, AVisionTurnTheGyroDoesNotShowLeavesTheBiasAlone) {
  GyroCalibrationParams p;
  GyroCalibration c(p);
  const double dt = 1.0 / 24;
  const Eigen::Vector3d bias(0.0, features::degToRad(0.3), 0.0);
  for (int k = 0; k < 60; ++k)
    c.addInterval(fromVector(bias * dt), Eigen::Quaterniond::Identity(), dt);
  ASSERT_TRUE(c.state().applied);
  EXPECT_FALSE(c.state().lastSkipped);
  const int before = c.state().intervals + c.state().pending;
  ASSERT_EQ(before, 60);
  const Eigen::Vector3d apparent(0.0, features::degToRad(3.0) * dt, 0.0);  // 3 deg/s
  for (int k = 0; k < 72; ++k) {
    c.addInterval(fromVector(bias * dt), fromVector(apparent), dt);
    if (k > 0) {
      ASSERT_TRUE(c.state().lastSkipped) << "interval " << k;
    }
  }
  // None of the gap went into the fit, nor the intervals awaiting judgement when it began.
  EXPECT_EQ(c.state().pending, 0);
  EXPECT_EQ(c.state().intervals + c.state().skipped, before + 72);
  EXPECT_GE(c.state().skipped, 72);
  EXPECT_EQ(c.state().restarts, 0);
  EXPECT_LT((c.state().bias_rad_s - bias).norm(), 1e-9);
  // Agreement again: taken once the gap has left the window.
  for (int k = 0; k < p.residualWindow; ++k) {
    c.addInterval(fromVector(bias * dt), Eigen::Quaterniond::Identity(), dt);
  }
  EXPECT_FALSE(c.state().lastSkipped);
  EXPECT_GT(c.state().pending, 0);
  // A bad interval (no time passed) is never taken.
  c.addInterval(fromVector(bias * dt), Eigen::Quaterniond::Identity(), 0.0);
  EXPECT_TRUE(c.state().lastSkipped);
}

// One interval's gap alone (a rate jump between two gyro readings costs the
// gyro half a reading's step of it; 0.36 deg here, 8.6 deg/s over the
// interval) is the gyro's own error, not vision's: it is taken.  Judged
// interval by interval (a window of 1) it would have been skipped.
int skipsOfOneGap(int window) {
  GyroCalibrationParams p;
  p.residualWindow = window;
  GyroCalibration c(p);
  const double dt = 1.0 / 24;
  const Eigen::Vector3d turn(0.0, features::degToRad(30.0) * dt, 0.0);
  for (int k = 0; k < 60; ++k) c.addInterval(fromVector(turn), fromVector(turn), dt);
  EXPECT_TRUE(c.state().applied);
  const Eigen::Vector3d jump(0.0, 0.0, features::degToRad(0.36));
  c.addInterval(fromVector(turn + jump), fromVector(turn), dt);
  for (int k = 0; k < 12; ++k) c.addInterval(fromVector(turn), fromVector(turn), dt);
  EXPECT_EQ(c.state().intervals + c.state().pending + c.state().skipped, 73);
  return c.state().skipped;
}

TEST(GyroCalibration, OneIntervalsGapIsNotSkipped) {
  EXPECT_EQ(skipsOfOneGap(GyroCalibrationParams{}.residualWindow), 0);
  EXPECT_EQ(skipsOfOneGap(1), 1);
}

// The gyro itself changed (its bias jumped and stays): after relearnAfter
// intervals skipped in a row the fit starts over and learns the new bias.
TEST(GyroCalibration, ALastingDisagreementRestartsTheFit) {
  GyroCalibrationParams p;
  GyroCalibration c(p);
  const double dt = 1.0 / 24;
  const Eigen::Vector3d before(0.0, features::degToRad(0.3), 0.0);
  const Eigen::Vector3d after(features::degToRad(2.0), features::degToRad(0.3), 0.0);
  for (int k = 0; k < 60; ++k) {
    c.addInterval(fromVector(before * dt), Eigen::Quaterniond::Identity(), dt);
  }
  int fed = 0;
  while (c.state().restarts == 0 && fed < 10 * p.relearnAfter) {
    c.addInterval(fromVector(after * dt), Eigen::Quaterniond::Identity(), dt);
    ++fed;
    if (c.state().restarts == 0) {
      ASSERT_LT((c.state().bias_rad_s - before).norm(), 1e-9) << "not yet: it could be vision";
    }
  }
  // relearnAfter skipped in a row, after the window's mean grew past the gate.
  EXPECT_GE(fed, p.relearnAfter);
  EXPECT_LE(fed, p.relearnAfter + p.residualWindow);
  EXPECT_EQ(c.state().restarts, 1);
  EXPECT_FALSE(c.state().applied) << "a new fit applies once it has measured";
  EXPECT_GE(c.state().skipped, p.relearnAfter) << "the count of skips survives the restart";
  for (int k = 0; k < p.minIntervals; ++k) {
    c.addInterval(fromVector(after * dt), Eigen::Quaterniond::Identity(), dt);
  }
  EXPECT_TRUE(c.state().applied);
  EXPECT_LT((c.state().bias_rad_s - after).norm(), 1e-9);
  EXPECT_EQ(c.state().restarts, 1);
}

}  // namespace
}  // namespace microsnap::graph
