// One stream path for every mode: a script run headless, in the window's
// session and sent live over a loopback socket goes through the same
// StreamProcessor with the same target plan, so every frame routes to the
// same node with the same numbers in all three.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <ostream>
#include <set>
#include <thread>

#include "app/send/send.h"
#include "app/simulation/experiment.h"
#include "app/stream/stream_processor.h"
#include "app/window_session/ui_session.h"
#include "net/handoff_queue.h"
#include "net/receiver.h"

namespace microsnap::app {
namespace {

using namespace std::chrono_literals;

const std::string kTwoTargets = std::string(MICROSNAP_TEST_SCRIPTS) + "/two-targets.msnap";

// A frame's route, as every mode reports it.
struct RouteAt {
  graph::FrameIndex frame = 0;
  int target = -1;
  bool reachable = false;
  double length_deg = 0, yaw_deg = 0, pitch_deg = 0;
  std::size_t hops = 0;
  bool operator==(const RouteAt&) const = default;
};

std::ostream& operator<<(std::ostream& o, const RouteAt& r) {
  return o << "frame " << r.frame << ": target " << r.target
           << (r.reachable ? " reachable" : " unreachable") << ", length " << r.length_deg
           << " deg, yaw " << r.yaw_deg << ", pitch " << r.pitch_deg << ", " << r.hops << " hops";
}

RouteAt routeAt(const PipelineFrame& f) {
  RouteAt r;
  r.frame = f.index;
  r.target = f.target;
  r.reachable = f.route.reachable;
  if (r.reachable) {
    r.length_deg = f.route.length_deg;
    r.yaw_deg = f.route.net.dyaw_deg;
    r.pitch_deg = f.route.net.dpitch_deg;
    r.hops = f.route.path.size() - 1;
  }
  return r;
}

std::vector<RouteAt> headlessRoutes(std::string& digest) {
  std::vector<RouteAt> routes;
  const ExperimentSummary s = runExperiment(loadScript(kTwoTargets), [&](const FrameRecord& f) {
    routes.push_back(routeAt(f.pipeline));
  });
  digest = s.graphDigest;
  return routes;
}

std::vector<RouteAt> windowRoutes() {
  UiSource source;
  source.path = kTwoTargets;
  ui::SnapshotSlot slot;
  ui::Controls controls;
  controls.speed = 0;
  std::mutex mutex;
  std::vector<RouteAt> routes;
  std::thread session([&] {
    runSession(source, slot, controls, [&](const Pipeline&, const PipelineFrame& f) {
      std::lock_guard lock(mutex);
      routes.push_back(routeAt(f));
    });
  });
  const auto until = std::chrono::steady_clock::now() + 120s;
  while (!controls.finished && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(5ms);
  }
  controls.quit = true;
  session.join();
  EXPECT_TRUE(controls.finished) << "the window's session did not reach the script's end";
  return routes;
}

TEST(OneStreamPath, AScriptRoutesAlikeHeadlessInTheWindowAndLiveOverLoopback) {
  std::string digest;
  const std::vector<RouteAt> headless = headlessRoutes(digest);
  // Both targets were used: the plan's times hold in every mode.
  std::set<int> targets;
  for (const RouteAt& r : headless) targets.insert(r.target);
  ASSERT_TRUE(targets.contains(2)) << "the node target from 2.5 s on";
  ASSERT_GE(targets.size(), 3u) << "none, the bearing's node, node 2";
  EXPECT_EQ(headless.front().target, -1) << "no target before 0.5 s";

  EXPECT_EQ(windowRoutes(), headless);

  // Live: microsnap-send's stream through a real socket on loopback.
  net::HandoffQueue queue(4096, net::HandoffQueue::Policy::Block);
  net::ReceiverConfig config;
  config.bindAddress = "127.0.0.1";
  config.port = 0;
  net::Receiver receiver(config, queue);
  receiver.start();
  const HeadlessScript script = loadScript(kTwoTargets);
  StreamProcessor processor(pipelineParamsOf(script), targetPlanOf(script), {}, {});
  std::vector<RouteAt> live;
  processor.setFrameHook(
      [&](const Pipeline&, const PipelineFrame& f) { live.push_back(routeAt(f)); });
  SendConfig send;
  send.location = kTwoTargets;
  send.port = receiver.port();
  send.speed = 1;  // real time: 4 s; a loopback socket need lose nothing
  std::thread sender([&] { runSend(send); });
  while (auto item = queue.pop(std::chrono::seconds(60))) {
    if (!processor.consume(std::move(*item))) break;
  }
  sender.join();
  receiver.stop();
  const net::ReceiverStats stats = receiver.stats();
  if (stats.framesUnseen + stats.framesDroppedTotal() + stats.gyroLost > 0) {
    // What the kernel lost on a busy machine cannot be asked of the path.
    GTEST_SKIP() << "loopback lost datagrams: " << stats.json();
  }
  ASSERT_NE(processor.pipeline(), nullptr);
  EXPECT_EQ(graphDigest(processor.pipeline()->stage().graph()), digest);
  EXPECT_EQ(live, headless);
}

}  // namespace
}  // namespace microsnap::app
