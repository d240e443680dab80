// The window's session playing a source: to the headless graph, seeking, recording and opening.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "app/simulation/experiment.h"
#include "app/simulation/script_items.h"
#include "app/simulation/scripted_camera.h"
#include "app/window_session/ui_session.h"
#include "ui_session_test_support.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

using ui_session_test_support::digestOf;
using ui_session_test_support::freshDir;
using ui_session_test_support::kEuroc;
using ui_session_test_support::kScript;
using ui_session_test_support::scriptSource;
using ui_session_test_support::Session;

double angleBetween_deg(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d d = a.t() * b;
  const double c = std::clamp((d(0, 0) + d(1, 1) + d(2, 2) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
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
  EXPECT_EQ(static_cast<int>(snap->liveNodes), headless.nodes);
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
  EXPECT_EQ(processed,
            std::vector<graph::FrameIndex>(
                delivered.begin(), std::find(delivered.begin(), delivered.end(), last) + 1));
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

// Records from frame 15 of `script` and replays the recording: the largest
// angle between a replayed frame's orientation and the session's at that time.
double midStreamRecordingReplayed(const std::string& script, const std::string& name) {
  const fs::path folder = freshDir(name);
  UiSource source = scriptSource(folder.string());
  source.path = script;
  Session s(source, /*paused=*/true);
  s.onFrame = [&](const PipelineFrame& f) {
    if (f.index >= 15) s.controls.record = true;
  };
  s.controls.paused = false;
  EXPECT_TRUE(s.waitFinished());
  s.controls.record = false;
  EXPECT_TRUE(s.waitUntil([&] { return !s.controls.status().recording; }));
  const ui::Controls::Status st = s.controls.status();
  EXPECT_FALSE(st.error) << st.message;
  const auto played = s.frames();
  RecordingItems replay(Recording::open(st.recordingDir));
  EXPECT_GT(replay.recording().frames().size(), 5u);
  EXPECT_LT(replay.recording().frames().size(), played.size());
  // Every replayed frame sees the orientation the session had at that time.
  int compared = 0;
  double worst = 0;
  digestOf(
      replay,
      [&](const Pipeline&, const PipelineFrame& f) {
        const auto same = std::find_if(played.begin(), played.end(),
                                       [&](const auto& g) { return g.t_ns == f.t_ns; });
        ASSERT_NE(same, played.end());
        EXPECT_GT(same->index, 15);
        worst = std::max(worst, angleBetween_deg(same->cameraToWorld, f.cameraToWorld));
        ++compared;
      },
      pipelineParamsOf(loadScript(script)));
  EXPECT_EQ(compared, static_cast<int>(replay.recording().frames().size()));
  std::cout << "[ figure   ] mid-stream recording of " << script << ": " << compared
            << " frames replayed, orientation within " << worst << " deg of the session's\n";
  fs::remove_all(folder);
  return worst;
}

TEST(UiSession, ARecordingStartedMidStreamKeepsTheMapsWorldFrame) {
  // The gyro's turn alone: the replay starts where the session was and
  // integrates the same readings.
  EXPECT_LT(
      midStreamRecordingReplayed(
          std::string(MICROSNAP_TEST_SCRIPTS) + "/short-turn-gyro-only.msnap", "record-mid-gyro"),
      0.01)
      << "degrees between the session's and the replay's orientation";
  // Fused with vision: the fusion's learnt variances are not in the
  // recording, so its replay learns them again from its own first frames;
  // the frame is still the map's (a new one would be degrees off).
  EXPECT_LT(midStreamRecordingReplayed(kScript, "record-mid-fused"), 0.05)
      << "degrees between the session's and the replay's orientation";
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

}  // namespace
}  // namespace microsnap::app
