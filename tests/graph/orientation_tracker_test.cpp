// The gyro integrator: quaternions agree with cameraToWorld, body rates turn
// the camera about its own axes, the midpoint rule and its edge cases, and
// samples out of order.
#include "graph/orientation_tracker.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace microsnap::graph {
namespace {

using features::degToRad;
using features::Orientation;
using features::radToDeg;

constexpr std::int64_t kSecond_ns = 1'000'000'000;
constexpr std::int64_t kStep_ns = 5'000'000;  // 200 Hz

Eigen::Vector3d yawRate_rad_s(double deg_s) {
  return {0.0, degToRad(deg_s), 0.0};
}

double angleBetween_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return radToDeg(a.angularDistance(b));
}

TEST(OrientationTracker, QuaternionRoundTripEqualsCameraToWorld) {
  for (const Orientation& o :
       {Orientation{}, Orientation::fromDegrees(30, 0), Orientation::fromDegrees(0, 20),
        Orientation::fromDegrees(0, 0, -10), Orientation::fromDegrees(170, -12, 7),
        Orientation::fromDegrees(-179.5, 89, 45), Orientation::fromDegrees(400, -60, 179)}) {
    const Eigen::Quaterniond q = toQuaternion(o);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    const cv::Matx33d expected = features::cameraToWorld(o);
    const cv::Matx33d back = toMatx(q);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(back(i, j), expected(i, j), 1e-14) << i << j;
    }
    // The quaternion itself rotates vectors as the matrix does.
    const cv::Vec3d v = expected * cv::Vec3d(0.3, -0.5, 0.8);
    const Eigen::Vector3d w = q * Eigen::Vector3d(0.3, -0.5, 0.8);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(w[i], v[i], 1e-14);
  }
}

TEST(OrientationTracker, ConstantYawRateForOneSecondGivesThatYaw) {
  const std::int64_t t0_ns = 7 * kSecond_ns;  // any start time, not only zero
  OrientationTracker tracker(Eigen::Quaterniond::Identity(), t0_ns);
  for (std::int64_t t = t0_ns; t <= t0_ns + kSecond_ns; t += kStep_ns) {
    tracker.addGyro({t, yawRate_rad_s(30.0)});
  }
  const Eigen::Quaterniond q = tracker.orientationAt(t0_ns + kSecond_ns);
  EXPECT_LT(q.angularDistance(toQuaternion(Orientation::fromDegrees(30, 0))), 1e-9);
  // A yaw rate turns the camera to the right: its forward axis gains +x.
  EXPECT_GT((q * Eigen::Vector3d::UnitZ()).x(), 0.4);
}

TEST(OrientationTracker, BodyRatesTurnAboutTheCameraAxes) {
  // Pitching up about the camera's own x axis, starting yawed and pitched,
  // must only change the pitch: R(t) = R(0) * Rx(angle), not Rx(angle) * R(0).
  const Orientation start = Orientation::fromDegrees(40, 20);
  OrientationTracker tracker(toQuaternion(start), 0);
  tracker.addGyro({0, {degToRad(10.0), 0.0, 0.0}});
  const Eigen::Quaterniond q = tracker.orientationAt(2 * kSecond_ns);  // the rate holds
  EXPECT_LT(q.angularDistance(toQuaternion(Orientation::fromDegrees(40, 40))), 1e-9);
}

TEST(OrientationTracker, RateIsZeroBeforeTheFirstSample) {
  OrientationTracker tracker(Eigen::Quaterniond::Identity(), 0);
  tracker.addGyro({kSecond_ns / 10, yawRate_rad_s(50.0)});
  EXPECT_LT(tracker.orientationAt(kSecond_ns / 10).angularDistance(Eigen::Quaterniond::Identity()),
            1e-15);
  const Eigen::Quaterniond q = tracker.orientationAt(kSecond_ns / 10 + kSecond_ns / 5);
  EXPECT_NEAR(angleBetween_deg(q, Eigen::Quaterniond::Identity()), 10.0, 1e-9);
}

TEST(OrientationTracker, MidpointRuleThenTheLastRateHolds) {
  OrientationTracker tracker(Eigen::Quaterniond::Identity(), 0);
  tracker.addGyro({0, yawRate_rad_s(10.0)});
  tracker.addGyro({kSecond_ns, yawRate_rad_s(30.0)});
  // The mean rate, 20 deg/s, over the whole interval, also when split.
  EXPECT_LT(tracker.orientationAt(kSecond_ns / 4)
                .angularDistance(toQuaternion(Orientation::fromDegrees(5, 0))),
            1e-12);
  EXPECT_LT(tracker.orientationAt(kSecond_ns)
                .angularDistance(toQuaternion(Orientation::fromDegrees(20, 0))),
            1e-12);
  // Then 30 deg/s, the last reading, for another second.
  EXPECT_LT(tracker.orientationAt(2 * kSecond_ns)
                .angularDistance(toQuaternion(Orientation::fromDegrees(50, 0))),
            1e-12);
}

// Random readings about changing axes, as a shaky hand gives them.
std::vector<GyroSample> shakySamples(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> rate(0.0, 1.0);
  std::vector<GyroSample> samples;
  for (int k = 0; k < count; ++k) {
    samples.push_back({k * kStep_ns, {rate(rng), rate(rng), rate(rng)}});
  }
  return samples;
}

TEST(OrientationTracker, QueryTimesDoNotChangeTheResult) {
  const std::vector<GyroSample> samples = shakySamples(400, 3);
  OrientationTracker once(Eigen::Quaterniond::Identity(), 0);
  OrientationTracker often(Eigen::Quaterniond::Identity(), 0);
  for (const GyroSample& s : samples) {
    once.addGyro(s);
    often.addGyro(s);
  }
  // Frame times at 24 Hz fall between samples; each split interval keeps its
  // axis, so only rounding may differ.
  for (std::int64_t t = 0; t < 2 * kSecond_ns; t += kSecond_ns / 24) often.orientationAt(t);
  EXPECT_LT(once.orientationAt(2 * kSecond_ns).angularDistance(often.orientationAt(2 * kSecond_ns)),
            1e-12);
}

TEST(OrientationTracker, OutOfOrderSamplesAreCountedAndIgnored) {
  const std::vector<GyroSample> samples = shakySamples(100, 5);
  OrientationTracker clean(Eigen::Quaterniond::Identity(), 0);
  OrientationTracker messy(Eigen::Quaterniond::Identity(), 0);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    clean.addGyro(samples[k]);
    messy.addGyro(samples[k]);
    if (k == 10) messy.addGyro(samples[3]);                         // older than the last one
    if (k == 20) messy.addGyro(samples[20]);                        // a duplicate
    if (k == 30) messy.addGyro({samples[30].t_ns - 1, {9, 9, 9}});  // just before the last one
  }
  EXPECT_EQ(clean.outOfOrderSamples(), 0);
  EXPECT_EQ(messy.outOfOrderSamples(), 3);
  const std::int64_t t_ns = samples.back().t_ns + kStep_ns / 2;
  EXPECT_LT(clean.orientationAt(t_ns).angularDistance(messy.orientationAt(t_ns)), 1e-15);

  // A query past the last sample predicts with the last rate and keeps the
  // state at that sample: a sample that comes afterwards for that stretch (a
  // gyro lagging the camera) is taken, and integrates as if it had come first.
  OrientationTracker late(Eigen::Quaterniond::Identity(), 0);
  for (const GyroSample& s : samples) late.addGyro(s);
  const GyroSample extra{t_ns - 1, {0.5, -0.2, 0.3}};
  clean.addGyro(extra);
  const Eigen::Quaterniond predicted = late.orientationAt(t_ns);
  late.addGyro(extra);
  EXPECT_EQ(late.outOfOrderSamples(), 0);
  EXPECT_GT(predicted.angularDistance(late.orientationAt(t_ns)), 1e-6);  // the sample counted
  EXPECT_LT(clean.orientationAt(t_ns + kStep_ns).angularDistance(late.orientationAt(t_ns + kStep_ns)),
            1e-15);
}

TEST(OrientationTracker, LongestGapBetweenAcceptedSamples) {
  OrientationTracker tracker(Eigen::Quaterniond::Identity(), 0);
  EXPECT_EQ(tracker.longestGap_ns(), 0);
  tracker.addGyro({0, {}});
  EXPECT_EQ(tracker.longestGap_ns(), 0);
  tracker.addGyro({5'000'000, {}});
  tracker.addGyro({20'000'000, {}});
  tracker.addGyro({1'000'000, {}});  // out of order: no gap of its own
  tracker.addGyro({25'000'000, {}});
  EXPECT_EQ(tracker.longestGap_ns(), 15'000'000);
}

TEST(OrientationTracker, StaysAUnitQuaternionOverAnHour) {
  OrientationTracker tracker(Eigen::Quaterniond::Identity(), 0);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> rate(0.0, 2.0);
  const std::int64_t count = 3600 * 200;
  for (std::int64_t k = 0; k < count; ++k) {
    tracker.addGyro({k * kStep_ns, {rate(rng), rate(rng), rate(rng)}});
    if (k % 8 == 0) tracker.orientationAt(k * kStep_ns);
  }
  EXPECT_NEAR(tracker.orientationAt(count * kStep_ns).norm(), 1.0, 1e-12);
}

}  // namespace
}  // namespace microsnap::graph
