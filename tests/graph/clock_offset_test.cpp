// The gyro-camera clock offset from what both saw: a synthetic hand-held turn
// whose gyro is stamped a known offset late is aligned back to it; motion
// that cannot show an offset (still, constant rate) and offsets beyond the
// range are refused, as are parameters out of range.
#include "graph/clock_offset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <stdexcept>

#include "features/camera_model.h"

namespace microsnap::graph {
namespace {

// A turn whose rates change on every axis (rad/s) and its exact integral.
Eigen::Vector3d rateAt(double t) {
  return {0.5 * std::sin(1.3 * t), 1.0 * std::sin(0.7 * t) + 0.3, 0.3 * std::cos(2.1 * t)};
}
Eigen::Vector3d turnUntil(double t) {
  return {0.5 * (1 - std::cos(1.3 * t)) / 1.3, (1 - std::cos(0.7 * t)) / 0.7 + 0.3 * t,
          0.3 * std::sin(2.1 * t) / 2.1};
}

constexpr std::int64_t kSecond = 1'000'000'000;

struct Streams {
  std::vector<GyroSample> gyro;
  std::vector<VisionInterval> vision;
};

// 10 s: the gyro at 200 Hz stamped `offset_ms` late, with a 2% scale error,
// a 0.5 deg/s bias and 0.05 deg/s noise; vision at 24 fps from 0.5 to 9.5 s
// with 0.01 deg of noise per axis.  `rate` and `turn` give the motion.
Streams streams(double offset_ms, Eigen::Vector3d (*rate)(double) = rateAt,
                Eigen::Vector3d (*turn)(double) = turnUntil) {
  Streams s;
  std::mt19937 rng(7);
  std::normal_distribution<double> gyroNoise(0, features::degToRad(0.05));
  std::normal_distribution<double> visionNoise(0, features::degToRad(0.01));
  const Eigen::Vector3d bias = Eigen::Vector3d::Constant(features::degToRad(0.5));
  for (int k = 0; k <= 2000; ++k) {
    const double t = k / 200.0;
    GyroSample g;
    g.t_ns = static_cast<std::int64_t>(std::llround((t + offset_ms / 1000.0) * kSecond));
    g.rate_rad_s =
        1.02 * rate(t) + bias + Eigen::Vector3d(gyroNoise(rng), gyroNoise(rng), gyroNoise(rng));
    s.gyro.push_back(g);
  }
  for (int k = 12; k < 228; ++k) {
    const double a = k / 24.0, b = (k + 1) / 24.0;
    VisionInterval v;
    v.from_ns = std::llround(a * kSecond);
    v.to_ns = std::llround(b * kSecond);
    v.turn_rad =
        turn(b) - turn(a) + Eigen::Vector3d(visionNoise(rng), visionNoise(rng), visionNoise(rng));
    s.vision.push_back(v);
  }
  return s;
}

TEST(ClockOffset, AKnownOffsetOf40MsIsFoundWithin5Ms) {
  const Streams s = streams(40.0);
  const ClockOffset o = estimateClockOffset(s.gyro, s.vision);
  ASSERT_TRUE(o.ok) << o.why;
  std::cout << "[ figure   ] clock offset: 40 ms estimated as " << o.offset_ms << " ms (residual "
            << o.residual_deg << " deg over " << o.intervals << " intervals, contrast "
            << o.contrast << ")\n";
  EXPECT_NEAR(o.offset_ms, 40.0, 5.0);
  EXPECT_EQ(o.intervals, 216);
}

TEST(ClockOffset, EarlyAndLateAndBetweenTheSteps) {
  for (const double offset : {-120.0, -7.5, 0.0, 13.3, 200.0}) {
    const ClockOffset o = estimateClockOffset(streams(offset).gyro, streams(offset).vision);
    ASSERT_TRUE(o.ok) << offset << ": " << o.why;
    std::cout << "[ figure   ] clock offset: " << offset << " ms estimated as " << o.offset_ms
              << " ms\n";
    EXPECT_NEAR(o.offset_ms, offset, 5.0);
  }
}

TEST(ClockOffset, AStillCameraCannotShowAnOffset) {
  const Streams s = streams(
      40.0, [](double) { return Eigen::Vector3d::Zero().eval(); },
      [](double) { return Eigen::Vector3d::Zero().eval(); });
  const ClockOffset o = estimateClockOffset(s.gyro, s.vision);
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.why, "too little turn to compare");
}

TEST(ClockOffset, AConstantRateFitsEveryOffsetAlike) {
  const Streams s = streams(
      40.0, [](double) { return Eigen::Vector3d(0, 0.8, 0); },
      [](double t) { return Eigen::Vector3d(0, 0.8 * t, 0); });
  const ClockOffset o = estimateClockOffset(s.gyro, s.vision);
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.why, "every offset fits alike: the turn's rate hardly changed");
}

TEST(ClockOffset, AnOffsetBeyondTheRangeIsRefusedNotClamped) {
  const Streams s = streams(300.0);
  ClockOffsetParams p;
  p.maxOffset_ms = 250;
  // At 300 ms the intervals near the ends leave the gyro's span: fewer kept.
  const ClockOffset o = estimateClockOffset(s.gyro, s.vision, p);
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.why, "the best offset lies at the edge of the searched range");
  p.maxOffset_ms = 400;
  const ClockOffset wide = estimateClockOffset(s.gyro, s.vision, p);
  ASSERT_TRUE(wide.ok) << wide.why;
  EXPECT_NEAR(wide.offset_ms, 300.0, 5.0);
}

TEST(ClockOffset, BadReadingsAreLeftOutAndEmptyInputRefused) {
  Streams s = streams(40.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.gyro[500].rate_rad_s.x() = nan;
  s.gyro[900].t_ns = s.gyro[899].t_ns;  // not after the last
  s.vision[10].turn_rad.y() = std::numeric_limits<double>::infinity();
  s.vision[20].to_ns = s.vision[20].from_ns;  // no time passed
  const ClockOffset o = estimateClockOffset(s.gyro, s.vision);
  ASSERT_TRUE(o.ok) << o.why;
  EXPECT_NEAR(o.offset_ms, 40.0, 5.0);
  EXPECT_EQ(o.intervals, 214);
  EXPECT_EQ(estimateClockOffset({}, s.vision).why, "fewer than 2 gyro readings");
  EXPECT_EQ(estimateClockOffset(s.gyro, {}).why,
            "no vision interval lies inside the gyro's readings at every shift");
}

TEST(ClockOffset, ParametersOutOfRangeAreRefused) {
  const Streams s = streams(0.0);
  for (const auto& bend : std::vector<void (*)(ClockOffsetParams&)>{
           [](ClockOffsetParams& p) { p.maxOffset_ms = 0; },
           [](ClockOffsetParams& p) { p.maxOffset_ms = 2001; },
           [](ClockOffsetParams& p) { p.maxOffset_ms = std::nan(""); },
           [](ClockOffsetParams& p) { p.step_ms = 0.05; },
           [](ClockOffsetParams& p) { p.step_ms = 51; },
           [](ClockOffsetParams& p) { p.step_ms = 50; },  // 5 steps either way: too few
           [](ClockOffsetParams& p) { p.minTurn_deg = -1; },
           [](ClockOffsetParams& p) { p.minContrast = HUGE_VAL; }}) {
    ClockOffsetParams p;
    bend(p);
    EXPECT_THROW((void)estimateClockOffset(s.gyro, s.vision, p), std::invalid_argument);
  }
}

TEST(ClockOffset, AtMostTheLatestIntervalsAreCompared) {
  Streams s = streams(40.0);
  s.vision.clear();
  // Intervals 3 ms apart: 3000 inside the span, more than the bound.
  for (int k = 0; k < 3000; ++k) {
    const double a = 0.5 + k * 0.003, b = a + 0.003;
    s.vision.push_back(
        {std::llround(a * kSecond), std::llround(b * kSecond), turnUntil(b) - turnUntil(a)});
  }
  const ClockOffset o = estimateClockOffset(s.gyro, s.vision);
  ASSERT_TRUE(o.ok) << o.why;
  EXPECT_EQ(o.intervals, static_cast<int>(kMaxClockOffsetIntervals));
  EXPECT_NEAR(o.offset_ms, 40.0, 5.0);
}

}  // namespace
}  // namespace microsnap::graph
