// When the window draws: at once after input, for new snapshots alone at most
// a third of the time drawing, and twice a second when nothing is new.
#include "ui/redraw_pacer.h"

#include <gtest/gtest.h>

namespace microsnap::ui {
namespace {

constexpr double kFast = RedrawPacer::kMinInterval_s;

// A pacer that has drawn `frames` frames of `cost_s` each, the last at t = 10 s.
RedrawPacer afterFrames(double cost_s, int frames = 20) {
  RedrawPacer p;
  for (int i = 0; i < frames; ++i) p.drawn(10.0 - (frames - 1 - i) * 0.5, cost_s);
  return p;
}

TEST(RedrawPacer, TheFirstFrameIsDueAtOnce) {
  const RedrawPacer p;
  EXPECT_TRUE(p.due(0.0, false));
  EXPECT_TRUE(p.due(0.0, true));
  EXPECT_EQ(p.wait_s(0.0, true), 0.0);
}

TEST(RedrawPacer, CheapFramesFollowNewSnapshotsAt60Hz) {
  const RedrawPacer p = afterFrames(0.002);
  EXPECT_NEAR(p.snapshotInterval_s(), kFast, 1e-12);
  EXPECT_FALSE(p.due(10.0 + 0.5 * kFast, true));
  EXPECT_TRUE(p.due(10.0 + kFast + 1e-9, true));
}

TEST(RedrawPacer, CostlyFramesTakeAtMostAThirdOfTheTimeForSnapshotsAlone) {
  const RedrawPacer p = afterFrames(0.040);
  EXPECT_NEAR(p.snapshotInterval_s(), 0.120, 1e-9);
  EXPECT_FALSE(p.due(10.05, true));
  EXPECT_FALSE(p.due(10.119, true));
  EXPECT_TRUE(p.due(10.121, true));
  EXPECT_NEAR(p.wait_s(10.05, true), 0.07, 1e-9);
}

TEST(RedrawPacer, InputIsDrawnAtOnceAndForAFewFramesMore) {
  RedrawPacer p = afterFrames(0.040);
  p.input();
  EXPECT_FALSE(p.due(10.0 + 0.5 * kFast, false));  // never faster than 60 Hz
  EXPECT_TRUE(p.due(10.0 + kFast + 1e-9, false));
  double t = 10.0;
  for (int i = 0; i < RedrawPacer::kFramesAfterInput; ++i) {
    t += kFast;
    ASSERT_TRUE(p.due(t, false)) << "frame " << i << " after the input";
    p.drawn(t, 0.040);
  }
  // Settled: back to the snapshot interval, and to idle without a snapshot.
  EXPECT_FALSE(p.due(t + kFast, true));
  EXPECT_TRUE(p.due(t + p.snapshotInterval_s() + 1e-9, true));
  EXPECT_FALSE(p.due(t + 0.4, false));
}

TEST(RedrawPacer, NothingNewIsRedrawnTwiceASecond) {
  const RedrawPacer p = afterFrames(0.002);
  EXPECT_FALSE(p.due(10.0 + 0.49, false));
  EXPECT_TRUE(p.due(10.0 + RedrawPacer::kIdleInterval_s + 1e-9, false));
  EXPECT_NEAR(p.wait_s(10.0 + 0.1, false), 0.4, 1e-9);
}

TEST(RedrawPacer, WaitsAreBoundedAndZeroWhenDue) {
  const RedrawPacer slow = afterFrames(5.0);  // a pathological 5 s frame
  EXPECT_LE(slow.wait_s(10.0, true), RedrawPacer::kIdleInterval_s);
  const RedrawPacer p = afterFrames(0.040);
  EXPECT_EQ(p.wait_s(11.0, true), 0.0);
  EXPECT_TRUE(p.due(11.0, true));
}

TEST(RedrawPacer, OneSlowFrameDoesNotStallTheView) {
  RedrawPacer p = afterFrames(0.002);
  p.drawn(10.5, 0.400);  // a stall: a resize, a texture upload
  EXPECT_LT(p.snapshotInterval_s(), 0.400);
  p = afterFrames(0.002);
  for (int i = 0; i < 30; ++i) p.drawn(11.0 + i, 0.040);  // a lasting change is followed
  EXPECT_NEAR(p.snapshotInterval_s(), 0.120, 1e-3);
}

}  // namespace
}  // namespace microsnap::ui
