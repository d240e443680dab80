// The pipeline's estimate of a late gyro clock, and its use: a gyro stamped
// 40 ms late makes every frame's orientation lag the truth by 40 ms of turn;
// once the first 10 s have shown the offset, frames take the gyro at their
// time plus it, and the error no longer swings with the rate.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

#include "app/simulation/experiment.h"
#include "app/simulation/script.h"

namespace microsnap::app {
namespace {

struct OffsetRun {
  ExperimentSummary summary;
  double maxBefore_deg = 0, maxAfter_deg = 0;  // orientation error in 5..10 s, and from 10.5 s
};

OffsetRun runWithOffset(double offset_ms) {
  HeadlessScript script = loadScript(std::string(MICROSNAP_TEST_SCRIPTS) + "/clock-offset.msnap");
  script.gyro.offset_ms = offset_ms;
  script.expectations.clear();
  OffsetRun r;
  r.summary = runExperiment(script, [&](const FrameRecord& f) {
    if (f.t_s >= 5 && f.t_s < 10)
      r.maxBefore_deg = std::max(r.maxBefore_deg, f.orientationError_deg);
    if (f.t_s >= 10.5) r.maxAfter_deg = std::max(r.maxAfter_deg, f.orientationError_deg);
  });
  return r;
}

TEST(ClockOffsetPipeline, ALateGyroIsFoundAndTakenAtTheFramesTimePlusItsOffset) {
  const OffsetRun late = runWithOffset(40.0);
  ASSERT_TRUE(late.summary.clockOffset && late.summary.clockOffset->ok);
  EXPECT_NEAR(late.summary.clockOffset->offset_ms, 40.0, 5.0);
  EXPECT_NEAR(late.summary.clockShift_ms, late.summary.clockOffset->offset_ms, 1e-6);  // to the ns
  std::cout << "[ figure   ] gyro 40 ms late: orientation error up to " << late.maxBefore_deg
            << " deg before the offset applies, " << late.maxAfter_deg << " deg after\n";
  EXPECT_GT(late.maxBefore_deg, 2.0) << "the lag is real";
  EXPECT_LT(late.maxAfter_deg, 0.5 * late.maxBefore_deg);
}

TEST(ClockOffsetPipeline, AnOffsetWithinTheEstimatesReachOfZeroChangesNothing) {
  const OffsetRun onTime = runWithOffset(0.0);
  ASSERT_TRUE(onTime.summary.clockOffset && onTime.summary.clockOffset->ok);
  EXPECT_LT(std::abs(onTime.summary.clockOffset->offset_ms), 5.0);
  EXPECT_EQ(onTime.summary.clockShift_ms, 0.0);
}

}  // namespace
}  // namespace microsnap::app
