// The pipeline under hostile numbers: whatever times, rates and cameras a
// stream's items carry, the work per item is bounded, and what cannot be a
// camera or a gyroscope is refused and counted, never looped over.
#include <gtest/gtest.h>

#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "app/pipeline/pipeline.h"
#include "app/stream/stream_processor.h"
#include "graph/orientation_tracker.h"
#include "test_images.h"
#include "test_streams.h"

namespace microsnap::app {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kOrigin_ns = 1'000'000'000;

net::Hello hello(int width, int height, double gyroRate_hz) {
  return test::cameraHello("bounds", width, height, gyroRate_hz, 550, 20, kOrigin_ns);
}

using test::noiseJpeg;

net::FrameItem frame(std::uint32_t id, std::int64_t t_ns) {
  return net::FrameItem{id, t_ns, noiseJpeg(160, 120, static_cast<int>(id) + 1), "bounds"};
}

net::GyroItem readings(std::initializer_list<std::int64_t> times, double rate = 0.1) {
  net::GyroItem g;
  for (const std::int64_t t : times) g.readings.push_back({t, {0, rate, 0}});
  return g;
}

struct Stream {
  std::vector<std::string> lines, warnings;
  StreamProcessor processor{PipelineParams{}, TargetPlan{},
                            [this](const std::string& l) { lines.push_back(l); },
                            [this](const std::string& w) { warnings.push_back(w); }};
};

// One gyro batch with readings at t = 1 and t = 9e18 ns once grew memory at
// 180 MB/s to bad_alloc (the gap between them was bridged reading by reading).
TEST(PipelineBounds, AGyroTimeBombIsRefusedNotBridged) {
  Stream r;
  r.processor.consume(net::HelloItem{hello(160, 120, 200), "attacker"});
  r.processor.consume(readings({1, 9'000'000'000'000'000'000}));
  r.processor.consume(frame(0, kOrigin_ns + 50 * kMs));
  const Pipeline& p = *r.processor.pipeline();
  EXPECT_EQ(p.gyroImplausible(), 1);  // 9e18: far past the stream's clock
  EXPECT_EQ(p.gyroBridged(), 0);
  EXPECT_EQ(r.processor.counts().frames, 1);
  EXPECT_NE(r.processor.summaryMembers().find("\"gyro_implausible\": 1"), std::string::npos);
}

// Readings of a real stream still count as such: a reading a minute ahead
// after frames moved the clock on is accepted again.
TEST(PipelineBounds, TheClockMovesWithFramesSoARealPauseRecovers) {
  Stream r;
  r.processor.consume(net::HelloItem{hello(160, 120, 200), "s"});
  r.processor.consume(readings({kOrigin_ns + 5 * kMs, kOrigin_ns + 10 * kMs}));
  r.processor.consume(frame(0, kOrigin_ns + 10 * kMs));
  const std::int64_t later = kOrigin_ns + 120'000 * kMs;  // two minutes on: both paused
  r.processor.consume(readings({later}));                   // ahead of every clock: refused
  r.processor.consume(frame(1, later + 5 * kMs));           // a frame moves the clock on
  r.processor.consume(readings({later + 10 * kMs, later + 15 * kMs}));
  const Pipeline& p = *r.processor.pipeline();
  EXPECT_EQ(p.gyroImplausible(), 1);
  EXPECT_EQ(p.gyroReadings(), 4);
  EXPECT_EQ(r.processor.counts().frames, 2);
}

TEST(PipelineBounds, AGapTooLongToGuessIsFlaggedNotBridged) {
  Stream r;
  r.processor.consume(net::HelloItem{hello(160, 120, 200), "s"});
  r.processor.consume(readings({kOrigin_ns + 5 * kMs}));
  r.processor.consume(frame(0, kOrigin_ns + 10 * kMs));
  r.processor.consume(readings({kOrigin_ns + 3005 * kMs}));  // 3 s later
  r.processor.consume(frame(1, kOrigin_ns + 3010 * kMs));
  const Pipeline& p = *r.processor.pipeline();
  EXPECT_EQ(p.gyroGaps(), 1);
  EXPECT_EQ(p.gyroUnbridged(), 1);
  EXPECT_EQ(p.gyroBridged(), 0);
  ASSERT_EQ(r.lines.size(), 2u);
  EXPECT_NE(r.lines[1].find("\"gyro_gap\": true"), std::string::npos) << r.lines[1];
}

TEST(PipelineBounds, RatesNoGyroscopeMeasuresAreRefused) {
  Stream r;
  r.processor.consume(net::HelloItem{hello(160, 120, 200), "s"});
  r.processor.consume(readings({kOrigin_ns + 5 * kMs}, 1e300));
  r.processor.consume(readings({kOrigin_ns + 10 * kMs}, -150.0));
  r.processor.consume(readings({kOrigin_ns + 15 * kMs}, 30.0));  // 1700 deg/s: a fast spin
  EXPECT_EQ(r.processor.pipeline()->gyroImplausible(), 2);
  EXPECT_EQ(r.processor.pipeline()->gyroReadings(), 1);
}

// A nominal gyro rate of 1e300 Hz made the bridging loop spin for ever; a
// camera of 65535x65535 with distortion asked OpenCV for 17 GB.
TEST(PipelineBounds, AHelloNoDeviceCouldSendIsRefused) {
  Stream r;
  net::Hello fast = hello(160, 120, 1e300);
  r.processor.consume(net::HelloItem{fast, "attacker"});
  net::Hello huge = hello(65535, 65535, 200);
  huge.radtan = true;
  huge.distortion = {0.1, 0.01, 0, 0};
  r.processor.consume(net::HelloItem{huge, "attacker"});
  net::Hello blind = hello(160, 120, 200);
  blind.fx = 4.9e-324;
  r.processor.consume(net::HelloItem{blind, "attacker"});
  net::Hello warped = hello(160, 120, 200);
  warped.radtan = true;
  warped.distortion = {1e300, 0, 0, 0};
  r.processor.consume(net::HelloItem{warped, "attacker"});
  EXPECT_EQ(r.processor.pipeline(), nullptr);
  EXPECT_EQ(r.processor.counts().badHellos, 4);
  ASSERT_EQ(r.warnings.size(), 4u);
  EXPECT_NE(r.warnings[0].find("gyro rate 1e+300 Hz"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[1].find("width 65535"), std::string::npos) << r.warnings[1];
  EXPECT_NE(r.warnings[2].find("fx 4.94066e-324"), std::string::npos) << r.warnings[2];
  EXPECT_NE(r.warnings[3].find("k1 1e+300"), std::string::npos) << r.warnings[3];
  // A usable hello after them starts the stream.
  r.processor.consume(net::HelloItem{hello(160, 120, 200), "sender"});
  r.processor.consume(frame(0, kOrigin_ns + 50 * kMs));
  EXPECT_EQ(r.processor.counts().frames, 1);
}

// An origin of INT64_MAX left every gyro reading "before the origin": the
// orientation never moved and the graph was silently wrong.
TEST(PipelineBounds, FramesFarFromTheOriginAreRefusedByName) {
  Stream r;
  net::Hello h = hello(160, 120, 200);
  h.origin_ns = std::numeric_limits<std::int64_t>::max();
  r.processor.consume(net::HelloItem{h, "s"});
  r.processor.consume(frame(0, kOrigin_ns));
  r.processor.consume(frame(1, kOrigin_ns + 50 * kMs));
  EXPECT_EQ(r.processor.counts().frames, 0);
  EXPECT_EQ(r.processor.counts().rejected, 2);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("from the stream's origin"), std::string::npos) << r.warnings[0];
}

// Readings that no frame asks for are integrated in halves, not kept.
TEST(OrientationTrackerBounds, ReadingsWithoutQueriesStayBounded) {
  graph::OrientationTracker kept(Eigen::Quaterniond::Identity(), 0);
  const std::int64_t step = 1'000'000;  // 1 kHz
  const int n = 3 * static_cast<int>(graph::OrientationTracker::kMaxPending);
  for (int k = 1; k <= n; ++k) {
    kept.addGyro({k * step, Eigen::Vector3d(0.01, 0.2 + 1e-6 * (k % 97), -0.05)});
    ASSERT_LE(kept.pendingSamples(), graph::OrientationTracker::kMaxPending);
  }
  // The same rotation as a tracker asked for it every reading (no early integration).
  graph::OrientationTracker asked(Eigen::Quaterniond::Identity(), 0);
  for (int k = 1; k <= n; ++k) {
    asked.addGyro({k * step, Eigen::Vector3d(0.01, 0.2 + 1e-6 * (k % 97), -0.05)});
    asked.orientationAt(k * step);
  }
  const Eigen::Quaterniond a = kept.orientationAt(n * step), b = asked.orientationAt(n * step);
  EXPECT_LT(a.angularDistance(b), 1e-9);
}

}  // namespace
}  // namespace microsnap::app

namespace microsnap::app {
namespace {

// Found by fuzz_stream_items: an origin near INT64_MAX, a reading near
// INT64_MIN, then one near the origin: their int64 difference overflowed
// (undefined behaviour).  Times that far from the origin are refused now, and
// every difference of times is taken without overflow.
TEST(PipelineBounds, TimesFarApartNeverOverflow) {
  Stream r;
  net::Hello h = hello(160, 120, 200);
  h.origin_ns = 7'785'511'842'954'386'975;
  r.processor.consume(net::HelloItem{h, "fuzz"});
  r.processor.consume(readings({-4'376'580'456'703'638'717}));
  r.processor.consume(readings({7'785'511'842'954'386'975}));
  r.processor.consume(net::FrameItem{0, 7'785'511'842'954'386'975 + 50 * kMs,
                                     noiseJpeg(160, 120, 1), "fuzz"});
  r.processor.consume(net::FrameItem{1, std::numeric_limits<std::int64_t>::max(),
                                     noiseJpeg(160, 120, 2), "fuzz"});
  const Pipeline& p = *r.processor.pipeline();
  EXPECT_EQ(p.gyroImplausible(), 1);  // the one ~12e18 ns before the origin
  EXPECT_EQ(r.processor.counts().frames, 1);
  EXPECT_EQ(r.processor.counts().rejected, 1);  // INT64_MAX: 16 years after the origin
  EXPECT_EQ(graph::secondsBetween(std::numeric_limits<std::int64_t>::min(),
                                  std::numeric_limits<std::int64_t>::max()),
            1e-9 * 2.0 * 9223372036854775807.0);
}

}  // namespace
}  // namespace microsnap::app
