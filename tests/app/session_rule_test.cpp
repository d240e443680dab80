// SessionRule: which hello a stream is mapped under, kept alike by the
// processing and by a recording of the same stream.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "app/recording/recording.h"
#include "app/stream/session_rule.h"
#include "app/stream/stream_processor.h"
#include "app/stream/stream_recorder.h"
#include "test_images.h"
#include "test_streams.h"

namespace microsnap::app {
namespace {

using Verdict = SessionRule::Hello;
using Item = SessionRule::Item;

net::Hello cameraOfWidth(int width, double gyroRate_hz = 200) {
  return test::cameraHello("rule", width, 120, gyroRate_hz, 550, 20, 1'000'000'000);
}

net::HelloItem sameSession(net::Hello h) {
  return net::HelloItem{std::move(h), "10.0.0.9:4000", 1, false};
}

net::HelloItem newSession(net::Hello h, std::uint32_t session) {
  return net::HelloItem{std::move(h), "10.0.0.9:5000", session, true};
}

TEST(SessionRule, TheFirstUsableHelloHoldsForItsSession) {
  SessionRule rule;
  EXPECT_EQ(rule.item(), Item::BeforeHello);
  net::Hello blind = cameraOfWidth(160);
  blind.fx = std::numeric_limits<double>::quiet_NaN();
  const SessionRule::Decision refused = rule.onHello(sameSession(blind), false);
  EXPECT_EQ(refused.verdict, Verdict::Refused);
  EXPECT_NE(refused.why.find("fx"), std::string::npos) << refused.why;
  EXPECT_EQ(rule.item(), Item::BeforeHello) << "a refused hello gives no camera";
  EXPECT_EQ(rule.onHello(sameSession(cameraOfWidth(160)), false).verdict, Verdict::Start);
  EXPECT_EQ(rule.item(), Item::Take);
  // The same session's hello again, even with another camera, changes nothing.
  EXPECT_EQ(rule.onHello(sameSession(cameraOfWidth(200)), false).verdict, Verdict::Ignored);
  ASSERT_TRUE(rule.hello());
  EXPECT_EQ(rule.hello()->width, 160);
  EXPECT_EQ(rule.item(), Item::Take);
}

TEST(SessionRule, ANewSessionsCameraDecidesWhetherItsItemsAreTaken) {
  SessionRule rule;
  rule.onHello(sameSession(cameraOfWidth(160)), false);
  // Nothing mapped yet: another camera starts anew.
  EXPECT_EQ(rule.onHello(newSession(cameraOfWidth(200), 2), false).verdict, Verdict::Restart);
  EXPECT_EQ(rule.hello()->width, 200);
  // Mapped: another camera's session is kept out, the map's camera is taken again.
  EXPECT_EQ(rule.onHello(newSession(cameraOfWidth(160), 3), true).verdict, Verdict::OtherCamera);
  EXPECT_EQ(rule.item(), Item::OtherCamera);
  EXPECT_EQ(rule.hello()->width, 200);
  EXPECT_EQ(rule.onHello(newSession(cameraOfWidth(200), 4), true).verdict, Verdict::Continue);
  EXPECT_EQ(rule.item(), Item::Take);
  // A new session whose camera cannot be mapped at all is kept out too.
  const SessionRule::Decision d = rule.onHello(newSession(cameraOfWidth(200, 1e300), 5), true);
  EXPECT_EQ(d.verdict, Verdict::Refused);
  EXPECT_NE(d.why.find("gyro rate"), std::string::npos) << d.why;
  EXPECT_EQ(rule.item(), Item::OtherCamera);
}

// The live run's recording followed a rule of its own: with hello A and then
// hello B of the same session before the first frame, the map was A's and
// the recording B's (its sensor.yaml said B's camera over A's frames).
TEST(SessionRule, ARecordingOfTheStreamHasTheMapsCamera) {
  const std::string dir = testing::TempDir() + "session_rule_recording";
  std::filesystem::remove_all(dir);
  StreamProcessor processor(PipelineParams{}, TargetPlan{}, {}, {});
  SessionRecorder recording(dir);
  const std::int64_t ms = 1'000'000;
  std::vector<net::StreamItem> items;
  items.emplace_back(sameSession(cameraOfWidth(160)));
  items.emplace_back(sameSession(cameraOfWidth(200)));  // a changed hello: the first holds
  net::GyroItem g;
  for (std::int64_t t = 1000; t <= 1050; t += 5) g.readings.push_back({t * ms, {0, 0.1, 0}});
  items.emplace_back(g);
  items.emplace_back(net::FrameItem{0, 1050 * ms, test::noiseJpeg(160, 120, 1), "rule"});
  items.emplace_back(newSession(cameraOfWidth(200), 2));  // another camera: kept out of both
  items.emplace_back(net::FrameItem{1, 1100 * ms, test::noiseJpeg(200, 120, 2), "rule"});
  items.emplace_back(newSession(cameraOfWidth(160), 3));  // the map's camera again
  items.emplace_back(net::FrameItem{2, 1150 * ms, test::noiseJpeg(160, 120, 3), "rule"});
  for (net::StreamItem& item : items) {
    recording.take(item);
    processor.consume(std::move(item));
  }
  recording.close();
  ASSERT_TRUE(processor.hello());
  EXPECT_EQ(processor.hello()->width, 160);
  EXPECT_EQ(processor.counts().frames, 2);
  EXPECT_EQ(processor.counts().otherCamera, 1);
  const Recording r = Recording::open(dir);
  EXPECT_EQ(r.camera().width, processor.hello()->width);
  EXPECT_EQ(r.camera().fx, processor.hello()->fx);
  EXPECT_EQ(r.frames().size(), 2u) << "the other camera's frame is not recorded";
  EXPECT_EQ(recording.gyro(), 11) << "the gyro before the first frame waited for it";
}

}  // namespace
}  // namespace microsnap::app
