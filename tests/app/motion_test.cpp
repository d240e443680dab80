// The scripted motion and its simulated gyroscope: the profile's angles and
// rates agree with each other, the gyro grid does not depend on how a run is
// cut into calls, and the tracker integrates the gyro back into the motion.
#include "app/simulation/motion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "graph/orientation_tracker.h"

namespace microsnap::app {
namespace {

using features::degToRad;
using features::Orientation;
using features::radToDeg;
using graph::GyroSample;
using graph::toQuaternion;

MotionSegment rotate(double yawRate_deg_s, double pitchRate_deg_s, double duration_s) {
  MotionSegment s;
  s.kind = MotionSegment::Kind::Rotate;
  s.yawRate_deg_s = yawRate_deg_s;
  s.pitchRate_deg_s = pitchRate_deg_s;
  s.duration_s = duration_s;
  return s;
}

MotionSegment rolling(MotionSegment s, double roll) {  // roll rate, or a sway's roll amplitude
  (s.kind == MotionSegment::Kind::Sway ? s.rollAmplitude_deg : s.rollRate_deg_s) = roll;
  return s;
}

MotionSegment hold(double duration_s) {
  MotionSegment s;
  s.kind = MotionSegment::Kind::Hold;
  s.duration_s = duration_s;
  return s;
}

MotionSegment move(double dx_m, double dy_m, double dz_m, double duration_s) {
  return {.kind = MotionSegment::Kind::Move,
          .dx_m = dx_m,
          .dy_m = dy_m,
          .dz_m = dz_m,
          .duration_s = duration_s};
}

MotionSegment sway(double yawAmplitude_deg, double pitchAmplitude_deg, double period_s,
                   double duration_s) {
  MotionSegment s;
  s.kind = MotionSegment::Kind::Sway;
  s.yawAmplitude_deg = yawAmplitude_deg;
  s.pitchAmplitude_deg = pitchAmplitude_deg;
  s.period_s = period_s;
  s.duration_s = duration_s;
  return s;
}

void expectDegrees(const Orientation& o, double yaw_deg, double pitch_deg, double roll_deg) {
  EXPECT_NEAR(radToDeg(o.yaw_rad), yaw_deg, 1e-9);
  EXPECT_NEAR(radToDeg(o.pitch_rad), pitch_deg, 1e-9);
  EXPECT_NEAR(radToDeg(o.roll_rad), roll_deg, 1e-9);
}

TEST(MotionProfile, SegmentsChainFromWhereThePreviousEnded) {
  const MotionProfile motion(Orientation::fromDegrees(10, 5, 3),
                             {rotate(10, -2, 2), sway(5, 4, 4, 1), hold(1), rotate(-20, 0, 0.5)});
  EXPECT_DOUBLE_EQ(motion.duration_s(), 4.5);
  expectDegrees(motion.orientationAt(1), 20, 3, 3);
  expectDegrees(motion.orientationAt(2), 30, 1, 3);
  // A quarter period into the sway: yaw at its crest, pitch back at zero.
  expectDegrees(motion.orientationAt(3), 35, 1, 3);
  expectDegrees(motion.orientationAt(2.5), 30 + 5 * std::sin(features::kPi / 4), 1 + 4, 3);
  expectDegrees(motion.orientationAt(3.7), 35, 1, 3);
  expectDegrees(motion.orientationAt(4.5), 25, 1, 3);
  // Clamped: the start before it, the end after it.
  expectDegrees(motion.orientationAt(-1), 10, 5, 3);
  expectDegrees(motion.orientationAt(99), 25, 1, 3);
}

TEST(MotionProfile, AKidnapPutsTheCameraThereAtOnceAndTheGyroNeverSeesIt) {
  const std::vector<Kidnap> kidnaps = {{.at_s = 1.0, .yaw_deg = 170, .pitch_deg = -5, .line = 5},
                                       {.at_s = 2.5, .yaw_deg = -100, .pitch_deg = 10, .line = 6}};
  const MotionProfile motion(Orientation::fromDegrees(0, 0), {rotate(10, 0, 2), rotate(-20, 0, 2)},
                             kidnaps);
  expectDegrees(motion.orientationAt(0.999), 9.99, 0, 0);
  expectDegrees(motion.orientationAt(1.0), 170, -5, 0);
  expectDegrees(motion.orientationAt(2.0), 180, -5, 0);  // the turn goes on from there
  // The second kidnap: -100 the short way from where the first left it.
  EXPECT_NEAR(std::remainder(radToDeg(motion.orientationAt(2.5).yaw_rad) + 100, 360), 0, 1e-9);
  EXPECT_NEAR(radToDeg(motion.orientationAt(2.5).pitch_rad), 10, 1e-9);
  // The body rate is the turn's alone, at the kidnapped pitch.
  const Eigen::Vector3d w = motion.bodyRate_rad_s(1.5);
  EXPECT_NEAR(w.norm(), degToRad(10), 1e-12);
  // Kidnaps out of order or not finite are refused.
  EXPECT_THROW(MotionProfile({}, {hold(3)}, {kidnaps[1], kidnaps[0]}), std::invalid_argument);
  EXPECT_THROW(MotionProfile({}, {hold(3)}, {{.at_s = 1, .yaw_deg = NAN}}), std::invalid_argument);
}

TEST(MotionProfile, RollTurnsAndSwaysAndChainsOn) {
  const MotionProfile motion(Orientation::fromDegrees(0, 0, 5),
                             {rolling(rotate(10, 0, 2), -15), rolling(sway(0, 0, 4, 4), 30)});
  expectDegrees(motion.orientationAt(1), 10, 0, -10);
  expectDegrees(motion.orientationAt(2), 20, 0, -25);
  expectDegrees(motion.orientationAt(3), 20, 0, 5);  // a quarter period: the crest
  expectDegrees(motion.orientationAt(5), 20, 0, -55);
  expectDegrees(motion.orientationAt(6), 20, 0, -25);
  // Rolling clockwise (positive roll rate) is +z, about the optical axis.
  const MotionProfile plain({}, {rolling(rotate(0, 0, 1), 30)});
  EXPECT_NEAR(plain.bodyRate_rad_s(0.5).z(), degToRad(30), 1e-12);
  EXPECT_NEAR(plain.bodyRate_rad_s(0.5).head<2>().norm(), 0.0, 1e-12);
}

TEST(MotionProfile, NoSegmentsStaysAtTheStart) {
  const MotionProfile motion(Orientation::fromDegrees(10, 5, 3), {});
  EXPECT_EQ(motion.duration_s(), 0.0);
  expectDegrees(motion.orientationAt(1), 10, 5, 3);
  EXPECT_EQ(motion.bodyRate_rad_s(0), Eigen::Vector3d::Zero());
}

// Body rate from the profile's orientations alone: R(t-h)^T R(t+h) = exp(2h [w]x).
Eigen::Vector3d finiteDifferenceRate_rad_s(const MotionProfile& motion, double t_s, double h_s) {
  const Eigen::Quaterniond before = toQuaternion(motion.orientationAt(t_s - h_s));
  const Eigen::Quaterniond after = toQuaternion(motion.orientationAt(t_s + h_s));
  const Eigen::AngleAxisd step(before.conjugate() * after);
  return step.angle() * step.axis() / (2.0 * h_s);
}

TEST(MotionProfile, BodyRateMatchesFiniteDifferencesOfOrientation) {
  // Rolled and pitched, so that every term of the body rate is exercised.
  const MotionProfile motion(Orientation::fromDegrees(-30, 10, 25),
                             {rotate(40, 0, 1), rolling(rotate(-25, 15, 2), 20),
                              rolling(sway(20, 12, 1.5, 3), 30)});
  double worst_rad_s = 0.0;
  for (double t = 0.01; t < motion.duration_s(); t += 0.0173) {
    const Eigen::Vector3d exact = motion.bodyRate_rad_s(t);
    const Eigen::Vector3d numeric = finiteDifferenceRate_rad_s(motion, t, 1e-5);
    // Segment boundaries (1 s, 3 s) have a kink: no derivative there.
    if (std::abs(t - 1.0) < 1e-4 || std::abs(t - 3.0) < 1e-4) continue;
    worst_rad_s = std::max(worst_rad_s, (exact - numeric).norm());
    ASSERT_LT((exact - numeric).norm(), 1e-6) << "t = " << t;
  }
  std::printf("[ figure   ] body rate vs finite differences: worst %.2e rad/s\n", worst_rad_s);
  // Signs in the plain case: yawing right is +y (down) in the camera frame,
  // pitching up is +x.
  const MotionProfile plain({}, {rotate(30, 0, 1), rotate(0, 30, 1)});
  EXPECT_NEAR(plain.bodyRate_rad_s(0.5).y(), degToRad(30), 1e-12);
  EXPECT_NEAR(plain.bodyRate_rad_s(1.5).x(), degToRad(30), 1e-12);
  // Outside the motion the camera is still.
  EXPECT_EQ(plain.bodyRate_rad_s(-0.1), Eigen::Vector3d::Zero());
  EXPECT_EQ(plain.bodyRate_rad_s(2.0), Eigen::Vector3d::Zero());
}

TEST(MotionProfile, YawTurnedPassesThreeSixty) {
  const MotionProfile motion(Orientation::fromDegrees(170, 0), {rotate(45, 0, 10), hold(1)});
  EXPECT_NEAR(motion.yawTurned_deg(4), 180, 1e-9);
  EXPECT_NEAR(motion.yawTurned_deg(10), 450, 1e-9);
  EXPECT_NEAR(motion.yawTurned_deg(20), 450, 1e-9);
  EXPECT_NEAR(radToDeg(motion.orientationAt(10).yaw_rad), 620, 1e-9);  // unwrapped
  const MotionProfile left({}, {rotate(-36, 0, 20)});
  EXPECT_NEAR(left.yawTurned_deg(20), -720, 1e-9);
}

TEST(MotionProfile, RejectsNegativeDurationsAndPeriods) {
  EXPECT_THROW(MotionProfile({}, {rotate(10, 0, -1)}), std::invalid_argument);
  EXPECT_THROW(MotionProfile({}, {sway(1, 1, 0, 1)}), std::invalid_argument);
  EXPECT_THROW(MotionProfile({}, {move(std::nan(""), 0, 0, 1)}), std::invalid_argument);
  EXPECT_THROW(MotionProfile({}, {move(0, 0, HUGE_VAL, 1)}), std::invalid_argument);
}

TEST(MotionProfile, MovesGoStraightAtAConstantSpeedWithoutTurning) {
  const MotionProfile motion(
      Orientation::fromDegrees(10, -5),
      {rotate(30, 0, 2), move(1.5, 0, -0.6, 3), hold(1), move(-0.5, 0.2, 0, 1), rotate(-30, 0, 1)});
  EXPECT_DOUBLE_EQ(motion.duration_s(), 8.0);
  const auto expectAt = [&](double t_s, cv::Vec3d want) {
    const cv::Vec3d p = motion.positionAt_m(t_s);
    EXPECT_LT(cv::norm(p - want), 1e-12) << "at " << t_s << " s: " << p << " vs " << want;
  };
  expectAt(0, {0, 0, 0});
  expectAt(2, {0, 0, 0});  // turning does not move
  expectAt(3, {0.5, 0, -0.2});
  expectAt(5, {1.5, 0, -0.6});
  expectAt(5.5, {1.5, 0, -0.6});  // held
  expectAt(6.5, {1.25, 0.1, -0.6});
  expectAt(7, {1.0, 0.2, -0.6});
  expectAt(8, {1.0, 0.2, -0.6});
  expectAt(99, {1.0, 0.2, -0.6});  // clamped to the end
  expectAt(-1, {0, 0, 0});         // and to the start
  // The orientation stays where the first turn left it while moving.
  expectDegrees(motion.orientationAt(2), 70, -5, 0);
  expectDegrees(motion.orientationAt(4), 70, -5, 0);
  expectDegrees(motion.orientationAt(6.5), 70, -5, 0);
  EXPECT_NEAR(motion.bodyRate_rad_s(4).norm(), 0.0, 1e-12);
  EXPECT_NEAR(motion.yawTurned_deg(8), 30.0, 1e-9);
  // Nothing but turns: never moves.
  EXPECT_EQ(MotionProfile({}, {rotate(30, 0, 2)}).positionAt_m(1), cv::Vec3d(0, 0, 0));
}

// The mixed script of the headless runs: a long yaw turn, a climbing turn,
// then a sway, 20 s in all.  Its rates jump at every boundary.
MotionProfile mixedScript() {
  return MotionProfile(Orientation::fromDegrees(-90, 0),
                       {rotate(30, 0, 12), rotate(20, 10, 5), sway(15, 6, 3, 3)});
}

// The same kind of motion with rates that (nearly) meet at the boundaries.
// The sway, a quarter of a 12 s period, starts at the climbing turn's rates
// (30 deg/s = 2 pi A / P, 1 deg/s = 4 pi B / P) and ends with the yaw rate at
// zero; what is left is a 1 deg/s pitch-rate jump at 12 s and at 20 s.
MotionProfile smoothMixedScript() {
  constexpr double kPeriod_s = 12.0;
  const double yawAmplitude_deg = 30.0 * kPeriod_s / (2.0 * features::kPi);
  const double pitchAmplitude_deg = 1.0 * kPeriod_s / (4.0 * features::kPi);
  return MotionProfile(Orientation::fromDegrees(-90, 0),
                       {rotate(30, 0, 12), rotate(30, 1, 5),
                        sway(yawAmplitude_deg, pitchAmplitude_deg, kPeriod_s, 3)});
}

bool sameSamples(const std::vector<GyroSample>& a, const std::vector<GyroSample>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].t_ns != b[i].t_ns || a[i].rate_rad_s != b[i].rate_rad_s) return false;
  }
  return true;
}

std::vector<GyroSample> inPieces(const MotionProfile& motion, const GyroModel& model,
                                 const std::vector<double>& cuts_s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<GyroSample> all;
  for (std::size_t i = 0; i + 1 < cuts_s.size(); ++i) {
    const auto piece = simulateGyro(motion, model, cuts_s[i], cuts_s[i + 1], rng);
    all.insert(all.end(), piece.begin(), piece.end());
  }
  return all;
}

TEST(Gyro, AdjacentIntervalsGiveTheSameSamplesAsOneCall) {
  const MotionProfile motion = mixedScript();
  // Cuts on the grid (0.5 s, 12 s), between grid points and at frame times.
  const std::vector<double> cuts = {0.0,     1.0 / 24, 2.0 / 24, 0.5,   0.5 + 1e-12,
                                    3.0 / 7, 12.0,     12.0012,  19.99, 20.0};
  std::vector<double> sorted = cuts;
  std::sort(sorted.begin(), sorted.end());
  GyroModel clean;
  EXPECT_TRUE(sameSamples(inPieces(motion, clean, sorted, 1), inPieces(motion, clean, {0, 20}, 1)));
  // Noise and drops draw the same numbers per reading, wherever the cuts are.
  GyroModel noisy;
  noisy.noise_deg_s = 0.5;
  noisy.dropProbability = 0.3;
  const auto pieces = inPieces(motion, noisy, sorted, 2);
  EXPECT_TRUE(sameSamples(pieces, inPieces(motion, noisy, {0, 20}, 2)));
  for (std::size_t i = 1; i < pieces.size(); ++i) ASSERT_LT(pieces[i - 1].t_ns, pieces[i].t_ns);
}

TEST(Gyro, SampleCountMatchesRateTimesDuration) {
  const MotionProfile motion = mixedScript();
  std::mt19937_64 rng(1);
  GyroModel model;
  const auto samples = simulateGyro(motion, model, 0.0, 20.0, rng);
  ASSERT_EQ(samples.size(), 4000u);
  EXPECT_EQ(samples.front().t_ns, 5'000'000);  // (t0, t1]: not at 0, but at 20 s
  EXPECT_EQ(samples.back().t_ns, 20'000'000'000);
  for (std::size_t i = 1; i < samples.size(); ++i) {
    ASSERT_EQ(samples[i].t_ns - samples[i - 1].t_ns, 5'000'000);
  }
  model.rate_hz = 333.0;
  EXPECT_EQ(simulateGyro(motion, model, 1.0, 4.0, rng).size(), 999u);
  EXPECT_TRUE(simulateGyro(motion, model, 4.0, 4.0, rng).empty());
  model.dropProbability = 0.3;
  model.rate_hz = 200.0;
  const double kept = static_cast<double>(simulateGyro(motion, model, 0.0, 20.0, rng).size());
  EXPECT_NEAR(kept, 0.7 * 4000, 4 * std::sqrt(4000 * 0.3 * 0.7));  // four sigma
}

// Runs the tracker on the gyro of `motion` as the headless loop does, frame
// by frame at 24 fps, and returns at each frame the rotation from the true to
// the tracked orientation, in the camera frame: axis times angle, degrees.
std::vector<Eigen::Vector3d> trackingDrift_deg(const MotionProfile& motion, const GyroModel& model,
                                               std::uint64_t seed) {
  constexpr double kFps = 24.0;
  std::mt19937_64 rng(seed);
  graph::OrientationTracker tracker(toQuaternion(motion.orientationAt(0)), 0);
  std::vector<Eigen::Vector3d> drift;
  const auto frames = static_cast<int>(std::lround(motion.duration_s() * kFps));
  for (int k = 0; k <= frames; ++k) {
    const double t_s = k / kFps;
    // The readings since the previous frame; the first frame brings the
    // reading at the start.
    const double from_s = k == 0 ? -0.5 / model.rate_hz : (k - 1) / kFps;
    for (const GyroSample& s : simulateGyro(motion, model, from_s, t_s, rng)) {
      tracker.addGyro(s);
    }
    const std::int64_t t_ns = std::llround(t_s * 1e9);
    const Eigen::Quaterniond truth = toQuaternion(motion.orientationAt(t_s));
    const Eigen::AngleAxisd error(truth.conjugate() * tracker.orientationAt(t_ns));
    drift.push_back(radToDeg(error.angle()) * error.axis());
  }
  return drift;
}

// The angle between tracked and true orientation at each frame, degrees.
std::vector<double> trackingErrors_deg(const MotionProfile& motion, const GyroModel& model,
                                       std::uint64_t seed) {
  std::vector<double> errors;
  for (const Eigen::Vector3d& d : trackingDrift_deg(motion, model, seed)) {
    errors.push_back(d.norm());
  }
  return errors;
}

double worst(const std::vector<double>& v) {
  return *std::max_element(v.begin(), v.end());
}

// A reading exactly where the rate jumps by dw sees the new rate, so the
// midpoint rule spreads the jump over the step before it: an error of
// |dw| dt / 2, here 30 deg/s * 2.5 ms.  No integrator of samples avoids it.
TEST(Gyro, ARateJumpCostsHalfAStepOfIt) {
  const std::vector<double> errors =
      trackingErrors_deg(MotionProfile({}, {rotate(30, 0, 1), hold(1)}), GyroModel{}, 1);
  // Frame times rounded to whole nanoseconds leave up to 1.5e-8 degrees.
  EXPECT_LT(errors[23], 1e-7);  // 23/24 s, before the jump
  EXPECT_NEAR(errors.back(), 30.0 * 0.005 / 2, 1e-7);
}

TEST(Gyro, NoiselessGyroIntegratesBackIntoTheMotion) {
  const std::vector<double> errors = trackingErrors_deg(smoothMixedScript(), GyroModel{}, 1);
  ASSERT_EQ(errors.size(), 481u);
  const std::vector<double> jumpy = trackingErrors_deg(mixedScript(), GyroModel{}, 1);
  std::printf(
      "[ figure   ] noiseless 200 Hz gyro over 20 s: worst %.5f deg (rates jumping by up to 40 "
      "deg/s: %.4f deg)\n",
      worst(errors), worst(jumpy));
  // Two 1 deg/s jumps account for 0.005 degrees of this.
  EXPECT_LT(worst(errors), 0.01);
}

TEST(Gyro, ThirtyPercentDroppedSamplesStayWithinHalfADegree) {
  GyroModel model;
  model.dropProbability = 0.3;
  const std::vector<double> errors = trackingErrors_deg(mixedScript(), model, 7);
  std::printf("[ figure   ] 30%% dropped gyro samples over 20 s: worst %.4f deg\n", worst(errors));
  EXPECT_LT(worst(errors), 0.5);
}

TEST(Gyro, BiasDriftsAsBiasTimesTime) {
  // Still camera: a constant bias turns it about the bias axis at |bias|.
  GyroModel model;
  model.bias_deg_s = cv::Vec3d(0.2, 0.5, -0.3);
  const Eigen::Vector3d bias_deg_s(0.2, 0.5, -0.3);
  const std::vector<Eigen::Vector3d> still =
      trackingDrift_deg(MotionProfile({}, {hold(20)}), model, 1);
  // Turning right: a bias on the camera's y (yaw) axis adds to the yaw rate.
  model.bias_deg_s = cv::Vec3d(0.0, 0.5, 0.0);
  const std::vector<Eigen::Vector3d> turning =
      trackingDrift_deg(MotionProfile({}, {rotate(30, 0, 20)}), model, 1);
  for (std::size_t k = 24; k < still.size(); k += 24) {  // every second from 1 s
    const double t_s = static_cast<double>(k) / 24.0;
    EXPECT_LT((still[k] - bias_deg_s * t_s).norm(), 0.1 * bias_deg_s.norm() * t_s) << t_s;
    EXPECT_LT((turning[k] - Eigen::Vector3d(0, 0.5 * t_s, 0)).norm(), 0.1 * 0.5 * t_s) << t_s;
  }
  std::printf(
      "[ figure   ] bias drift after 20 s: still %.3f deg (bias*t %.3f), turning %.3f (10)\n",
      still.back().norm(), bias_deg_s.norm() * 20, turning.back().norm());
}

TEST(Gyro, ReadingsFollowTheModel) {
  const MotionProfile motion = mixedScript();
  std::mt19937_64 rng(9);
  GyroModel model;
  model.scale = 1.02;
  for (const GyroSample& s : simulateGyro(motion, model, 0.0, 20.0, rng)) {
    const Eigen::Vector3d truth = motion.bodyRate_rad_s(static_cast<double>(s.t_ns) * 1e-9);
    ASSERT_LT((s.rate_rad_s - 1.02 * truth).norm(), 1e-12) << s.t_ns;
  }
  // Bias and noise, per axis, from the residuals of a still camera.
  model = GyroModel{};
  model.noise_deg_s = 0.5;
  model.bias_deg_s = cv::Vec3d(1.0, -2.0, 3.0);
  const auto samples = simulateGyro(MotionProfile({}, {hold(100)}), model, 0.0, 100.0, rng);
  const double n = static_cast<double>(samples.size());
  for (int axis = 0; axis < 3; ++axis) {
    double sum = 0.0, sumSquares = 0.0;
    for (const GyroSample& s : samples) {
      const double r_deg_s = radToDeg(s.rate_rad_s[axis]);
      sum += r_deg_s;
      sumSquares += r_deg_s * r_deg_s;
    }
    const double mean = sum / n, sd = std::sqrt(sumSquares / n - mean * mean);
    EXPECT_NEAR(mean, model.bias_deg_s[axis], 4 * 0.5 / std::sqrt(n)) << axis;
    EXPECT_NEAR(sd, 0.5, 0.025) << axis;
  }
}

}  // namespace
}  // namespace microsnap::app
