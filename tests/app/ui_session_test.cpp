// The window's processing side without a window: sources as stream items
// (scripts and recordings), and the session's seek, record and open, driven
// through ui::Controls as the window drives them.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>
#include <unistd.h>

#include "app/simulation/experiment.h"
#include "app/simulation/script_items.h"
#include "app/simulation/scripted_camera.h"
#include "app/stream/stream_processor.h"
#include "app/window_session/ui_session.h"
#include "net/handoff_queue.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kScript = std::string(MICROSNAP_TEST_SCRIPTS) + "/short-turn.msnap";
const std::string kEuroc = MICROSNAP_TEST_EUROC;

// Every item of a source through a StreamProcessor (with the source's own
// parameters, else `params`); returns the graph's digest.
std::string digestOf(ItemSource& items, StreamProcessor::FrameHook hook = {},
                     const PipelineParams& params = {}) {
  StreamProcessor p(items.params().value_or(params), {}, {}, {});
  if (hook) p.setFrameHook(std::move(hook));
  while (auto item = items.next()) {
    if (!p.consume(std::move(*item))) break;
  }
  return p.pipeline() ? graphDigest(p.pipeline()->stage().graph()) : "";
}

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("microsnap-" + name + "-" +
                                                    std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

double angleBetween_deg(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d d = a.t() * b;
  const double c = std::clamp((d(0, 0) + d(1, 1) + d(2, 2) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

TEST(ItemSource, AScriptsItemsBuildTheHeadlessGraph) {
  const HeadlessScript script = loadScript(kScript);
  const ExperimentSummary headless = runExperiment(script);
  ScriptItems items(kScript);
  int frames = 0;
  EXPECT_EQ(digestOf(items, [&](const Pipeline&, const PipelineFrame&) { ++frames; }),
            headless.graphDigest);
  EXPECT_EQ(frames, headless.frames);
  EXPECT_GT(headless.nodes, 0);
  EXPECT_EQ(items.position(), items.frames());
}

TEST(ItemSource, ARecordingComesHelloFirstThenGyroBeforeEachFrameInTimeOrder) {
  RecordingItems items(Recording::open(kEuroc));
  auto sequence = [&] {
    std::vector<std::string> out;
    std::int64_t last = 0;
    while (auto item = items.next()) {
      if (std::holds_alternative<net::HelloItem>(*item)) {
        EXPECT_TRUE(out.empty()) << "the hello comes first";
        out.push_back("hello");
      } else if (const auto* g = std::get_if<net::GyroItem>(&*item)) {
        for (const net::GyroReading& r : g->readings) {
          EXPECT_GT(r.t_ns, last);
          last = r.t_ns;
        }
        out.push_back("gyro " + std::to_string(g->readings.size()));
      } else if (const auto* f = std::get_if<net::FrameItem>(&*item)) {
        EXPECT_GE(f->capture_ns, last);  // every reading up to the frame came before it
        last = f->capture_ns;
        EXPECT_FALSE(f->bytes.empty());
        out.push_back("frame " + std::to_string(f->frameId));
      } else {
        out.push_back("end");
      }
    }
    return out;
  };
  const std::vector<std::string> first = sequence();
  ASSERT_EQ(first.size(), 1u + 6u * 2u + 1u) << "hello, 6 x (gyro, frame), end";
  EXPECT_EQ(first.back(), "end");
  EXPECT_EQ(items.position(), 6u);
  EXPECT_FALSE(items.next().has_value());
  items.rewind();
  EXPECT_EQ(sequence(), first);
}

TEST(ItemSource, AnUnreadableFrameIsSkippedAndNamed) {
  const fs::path dir = freshDir("unreadable");
  fs::copy(kEuroc, dir, fs::copy_options::recursive);
  RecordingItems items(Recording::open(dir.string()));
  const std::string gone = items.recording().frames()[2].file;
  fs::remove(gone);  // after the recording was opened: it cannot be read when its turn comes
  int frames = 0;
  while (auto item = items.next()) frames += std::holds_alternative<net::FrameItem>(*item);
  EXPECT_EQ(frames, 5);
  EXPECT_EQ(items.skipped(), 1);
  ASSERT_EQ(items.problems().size(), 1u);
  EXPECT_NE(items.problems()[0].find(gone), std::string::npos) << items.problems()[0];
  fs::remove_all(dir);
}

TEST(ItemSource, AFolderOpensAsARecordingAFileAsAScriptNothingAsAnError) {
  EXPECT_NE(openItems(kEuroc)->name().find("replay"), std::string::npos);
  EXPECT_NE(openItems(kScript)->name().find("headless script"), std::string::npos);
  try {
    openItems("/no/such/recording");
    FAIL() << "opened nothing";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/recording"), std::string::npos) << e.what();
  }
}

// A session on its own thread, as the window runs it, and what it reports.
class Session {
 public:
  explicit Session(const UiSource& source, bool paused = false) : source_(source) {
    controls.speed = 0;  // as fast as it goes
    controls.paused = paused;
    thread_ = std::thread([this] {
      try {
        runSession(source_, slot, controls, [this](const Pipeline& p, const PipelineFrame& f) {
          std::lock_guard lock(mutex_);
          frames_.push_back({f.index, f.t_ns, f.cameraToWorld, graphDigest(p.stage().graph())});
          if (onFrame) onFrame(f);
        });
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex_);
        error_ = e.what();
      }
    });
  }
  ~Session() {
    controls.quit = true;
    thread_.join();
  }

  struct Frame {
    graph::FrameIndex index;
    std::int64_t t_ns;
    cv::Matx33d cameraToWorld;
    std::string digest;
  };
  std::vector<Frame> frames() {
    std::lock_guard lock(mutex_);
    return frames_;
  }
  void clearFrames() {
    std::lock_guard lock(mutex_);
    frames_.clear();
  }
  // Waits (at most a minute) for `done`; false on timeout.
  template <typename F>
  bool waitUntil(F done) {
    const auto until = std::chrono::steady_clock::now() + 60s;
    while (!done()) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }
  bool waitFinished() {
    return waitUntil([&] { return controls.finished.load(); });
  }

  ui::SnapshotSlot slot;
  ui::Controls controls;
  std::function<void(const PipelineFrame&)> onFrame;  // set before frames flow

 private:
  UiSource source_;
  std::mutex mutex_;
  std::vector<Frame> frames_;
  std::string error_;
  std::thread thread_;
};

UiSource scriptSource(const std::string& recordFolder = "") {
  UiSource s;
  s.path = kScript;
  s.recordFolder = recordFolder;
  return s;
}

TEST(UiSession, PlaysAScriptToTheHeadlessGraph) {
  const ExperimentSummary headless = runExperiment(loadScript(kScript));
  Session s(scriptSource());
  ASSERT_TRUE(s.waitFinished());
  const auto frames = s.frames();
  ASSERT_EQ(static_cast<int>(frames.size()), headless.frames);
  EXPECT_EQ(frames.back().digest, headless.graphDigest);
  const auto snap = s.slot.latest();
  ASSERT_TRUE(snap);
  EXPECT_EQ(snap->sourcePosition, snap->sourceFrames);
  EXPECT_EQ(static_cast<int>(snap->nodes.size()), headless.nodes);
}

TEST(UiSession, EveryNodeHasAThumbnailThatNeverChanges) {
  using T = ui::Thumbnails;
  Session s(scriptSource(), /*paused=*/true);
  s.controls.seekTo = 0.6;
  ASSERT_TRUE(s.waitUntil([&] {
    const auto snap = s.slot.latest();
    return snap && snap->sourcePosition * 2 > snap->sourceFrames;
  }));
  std::this_thread::sleep_for(100ms);  // paused at the seek's frame
  const auto early = s.slot.latest();
  std::vector<std::vector<std::uint8_t>> copies;  // the early patches, as they were
  for (const auto& n : early->nodes) {
    const std::uint8_t* p = early->thumbnails.patch(n.id);
    ASSERT_NE(p, nullptr) << "node " << n.id;
    copies.emplace_back(p, p + T::kSize * T::kSize);
  }
  ASSERT_GT(copies.size(), 0u);
  s.controls.paused = false;
  ASSERT_TRUE(s.waitFinished());
  const auto late = s.slot.latest();
  ASSERT_GT(late->nodes.size(), early->nodes.size());
  int textured = 0;
  for (const auto& n : late->nodes) {
    const std::uint8_t* p = late->thumbnails.patch(n.id);
    ASSERT_NE(p, nullptr) << "node " << n.id;
    const auto [lo, hi] = std::minmax_element(p, p + T::kSize * T::kSize);
    textured += *hi - *lo > 10;  // a feature's surroundings, not a blank
  }
  EXPECT_GT(textured, static_cast<int>(late->nodes.size()) * 9 / 10);
  for (std::size_t id = 0; id < copies.size(); ++id) {
    const int node = static_cast<int>(id);
    // The early snapshot still holds what it was given, and so does the late one.
    EXPECT_TRUE(std::equal(copies[id].begin(), copies[id].end(), early->thumbnails.patch(node)));
    EXPECT_TRUE(std::equal(copies[id].begin(), copies[id].end(), late->thumbnails.patch(node)));
  }
  EXPECT_EQ(late->thumbnails.patch(static_cast<int>(late->nodes.size())), nullptr);
}

TEST(UiSession, SeekingBackRebuildsTheMapPlayingThroughMade) {
  Session s(scriptSource());
  ASSERT_TRUE(s.waitFinished());
  const auto straight = s.frames();
  ASSERT_GT(straight.size(), 20u);
  const std::size_t total = s.slot.latest()->sourceFrames;
  // Paused, seek to frame index 20: the frames up to it are processed, no further.
  s.controls.paused = true;
  s.clearFrames();
  s.controls.seekTo = 20.0 / static_cast<double>(total);
  // The last frame playing straight through delivered at or before index 20.
  graph::FrameIndex last = -1;
  for (const auto& f : straight) {
    if (f.index <= 20) last = f.index;
  }
  ASSERT_TRUE(s.waitUntil([&] {
    const auto frames = s.frames();
    return !frames.empty() && frames.back().index == last;
  }));
  std::this_thread::sleep_for(100ms);  // paused: nothing more may come
  const auto upTo20 = s.frames();
  EXPECT_EQ(upTo20.back().index, last);
  for (const auto& f : upTo20) {
    const auto same = std::find_if(straight.begin(), straight.end(),
                                   [&](const auto& g) { return g.index == f.index; });
    ASSERT_NE(same, straight.end());
    EXPECT_EQ(f.digest, same->digest) << "frame " << f.index;
  }
  // Playing on from there ends with the same map as playing straight through.
  s.controls.paused = false;
  ASSERT_TRUE(s.waitFinished());
  EXPECT_EQ(s.frames().back().digest, straight.back().digest);
  EXPECT_EQ(s.frames().size(), straight.size());
}

TEST(UiSession, SeekingForwardWhilePausedProcessesUpToThere) {
  Session s(scriptSource(), /*paused=*/true);
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE(s.frames().empty()) << "paused from the start";
  // The frames the script's link delivers (its drops are seeded), and the
  // last of them at or before the chosen one.
  const HeadlessScript script = loadScript(kScript);
  ScriptedCamera world(script);
  std::vector<graph::FrameIndex> delivered;
  while (auto step = world.next()) {
    if (!step->dropped) delivered.push_back(step->k);
  }
  const auto k = static_cast<graph::FrameIndex>(std::llround(0.5 * world.frames()));
  graph::FrameIndex last = -1;
  for (const auto i : delivered) {
    if (i <= k) last = i;
  }
  s.controls.seekTo = 0.5;
  ASSERT_TRUE(s.waitUntil([&] {
    const auto frames = s.frames();
    return !frames.empty() && frames.back().index == last;
  }));
  std::this_thread::sleep_for(200ms);  // paused: nothing after the chosen frame may come
  const auto frames = s.frames();
  EXPECT_EQ(frames.back().index, last);
  EXPECT_EQ(s.slot.latest()->frame, last);
  // Every delivered frame up to it was processed, in order.
  std::vector<graph::FrameIndex> processed;
  for (const auto& f : frames) processed.push_back(f.index);
  EXPECT_EQ(processed, std::vector<graph::FrameIndex>(
                           delivered.begin(),
                           std::find(delivered.begin(), delivered.end(), last) + 1));
  EXPECT_FALSE(s.controls.finished);
}

TEST(UiSession, ARecordingFromTheStartReplaysToTheSameGraph) {
  const fs::path folder = freshDir("record-all");
  Session s(scriptSource(folder.string()), /*paused=*/true);
  s.controls.record = true;  // before the first frame: the whole stream
  s.controls.paused = false;
  ASSERT_TRUE(s.waitFinished());
  s.controls.record = false;
  ASSERT_TRUE(s.waitUntil([&] { return !s.controls.status().recording; }));
  const ui::Controls::Status st = s.controls.status();
  EXPECT_FALSE(st.error) << st.message;
  EXPECT_NE(st.message.find("recorded"), std::string::npos) << st.message;
  const auto played = s.frames();
  EXPECT_EQ(st.recordedFrames, static_cast<std::int64_t>(played.size()));
  RecordingItems replay(Recording::open(st.recordingDir));
  EXPECT_EQ(replay.recording().frames().size(), played.size());
  // Replayed with the script's parameters (replay --params-from SCRIPT).
  EXPECT_EQ(digestOf(replay, {}, pipelineParamsOf(loadScript(kScript))), played.back().digest);
  fs::remove_all(folder);
}

TEST(UiSession, ARecordingStartedMidStreamKeepsTheMapsWorldFrame) {
  const fs::path folder = freshDir("record-mid");
  Session s(scriptSource(folder.string()), /*paused=*/true);
  s.onFrame = [&](const PipelineFrame& f) {
    if (f.index >= 15) s.controls.record = true;
  };
  s.controls.paused = false;
  ASSERT_TRUE(s.waitFinished());
  s.controls.record = false;
  ASSERT_TRUE(s.waitUntil([&] { return !s.controls.status().recording; }));
  const ui::Controls::Status st = s.controls.status();
  ASSERT_FALSE(st.error) << st.message;
  const auto played = s.frames();
  RecordingItems replay(Recording::open(st.recordingDir));
  ASSERT_GT(replay.recording().frames().size(), 5u);
  EXPECT_LT(replay.recording().frames().size(), played.size());
  // Every replayed frame sees the orientation the session had at that time.
  int compared = 0;
  double worst = 0;
  digestOf(replay, [&](const Pipeline&, const PipelineFrame& f) {
    const auto same = std::find_if(played.begin(), played.end(),
                                   [&](const auto& g) { return g.t_ns == f.t_ns; });
    ASSERT_NE(same, played.end());
    EXPECT_GT(same->index, 15);
    worst = std::max(worst, angleBetween_deg(same->cameraToWorld, f.cameraToWorld));
    ++compared;
  });
  EXPECT_EQ(compared, static_cast<int>(replay.recording().frames().size()));
  EXPECT_LT(worst, 0.01) << "degrees between the session's and the replay's orientation";
  std::cout << "[ figure   ] mid-stream recording: " << compared
            << " frames replayed, orientation within " << worst << " deg of the session's\n";
  fs::remove_all(folder);
}

TEST(UiSession, AMissingSourceIsNamedAndTheCurrentOneKeepsPlaying) {
  Session s(scriptSource(), /*paused=*/true);
  s.controls.postOpen("/no/such/recording");
  ASSERT_TRUE(s.waitUntil([&] { return !s.controls.status().message.empty(); }));
  const ui::Controls::Status st = s.controls.status();
  EXPECT_TRUE(st.error);
  EXPECT_NE(st.message.find("/no/such/recording"), std::string::npos) << st.message;
  // A script with a mistake is named by file and line.
  s.controls.postOpen(std::string(MICROSNAP_TEST_SCRIPTS) + "/bad_keyword.msnap");
  ASSERT_TRUE(s.waitUntil(
      [&] { return s.controls.status().message.find("bad_keyword") != std::string::npos; }));
  EXPECT_NE(s.controls.status().message.find("bad_keyword.msnap:3"), std::string::npos)
      << s.controls.status().message;
  s.controls.paused = false;
  ASSERT_TRUE(s.waitFinished());
  const auto snap = s.slot.latest();
  EXPECT_NE(snap->source.find("short-turn.msnap"), std::string::npos) << snap->source;
  EXPECT_EQ(snap->sourcePosition, snap->sourceFrames);
}

TEST(UiSession, OpensAnotherSourceWithAFreshMap) {
  Session s(scriptSource());
  ASSERT_TRUE(s.waitFinished());
  s.clearFrames();
  s.controls.postOpen(kEuroc);
  ASSERT_TRUE(s.waitUntil([&] {
    const auto snap = s.slot.latest();
    return s.controls.finished && snap && snap->source.find("replay") != std::string::npos;
  }));
  const auto frames = s.frames();
  ASSERT_EQ(frames.size(), 6u) << "the excerpt's frames, nothing of the script";
  const auto snap = s.slot.latest();
  EXPECT_EQ(snap->sourceFrames, 6u);
  EXPECT_EQ(snap->image.cols, 752);
  EXPECT_FALSE(s.controls.status().error) << s.controls.status().message;
}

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

}  // namespace
}  // namespace microsnap::app
