// The live mode's processing: a sender's stream through the receiver builds
// the same graph, and the same route every frame, as the headless run of the
// same script; and the stream processor copes with what a network hands it.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "app/send/send.h"
#include "app/simulation/experiment.h"
#include "app/stream/stream_processor.h"
#include "net/handoff_queue.h"
#include "net/receiver_core.h"
#include "net/sender.h"
#include "test_images.h"
#include "test_streams.h"

namespace microsnap::app {
namespace {

const std::string kLivePivotScript = std::string(MICROSNAP_TEST_SCRIPTS) + "/live-pivot-320.msnap";

// The text after `"key": ` up to the next comma or brace.
std::string valueOf(const std::string& line, const std::string& key) {
  const std::string k = "\"" + key + "\": ";
  const auto at = line.find(k);
  if (at == std::string::npos) return {};
  const auto from = at + k.size();
  return line.substr(from, line.find_first_of(",}", from) - from);
}

// "frame N: net_yaw" for every frame line that has a route.
std::vector<std::string> routesOf(const std::vector<std::string>& lines) {
  std::vector<std::string> out;
  for (const std::string& l : lines) {
    const std::string yaw = valueOf(l, "net_yaw_deg");
    if (!yaw.empty()) out.push_back(valueOf(l, "frame") + ": " + yaw);
  }
  return out;
}

// The live path without its socket: microsnap-send's datagrams go straight
// into the receiver's core (on a virtual clock) and its items through a Block
// queue to the processing, so nothing can be lost however slow the machine:
// live must then build exactly the headless graph.  (Over a real socket loss
// is possible; live_roundtrip.sh checks there what holds under loss.)
TEST(LivePipeline, StreamBuildsTheHeadlessGraphAndRoutes) {
  const HeadlessScript script = loadScript(kLivePivotScript);
  std::vector<std::string> headlessLines;
  const ExperimentSummary headless =
      runExperiment(script, [&](const FrameRecord& f) { headlessLines.push_back(frameJson(f)); });

  net::HandoffQueue queue(4, net::HandoffQueue::Policy::Block);
  net::ReceiverCore core({}, [&](net::StreamItem item) { queue.push(std::move(item)); });
  std::int64_t arrival_ns = 0;
  const net::PeerAddress from = *net::parseIpAddress("127.0.0.1");
  net::Sender tapped("127.0.0.1", 9, {});
  tapped.setTap([&](std::vector<std::uint8_t> d) {
    arrival_ns += 10'000;  // 100k datagrams a second, whatever the machine does
    core.onDatagram(d, from, {arrival_ns, 0});
  });
  std::vector<std::string> liveLines, warnings;
  StreamProcessor processor(
      pipelineParamsOf(script), targetPlanOf(script),
      [&](const std::string& l) { liveLines.push_back(l); },
      [&](const std::string& w) { warnings.push_back(w); });

  SendConfig send;
  send.source = SendConfig::Source::Script;
  send.location = kLivePivotScript;
  send.speed = 100;  // the queue paces it
  SendReport sent;
  std::thread sender([&] { sent = runSend(send, &tapped); });
  while (auto item = queue.pop(std::chrono::seconds(60))) {
    if (!processor.consume(std::move(*item))) break;
  }
  sender.join();
  core.stop();
  const net::ReceiverStats stats = core.stats();

  ASSERT_EQ(stats.framesUnseen + stats.framesDroppedTotal(), 0u) << stats.json();
  EXPECT_EQ(processor.endReason(), "bye");
  EXPECT_EQ(processor.counts().frames, headless.frames);
  EXPECT_EQ(sent.skipped, headless.droppedFrames);  // the script's own frame loss
  ASSERT_NE(processor.pipeline(), nullptr);
  EXPECT_EQ(graphDigest(processor.pipeline()->stage().graph()), headless.graphDigest);
  EXPECT_EQ(processor.pipeline()->stage().graph().liveNodeCount(), headless.nodes);
  // The script's target from its time on, in both: the same route every frame.
  const auto liveRoutes = routesOf(liveLines), headlessRoutes = routesOf(headlessLines);
  EXPECT_GT(headlessRoutes.size(), 100u);
  EXPECT_EQ(liveRoutes, headlessRoutes);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
}

net::Hello helloFor(int width, int height, double gyroRate_hz) {
  return test::cameraHello("test", width, height, gyroRate_hz, 550, 20, 1'000'000'000);
}

using test::noiseJpeg;

net::FrameItem frameItem(std::uint32_t id, std::int64_t t_ns, std::vector<std::uint8_t> bytes) {
  return net::FrameItem{id, t_ns, std::move(bytes), "test"};
}

net::GyroItem gyro(std::int64_t from_ns, std::int64_t to_ns, std::int64_t step_ns) {
  net::GyroItem g;
  for (std::int64_t t = from_ns; t <= to_ns; t += step_ns) g.readings.push_back({t, {0, 0.1, 0}});
  return g;
}

TEST(StreamProcessor, CountsWhatItCannotUseAndKeepsGoing) {
  std::vector<std::string> lines, warnings;
  StreamProcessor p(
      PipelineParams{}, TargetPlan{}, [&](const std::string& l) { lines.push_back(l); },
      [&](const std::string& w) { warnings.push_back(w); });
  // Before any hello there is no camera: counted, not processed.
  p.consume(frameItem(0, 1'000'000'000, noiseJpeg(160, 120, 1)));
  EXPECT_EQ(p.counts().beforeHello, 1);
  p.consume(net::HelloItem{helloFor(160, 120, 200), "127.0.0.1:1"});
  p.consume(frameItem(1, 1'050'000'000, noiseJpeg(160, 120, 2)));
  p.consume(frameItem(2, 1'100'000'000, {0x12, 0x34, 0x56}));      // not an image
  p.consume(frameItem(3, 1'150'000'000, noiseJpeg(200, 120, 3)));  // wrong size
  p.consume(frameItem(4, 1'050'000'000, noiseJpeg(160, 120, 4)));  // not after
  p.consume(frameItem(5, 1'200'000'000, noiseJpeg(160, 120, 5)));
  EXPECT_EQ(p.counts().frames, 2);
  EXPECT_EQ(p.counts().undecodable, 1);
  EXPECT_EQ(p.counts().rejected, 2);
  EXPECT_EQ(lines.size(), 2u);
  ASSERT_EQ(warnings.size(), 3u);
  EXPECT_NE(warnings[0].find("not a decodable image"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("200x120"), std::string::npos) << warnings[1];
  EXPECT_NE(warnings[2].find("not after"), std::string::npos) << warnings[2];
  EXPECT_FALSE(p.consume(net::EndItem{"bye"}));
  EXPECT_EQ(p.endReason(), "bye");
}

TEST(StreamProcessor, AGyroGapIsBridgedByTheLastRateAndFlagged) {
  std::vector<std::string> lines;
  StreamProcessor p(PipelineParams{}, TargetPlan{},
                    [&](const std::string& l) { lines.push_back(l); }, {});
  const std::int64_t ms = 1'000'000;
  p.consume(net::HelloItem{helloFor(160, 120, 200), "x"});
  p.consume(gyro(1000 * ms, 1050 * ms, 5 * ms));
  p.consume(frameItem(0, 1050 * ms, noiseJpeg(160, 120, 1)));
  // 1055..1095 lost (9 readings), then the stream resumes.
  p.consume(gyro(1100 * ms, 1100 * ms, 5 * ms));
  p.consume(frameItem(1, 1100 * ms, noiseJpeg(160, 120, 2)));
  p.consume(gyro(1105 * ms, 1150 * ms, 5 * ms));
  p.consume(frameItem(2, 1150 * ms, noiseJpeg(160, 120, 3)));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[0].find("\"gyro_gap\": false"), std::string::npos);
  EXPECT_NE(lines[1].find("\"gyro_gap\": true"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("\"gyro_gap\": false"), std::string::npos);
  EXPECT_EQ(p.counts().gyroGapFrames, 1);
  EXPECT_EQ(p.pipeline()->gyroGaps(), 1);
  EXPECT_EQ(p.pipeline()->gyroBridged(), 9);
}

net::HelloItem newSession(net::Hello h, std::uint32_t session) {
  return net::HelloItem{std::move(h), "10.0.0.9:5000", session, true};
}

TEST(StreamProcessor, ANewSessionWithTheSameCameraContinuesTheMap) {
  std::vector<std::string> warnings;
  StreamProcessor p(PipelineParams{}, TargetPlan{}, {},
                    [&](const std::string& w) { warnings.push_back(w); });
  const std::int64_t ms = 1'000'000;
  p.consume(net::HelloItem{helloFor(160, 120, 200), "10.0.0.9:4000", 1, false});
  p.consume(gyro(1000 * ms, 1050 * ms, 5 * ms));
  p.consume(frameItem(0, 1050 * ms, noiseJpeg(160, 120, 1)));
  // The sender restarted: the receiver has moved its times onto the stream's clock.
  p.consume(newSession(helloFor(160, 120, 200), 2));
  p.consume(gyro(1055 * ms, 1100 * ms, 5 * ms));
  p.consume(frameItem(0, 1100 * ms, noiseJpeg(160, 120, 2)));
  EXPECT_EQ(p.counts().frames, 2);
  EXPECT_EQ(p.counts().sessions, 1);
  EXPECT_EQ(p.counts().otherCamera, 0);
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings.back().find("the map continues"), std::string::npos) << warnings.back();
}

TEST(StreamProcessor, ANewSessionWithAnotherCameraStaysOutOfAMapThatHoldsFrames) {
  std::vector<std::string> warnings;
  StreamProcessor p(PipelineParams{}, TargetPlan{}, {},
                    [&](const std::string& w) { warnings.push_back(w); });
  const std::int64_t ms = 1'000'000;
  p.consume(net::HelloItem{helloFor(160, 120, 200), "a", 1, false});
  p.consume(frameItem(0, 1050 * ms, noiseJpeg(160, 120, 1)));
  p.consume(newSession(helloFor(200, 120, 200), 2));  // same size would pass; this camera not
  p.consume(gyro(1055 * ms, 1100 * ms, 5 * ms));
  p.consume(frameItem(0, 1100 * ms, noiseJpeg(200, 120, 2)));
  EXPECT_EQ(p.counts().frames, 1);
  EXPECT_EQ(p.counts().otherCamera, 2);
  EXPECT_EQ(p.counts().rejected, 0) << "kept out, not tried";
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings.back().find("another camera (200x120)"), std::string::npos) << warnings.back();
  // The map's camera comes back: its frames go in again.
  p.consume(newSession(helloFor(160, 120, 200), 3));
  p.consume(frameItem(0, 1150 * ms, noiseJpeg(160, 120, 3)));
  EXPECT_EQ(p.counts().frames, 2);
  EXPECT_EQ(p.hello()->width, 160);
}

TEST(StreamProcessor, AForgedHelloBeforeTheSenderCostsTheMapNothing) {
  StreamProcessor p(PipelineParams{}, TargetPlan{}, {}, {});
  const std::int64_t ms = 1'000'000;
  p.consume(net::HelloItem{helloFor(320, 240, 0), "forger", 7, false});  // no frame follows
  p.consume(newSession(helloFor(160, 120, 200), 8));
  p.consume(frameItem(0, 1050 * ms, noiseJpeg(160, 120, 1)));
  p.consume(frameItem(1, 1100 * ms, noiseJpeg(160, 120, 2)));
  EXPECT_EQ(p.counts().frames, 2);
  EXPECT_EQ(p.counts().otherCamera, 0);
  ASSERT_TRUE(p.hello());
  EXPECT_EQ(p.hello()->width, 160);
  EXPECT_EQ(p.hello()->gyroRate_hz, 200);
}

TEST(StreamProcessor, SaysWhenTheSenderHasNoGyroscope) {
  std::vector<std::string> warnings;
  StreamProcessor p(PipelineParams{}, TargetPlan{}, {},
                    [&](const std::string& w) { warnings.push_back(w); });
  p.consume(net::HelloItem{helloFor(160, 120, 0), "10.0.0.7:5000"});
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("no gyroscope"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("10.0.0.7:5000"), std::string::npos) << warnings[0];
}

}  // namespace
}  // namespace microsnap::app

namespace microsnap::app {
namespace {

TEST(Pipeline, UndistortsRadialTangentialFramesLikeOpenCV) {
  features::PinholeCamera camera;
  camera.width = 752;
  camera.height = 480;
  camera.fx = 458.654;
  camera.fy = 457.296;
  camera.cx = 367.215;
  camera.cy = 248.375;
  const std::array<double, 4> d{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};  // EuRoC
  Pipeline p(camera, PipelineParams{}, StreamOrigin{});
  p.setLensDistortion(d);
  cv::Mat board(camera.height, camera.width, CV_8UC1);
  for (int y = 0; y < board.rows; ++y) {
    for (int x = 0; x < board.cols; ++x)
      board.at<std::uint8_t>(y, x) = ((x / 32 + y / 32) % 2) * 200 + 20;
  }
  const cv::Mat original = board.clone();
  PipelineResult r = p.process(board, 1000);
  ASSERT_TRUE(r) << r.cause;
  const PipelineFrame& f = *r;
  cv::Mat expected;
  cv::undistort(original, expected, camera.K(), cv::Mat(d), camera.K());
  ASSERT_EQ(f.image.size(), expected.size());
  cv::Mat diff;
  cv::absdiff(f.image, expected, diff);
  // Interpolation differs slightly from cv::undistort's; a broken remap differs everywhere.
  EXPECT_LT(cv::mean(diff)[0], 2.0);
  EXPECT_GT(cv::norm(f.image, original, cv::NORM_L1) / original.total(), 5.0);  // it did change
  EXPECT_EQ(cv::norm(board, original, cv::NORM_INF), 0.0);  // and the input is untouched
}

}  // namespace
}  // namespace microsnap::app
