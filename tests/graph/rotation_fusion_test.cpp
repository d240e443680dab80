// The gyro's turn and vision's fused on SO(3): a biased gyro is corrected by
// vision, an ideal one is kept, a wrong measurement is refused, and a missing
// or hostile one leaves the gyro's turn as it is.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>

#include "features/camera_model.h"
#include "graph/orientation_tracker.h"
#include "graph/rotation_fusion.h"

namespace microsnap::graph {
namespace {

using features::degToRad;
using features::radToDeg;

struct FusionErrors {
  double gyroError_deg = 0, visionError_deg = 0, fusedError_deg = 0;
  int refused = 0;
};

// 20 s at 24 fps of a turning camera: the gyro off by `bias_deg` per frame on
// every axis (a bias, or a scale error at a steady turn), vision with white
// noise of `visionNoise_deg` per axis claiming `claimedSigma_deg`.  The
// orientations integrated from each, against the truth.
FusionErrors integrate(double bias_deg, double visionNoise_deg, double claimedSigma_deg) {
  RotationFusion fusion;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, degToRad(visionNoise_deg));
  Eigen::Quaterniond truth = Eigen::Quaterniond::Identity(), gyro = truth, vision = truth,
                     fused = truth;
  for (int k = 0; k < 480; ++k) {
    const double t = k / 24.0;
    const Eigen::Vector3d turn(degToRad(0.4 * std::sin(t)), degToRad(1.25),
                               degToRad(0.2 * std::cos(0.5 * t)));
    const Eigen::Quaterniond trueTurn = fromRotationVector(turn);
    const Eigen::Quaterniond gyroTurn =
        fromRotationVector(turn + Eigen::Vector3d::Constant(degToRad(bias_deg)));
    const Eigen::Quaterniond visionTurn =
        fromRotationVector(turn + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    const FusedTurn f = fusion.fuse(gyroTurn, &visionTurn, claimedSigma_deg);
    truth = truth * trueTurn;
    gyro = gyro * gyroTurn;
    vision = vision * visionTurn;
    fused = fused * f.previousFromCurrent;
  }
  return {radToDeg(gyro.angularDistance(truth)), radToDeg(vision.angularDistance(truth)),
          radToDeg(fused.angularDistance(truth)), fusion.refused()};
}

TEST(RotationFusion, ABiasedGyroIsCorrectedByVision) {
  // 0.02 deg a frame: 0.5 deg/s, as an uncalibrated gyro.
  const FusionErrors r = integrate(0.02, 0.007, 0.002);
  std::cout << "[ figure   ] biased gyro: gyro alone " << r.gyroError_deg << " deg, vision alone "
            << r.visionError_deg << ", fused " << r.fusedError_deg << " after 20 s\n";
  EXPECT_GT(r.gyroError_deg, 5.0);
  // The gain toward vision is b^2 / (b^2 + s^2) = 0.89 for a bias b of 0.02
  // and vision's scatter s of 0.007 deg a frame: that share of the bias goes
  // (the calibration, graph/gyro_calibration.h, takes the rest in the pipeline).
  EXPECT_LT(r.fusedError_deg, 0.15 * r.gyroError_deg);
  EXPECT_EQ(r.refused, 0);
}

TEST(RotationFusion, AnIdealGyroIsKeptOverNoisyVision) {
  const FusionErrors r = integrate(0.0, 0.007, 0.002);
  std::cout << "[ figure   ] ideal gyro: vision alone " << r.visionError_deg << " deg, fused "
            << r.fusedError_deg << " after 20 s\n";
  EXPECT_GT(r.visionError_deg, 0.05);
  EXPECT_LT(r.fusedError_deg, 0.25 * r.visionError_deg);
}

TEST(RotationFusion, AWrongMeasurementIsRefusedAndTheGyrosTurnKept) {
  RotationFusion fusion;
  const Eigen::Quaterniond turn = fromRotationVector(Eigen::Vector3d(0, degToRad(1.25), 0));
  for (int k = 0; k < 50; ++k) (void)fusion.fuse(turn, &turn, 0.002);
  // A moving object filled the view: vision saw 10 degrees where the gyro 1.25.
  const Eigen::Quaterniond wrong = fromRotationVector(Eigen::Vector3d(0, degToRad(10), 0));
  const FusedTurn f = fusion.fuse(turn, &wrong, 0.002);
  EXPECT_FALSE(f.visionUsed);
  EXPECT_EQ(fusion.refused(), 1);
  EXPECT_LT(radToDeg(f.previousFromCurrent.angularDistance(turn)), 1e-9);
  EXPECT_NEAR(f.innovation_deg, 8.75, 1e-6);
}

TEST(RotationFusion, NoOrAHostileMeasurementLeavesTheGyrosTurn) {
  const Eigen::Quaterniond turn = fromRotationVector(Eigen::Vector3d(degToRad(0.5), 0, 0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::Quaterniond nanTurn(nan, 0, 0, 0);
  for (const double sigma : {0.0, -1.0, nan, inf}) {
    RotationFusion fusion;
    const FusedTurn f = fusion.fuse(turn, &turn, sigma);
    EXPECT_FALSE(f.visionUsed) << sigma;
    EXPECT_LT(radToDeg(f.previousFromCurrent.angularDistance(turn)), 1e-9) << sigma;
  }
  RotationFusion fusion;
  EXPECT_FALSE(fusion.fuse(turn, nullptr, 0.01).visionUsed);
  const FusedTurn f = fusion.fuse(turn, &nanTurn, 0.01);
  EXPECT_FALSE(f.visionUsed);
  EXPECT_TRUE(f.previousFromCurrent.coeffs().allFinite());
  EXPECT_EQ(fusion.intervals(), 0);
}

}  // namespace
}  // namespace microsnap::graph
