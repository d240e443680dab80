// The window's session routing: a click while paused, after the end or after a live stream ends.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/map_file/map_file.h"
#include "app/simulation/experiment.h"
#include "app/simulation/script_items.h"
#include "app/simulation/scripted_camera.h"
#include "app/stream/stream_processor.h"
#include "app/window_session/ui_session.h"
#include "net/handoff_queue.h"
#include "test_files.h"
#include "ui_session_test_support.h"

namespace microsnap::app {
namespace {

using namespace std::chrono_literals;

using ui_session_test_support::kEuroc;
using ui_session_test_support::kScript;
using ui_session_test_support::scriptSource;
using ui_session_test_support::Session;

// The frame index a paused session stops at after seeking to `fraction`:
// the last the script's link delivers (its drops are seeded) at or before it.
graph::FrameIndex lastDeliveredUpTo(double fraction) {
  const HeadlessScript script = loadScript(kScript);
  ScriptedCamera world(script);
  const auto k = static_cast<graph::FrameIndex>(std::llround(fraction * world.frames()));
  graph::FrameIndex last = -1;
  while (auto step = world.next()) {
    if (!step->dropped && step->k <= k) last = step->k;
  }
  return last;
}

// Waits for a snapshot newer than `than` and returns it (nullptr on timeout).
std::shared_ptr<const ui::ViewSnapshot> nextSnapshot(Session& s, const ui::ViewSnapshot& than) {
  std::shared_ptr<const ui::ViewSnapshot> next;
  const bool came = s.waitUntil([&] {
    next = s.slot.latest();
    return next && next->sequence != than.sequence;
  });
  return came ? next : nullptr;
}

// `after` is `before` with another route: the same frame, nothing counted
// again, no history entry more, and a route from a node in view to `target`.
void expectOnlyTheRouteChanged(const ui::ViewSnapshot& before, const ui::ViewSnapshot& after,
                               int target) {
  EXPECT_EQ(after.sequence, before.sequence + 1);
  EXPECT_EQ(after.frame, before.frame) << "no frame was processed for the route";
  EXPECT_EQ(after.processed, before.processed);
  EXPECT_EQ(after.closuresAccepted, before.closuresAccepted);
  EXPECT_EQ(after.closuresRejected, before.closuresRejected);
  EXPECT_EQ(after.closuresImplausible, before.closuresImplausible);
  EXPECT_EQ(after.routeLength_deg.size(), before.routeLength_deg.size());
  EXPECT_EQ(after.framesPerSecond.size(), before.framesPerSecond.size());
  EXPECT_EQ(after.nodes.size(), before.nodes.size());
  EXPECT_EQ(after.arcs.size(), before.arcs.size());
  EXPECT_EQ(after.features.size(), before.features.size());
  EXPECT_EQ(after.inView, before.inView);
  EXPECT_TRUE(after.route.targetSet);
  EXPECT_EQ(after.route.target, target);
  ASSERT_TRUE(after.route.reachable) << "node " << target;
  ASSERT_FALSE(after.route.path.empty());
  EXPECT_EQ(after.route.path.back(), target);
  EXPECT_TRUE(
      std::binary_search(after.inView.begin(), after.inView.end(), after.route.path.front()))
      << "the route starts from a node the frame observed";
  ASSERT_FALSE(after.routeLength_deg.empty());
  EXPECT_FLOAT_EQ(after.routeLength_deg.back(), static_cast<float>(after.route.length_deg))
      << "the plot's last value is this route's";
}

TEST(UiSession, AClickWhilePausedRoutesAtOnceWithoutAnotherFrame) {
  Session s(scriptSource(), /*paused=*/true);
  const graph::FrameIndex last = lastDeliveredUpTo(0.5);
  s.controls.seekTo = 0.5;
  ASSERT_TRUE(s.waitUntil([&] {  // published, and seen by the frame hook (after publishing)
    const auto snap = s.slot.latest();
    const auto frames = s.frames();
    return snap && snap->frame == last && !frames.empty() && frames.back().index == last;
  }));
  const auto before = s.slot.latest();
  ASSERT_FALSE(before->route.targetSet) << "the script sets no target";
  const std::size_t framesBefore = s.frames().size();
  const int target = 0;  // seen at the start, out of view by now
  s.controls.requestedTarget = target;
  const auto after = nextSnapshot(s, *before);
  ASSERT_TRUE(after) << "no snapshot with the route while paused";
  expectOnlyTheRouteChanged(*before, *after, target);
  EXPECT_GE(after->route.path.size(), 2u) << "node 0 is out of view: the route has hops";
  EXPECT_EQ(s.frames().size(), framesBefore) << "paused: no frame was processed";
  EXPECT_FALSE(s.controls.finished);
}

TEST(UiSession, AfterTheEndEveryClickStillRoutes) {
  Session s(scriptSource());
  ASSERT_TRUE(s.waitFinished());
  const std::size_t frames = s.frames().size();
  auto before = s.slot.latest();
  for (const int target : {0, 5}) {
    s.controls.requestedTarget = target;
    const auto after = nextSnapshot(s, *before);
    ASSERT_TRUE(after) << "no snapshot with the route to " << target << " after the end";
    expectOnlyTheRouteChanged(*before, *after, target);
    before = after;
  }
  EXPECT_EQ(s.frames().size(), frames);
}

TEST(UiSession, AScriptsSnapshotsCarryItsTruthARecordingsNone) {
  std::map<int, FrameRecord> headless;  // by frame
  runExperiment(loadScript(kScript), [&](const FrameRecord& f) {
    FrameRecord& r = headless[f.frame];
    r.trueYaw_deg = f.trueYaw_deg;
    r.yawTurned_deg = f.yawTurned_deg;
  });
  Session s(scriptSource());
  ASSERT_TRUE(s.waitFinished());
  auto snap = s.slot.latest();
  ASSERT_TRUE(snap->truth);
  ASSERT_TRUE(headless.contains(static_cast<int>(snap->frame)));
  const FrameRecord& truth = headless[static_cast<int>(snap->frame)];
  EXPECT_GT(truth.yawTurned_deg, 60.0) << "the last frame, well into the turn";
  EXPECT_NEAR(snap->truth->viewAzimuth_deg, truth.trueYaw_deg, 1e-6);
  EXPECT_NEAR(snap->truth->viewElevation_deg, -5.0, 1e-6) << "the script pitches down 5 deg";
  EXPECT_NEAR(snap->truth->yawTurned_deg, truth.yawTurned_deg, 1e-6);
  EXPECT_FALSE(snap->truth->targetKnown) << "no target";
  // A target's true bearing is where the node was first seen: near its estimate.
  s.controls.requestedTarget = 0;
  snap = nextSnapshot(s, *snap);
  ASSERT_TRUE(snap && snap->truth && snap->truth->targetKnown);
  EXPECT_NEAR(snap->truth->targetAzimuth_deg, snap->nodes[0].azimuth_deg, 1.0);
  EXPECT_NEAR(snap->truth->targetElevation_deg, snap->nodes[0].elevation_deg, 1.0);
  // A recording has no truth.
  s.controls.postOpen(kEuroc);
  ASSERT_TRUE(s.waitUntil([&] {
    const auto r = s.slot.latest();
    return s.controls.finished && r && r->source.find("replay") != std::string::npos;
  }));
  EXPECT_FALSE(s.slot.latest()->truth);
}

TEST(UiSession, AfterALiveStreamEndsAClickStillRoutes) {
  ScriptItems items(kScript);
  net::HandoffQueue queue(4, net::HandoffQueue::Policy::Block);
  std::thread feeder([&] {
    while (auto item = items.next()) queue.push(std::move(*item));
  });
  StreamProcessor processor(*items.params(), {}, {}, {});
  ui::SnapshotSlot slot;
  ui::Controls controls;
  std::thread processing([&] {
    runStreamSession(processor, queue, slot, controls, "live test",
                     [] { return std::vector<std::string>{}; });
  });
  const auto until = std::chrono::steady_clock::now() + 60s;
  auto waitFor = [&](auto done) {
    while (!done()) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  };
  const bool ended = waitFor([&] { return controls.finished.load(); });
  feeder.join();
  std::shared_ptr<const ui::ViewSnapshot> before = slot.latest(), after;
  if (ended && before) {
    controls.requestedTarget = 0;
    waitFor([&] {
      after = slot.latest();
      return after->sequence != before->sequence;
    });
  }
  controls.quit = true;
  processing.join();
  ASSERT_TRUE(ended) << "the stream did not end";
  ASSERT_TRUE(before);
  ASSERT_TRUE(after && after->sequence != before->sequence) << "no route after the stream ended";
  expectOnlyTheRouteChanged(*before, *after, 0);
}

}  // namespace
}  // namespace microsnap::app

namespace microsnap::app {
namespace {

// Across a featureless stretch the window says the route comes from the last
// nodes seen, by the gyro; without the bridge it says why there is no route.
TEST(UiSession, AFeaturelessViewIsSaidInTheRoute) {
  for (const bool bridged : {true, false}) {
    UiSource source;
    source.path = std::string(MICROSNAP_TEST_SCRIPTS) + "/featureless-short.msnap";
    Session s(source, /*paused=*/true);  // the setting below applies before the first frame
    std::mutex m;
    int inGap = 0, saidAcross = 0, saidWhy = 0;
    s.onFrame = [&](const PipelineFrame& f) {
      const auto snap = s.slot.latest();  // this frame's, published before the hook
      const double t_s = 1e-9 * static_cast<double>(f.t_ns - kScriptEpoch_ns);
      if (t_s < 0.85 || t_s >= 1.2 || !snap) return;  // well inside `featureless 0.8 1.2`
      std::lock_guard lock(m);
      ++inGap;
      if (snap->route.reachable && snap->route.acrossGap) ++saidAcross;
      if (!snap->route.reachable && snap->route.why.find("no node in view") != std::string::npos)
        ++saidWhy;
    };
    if (!bridged) s.controls.postSetting("gapBridge_s", "0");
    s.controls.paused = false;
    ASSERT_TRUE(s.waitFinished());
    std::lock_guard lock(m);
    EXPECT_GE(inGap, 7);
    EXPECT_EQ(saidAcross, bridged ? inGap : 0) << "bridged " << bridged;
    EXPECT_EQ(saidWhy, bridged ? 0 : inGap) << "bridged " << bridged;
  }
}

// A kidnap as the window tells it: each frame's snapshot says the
// pipeline's localization in the words describe() gives, the route says why
// it is not shown while relocalizing, and the certainty shown is the answer's.
TEST(UiSession, AKidnapIsToldAsRelocalizingThenLocalizedWithItsCertainty) {
  UiSource source;
  source.path = std::string(MICROSNAP_TEST_ASSETS) + "/scripts/kidnap-short.msnap";
  Session s(source);
  std::mutex m;
  int frames = 0, agreed = 0, relocalizing = 0, relocalizedSaid = 0, routeWhy = 0;
  s.onFrame = [&](const PipelineFrame& f) {
    const auto snap = s.slot.latest();
    if (!snap) return;
    std::lock_guard lock(m);
    ++frames;
    const LocalizationState& l = f.localization;
    if (snap->localization == localizationName(l.state) && snap->localizationLine == describe(l)) {
      ++agreed;
    }
    if (l.state == Localization::Relocalizing) {
      ++relocalizing;
      EXPECT_EQ(snap->localizationLine.rfind("relocalizing: ", 0), 0u) << snap->localizationLine;
      if (!snap->route.reachable &&
          snap->route.why.find("not known yet (relocalizing)") != std::string::npos) {
        ++routeWhy;
      }
    }
    if (l.state == Localization::Tracking && l.relocalizations == 1) {
      ASSERT_TRUE(l.last);
      char certainty[64];
      std::snprintf(certainty, sizeof certainty, "localized (certainty %.2f, relocalized 1 time)",
                    l.last->certainty);
      if (snap->localizationLine == certainty) ++relocalizedSaid;
    }
  };
  ASSERT_TRUE(s.waitFinished());
  std::lock_guard lock(m);
  EXPECT_GT(frames, 100);
  EXPECT_EQ(agreed, frames);
  EXPECT_GE(relocalizing, 2);  // the answer comes relocalizeFrames later
  EXPECT_EQ(routeWhy, relocalizing);
  EXPECT_GE(relocalizedSaid, 20);
}

// The window's Save map (M): the map so far, graph and keyframes, into a new
// microsnap-map-*.map in the working folder, said in the Source panel's
// status; read back, it is the graph the session had.
TEST(UiSession, SaveMapKeepsTheMapAndSaysWhere) {
  test::TempDir dir;
  const fs::path before = fs::current_path();
  fs::current_path(dir.path());
  UiSource source;
  source.path = kScript;
  Session s(source, /*paused=*/true);
  s.controls.steps = 20;
  ASSERT_TRUE(s.waitUntil([&] { return s.frames().size() >= 20; }));
  s.controls.saveMap = true;
  ASSERT_TRUE(s.waitUntil([&] {
    return s.controls.status().message.rfind("saved the map", 0) == 0;
  })) << s.controls.status().message;
  const std::string said = s.controls.status().message;
  const std::string digest = s.frames().back().digest;
  s.controls.quit = true;
  ASSERT_TRUE(s.waitFinished());
  std::vector<fs::path> maps;
  for (const auto& e : fs::directory_iterator(dir.path())) maps.push_back(e.path());
  fs::current_path(before);
  ASSERT_EQ(maps.size(), 1u);
  EXPECT_EQ(maps[0].filename().string().rfind("microsnap-map-", 0), 0u);
  EXPECT_NE(said.find(" to " + maps[0].filename().string()), std::string::npos) << said;
  EXPECT_NE(said.find("continue on it with --map"), std::string::npos) << said;
  graph::ViewGraph g;
  place::KeyframeMemory m;
  loadMap(maps[0].string(), g, &m);
  EXPECT_EQ(graphDigest(g), digest);
  EXPECT_NE(said.find(std::to_string(m.size()) + " keyframes"), std::string::npos) << said;
}

// The Source panel's Open with a .map: the source plays again from its
// start on that map, told "relocalizing" at once and "localized" after the
// answer; a file that is not a map is refused in the status, and the source
// plays on where it was.
TEST(UiSession, OpeningAMapPlaysTheSourceAgainOnItAndAFileThatIsNotAMapIsRefused) {
  test::TempDir dir;
  const std::string map = (dir.path() / "turn.map").string(),
                    bad = (dir.path() / "notes.map").string();
  runExperiment(loadScript(kScript), {}, {}, [&](const Pipeline& p) {
    saveMap(p.stage().graph(), &p.keyframes(), map, MapInfo{});
  });
  std::FILE* f = std::fopen(bad.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not a map\n", f);
  std::fclose(f);
  const MapInfo info = readMapInfo(map);
  ASSERT_GE(info.keyframes, 5);

  Session s(scriptSource(), /*paused=*/true);
  std::mutex m;
  std::vector<LocalizationState> seen;
  s.onFrame = [&](const PipelineFrame& frame) {
    std::lock_guard lock(m);
    seen.push_back(frame.localization);
  };
  s.controls.steps = 8;
  ASSERT_TRUE(s.waitUntil([&] { return s.frames().size() >= 8; }));
  const graph::FrameIndex before = s.frames().back().index;

  s.controls.postOpen(bad);
  ASSERT_TRUE(s.waitUntil([&] { return s.controls.status().error; }));
  EXPECT_EQ(s.controls.status().message.rfind("cannot open " + bad + ": ", 0), 0u)
      << s.controls.status().message;
  s.controls.steps = 4;
  ASSERT_TRUE(s.waitUntil([&] { return s.frames().size() >= 12; }));
  EXPECT_GT(s.frames().back().index, before) << "the source plays on where it was";

  {
    std::lock_guard lock(m);
    for (const LocalizationState& l : seen) EXPECT_EQ(l.state, Localization::Tracking);
    seen.clear();
  }
  s.controls.postOpen(map);
  ASSERT_TRUE(s.waitUntil([&] {
    return s.controls.status().message.rfind("opened the map " + map, 0) == 0;
  })) << s.controls.status().message;
  // Written out, not "(" + std::to_string(...): GCC 12 warns (-Wrestrict,
  // falsely) on that once inlined, and the warning is an error here.
  std::ostringstream counts;
  counts << "(" << info.nodes << " nodes, " << info.keyframes << " keyframes)";
  EXPECT_NE(s.controls.status().message.find(counts.str()), std::string::npos)
      << s.controls.status().message;
  s.clearFrames();
  s.controls.steps = 12;
  ASSERT_TRUE(s.waitUntil([&] { return s.frames().size() >= 12; }));
  EXPECT_LT(s.frames().front().index, before) << "from the source's start";
  std::lock_guard lock(m);
  ASSERT_GE(seen.size(), 12u);
  EXPECT_EQ(seen.front().state, Localization::Relocalizing);
  EXPECT_EQ(seen.front().lostBecause, "a saved map was loaded");
  EXPECT_EQ(seen.back().state, Localization::Tracking);
  EXPECT_EQ(seen.back().relocalizations, 1);
}

}  // namespace
}  // namespace microsnap::app
