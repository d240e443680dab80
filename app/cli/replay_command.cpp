// microsnap replay DIR: a recording in the EuRoC/ASL layout through the same
// processing as a live stream.  A reader thread turns the recording into the
// stream's items (hello from sensor.yaml, gyro and frames in time order) and
// hands them over a blocking queue (back-pressure: nothing is dropped); this
// thread processes them, in real time by the timestamps or as fast as it can.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>

#include "app/cli/commands.h"
#include "app/cli/map_options.h"
#include "app/cli/stream_options.h"
#include "app/report/json.h"
#include "app/simulation/experiment.h"
#include "app/simulation/truth_scorer.h"
#include "app/stream/item_source.h"
#include "app/stream/queue_items.h"
#include "app/stream/source_thread.h"
#include "app/stream/stream_processor.h"
#include "app/window_session/ui_session.h"
#include "net/handoff_queue.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;

// "[########............] 48/95 frames  2.4/4.7 s  312 nodes"
void drawProgress(std::int64_t done, std::size_t total, double t_s, double total_s, int nodes) {
  constexpr int kWidth = 30;
  const double share = total ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  const int filled = static_cast<int>(std::lround(share * kWidth));
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  char line[160];
  std::snprintf(line, sizeof line, "\r[%s] %lld/%zu frames  %.1f/%.1f s  %d nodes ", bar.c_str(),
                static_cast<long long>(done), total, t_s, total_s, nodes);
  std::cerr << line << std::flush;
}

}  // namespace

int runReplay(const std::vector<std::string>& args) {
  if (args.empty() || args[0].rfind("--", 0) == 0) {
    throw UsageError(
        "microsnap replay: expected a recording folder, e.g. assets/euroc_v1_01_excerpt");
  }
  std::set<std::string> valueOptions = {"speed",  "start", "expect", "same-place",
                                        "camera", "map",   "save"};
  valueOptions.insert(kStreamOptions.begin(), kStreamOptions.end());
  valueOptions.insert(kUiOptionNames.begin(), kUiOptionNames.end());
  const Options o("microsnap replay", {args.begin() + 1, args.end()}, valueOptions,
                  {"fast", "quiet", "progress", "no-progress", "ui", "no-ui", "no-gyro"});
  const bool noGyro = o.flag("no-gyro");
  const double speed = o.flag("fast") ? 0.0 : o.real("speed", 1.0, 0.01, 1000);
  const double start_s = o.real("start", 0, 0, 1e7);
  // Real cameras move as they turn: a near point's bearing changes by its
  // distance over the camera's, so a place is wider than a panorama's 1 deg.
  const double samePlace_deg = o.real("same-place", 2.0, 0.01, 180.0);
  PipelineParams params;
  TargetPlan target;
  std::optional<ExpectationFile> expected;
  try {
    params = streamParamsFrom(o);
    target = targetFrom(o);
  } catch (const ScriptError& e) {
    throw UsageError(std::string("--params-from: ") + e.what());
  }
  if (o.has("expect")) {
    try {
      expected = loadExpectations(o.text("expect", ""));
    } catch (const ScriptError& e) {
      throw UsageError(std::string("--expect: ") + e.what());
    }
    if (!expected->targets.empty()) {
      if (o.has("target") || o.has("target-node")) {
        throw UsageError("--expect " + expected->path +
                         " has target lines: give the target there or by --target, not both");
      }
      target = targetPlanOf(expected->targets);
    }
  }

  if (o.flag("ui") && !o.flag("no-ui") && o.has("save")) {
    throw UsageError(
        "microsnap replay: --save keeps the map of a replay without the window (in the window: "
        "Save map, M)");
  }
  if (o.flag("ui") && !o.flag("no-ui")) {
    if (expected) throw UsageError("microsnap replay: --expect scores a replay without the window");
    UiSource source;
    source.cameraFile = o.text("camera", "");
    source.withoutGyro = noGyro;
    source.path = args[0];
    source.map = checkedMapFrom(o);
    source.params = params;
    source.targets = target;
    source.speed = speed;
    source.start_s = start_s;
    return runWithUi(source, windowOptionsFrom(o));
  }
  Recording recording = [&] {
    try {
      return Recording::open(args[0], o.text("camera", ""));
    } catch (const RecordingError& e) {
      throw UsageError(std::string("microsnap replay: ") + e.what());
    }
  }();
  for (const std::string& n : recording.notes()) std::cerr << "note: " << n << "\n";
  for (const std::string& p : recording.problems()) std::cerr << "warning: " << p << "\n";
  if (recording.frames().empty()) {
    std::cerr << "error: " << args[0] << ": no frame can be replayed\n";
    return 1;
  }
  if (expected && recording.truth().empty()) {
    std::cerr << "error: microsnap replay --expect: " << args[0]
              << " has no ground truth (mav0/state_groundtruth_estimate0/data.csv) to score "
                 "against\n";
    return 2;
  }
  const std::size_t framesListed = recording.frames().size();
  const std::size_t problemsListed = recording.problems().size();
  // --no-gyro: the recording as a camera without one (vision gives the orientation).
  RecordingItems items(std::move(recording), start_s, noGyro);
  const auto& frames = items.recording().frames();
  const double total_s = items.secondsOf(frames.back().t_ns);
  if (expected) {
    for (const Expectation& e : expected->expectations) {
      if (e.at_s > total_s + 1e-6) {
        throw UsageError(std::string("microsnap replay --expect: ") +
                         ScriptError(expected->path, e.line,
                                     "time " + std::to_string(e.at_s) +
                                         " s is beyond the recording's end (" +
                                         std::to_string(total_s) + " s)")
                             .what());
      }
    }
  }
  const bool progress =
      !o.flag("no-progress") && (o.flag("progress") || isatty(STDERR_FILENO) != 0);
  const bool quiet = o.flag("quiet");

  net::HandoffQueue queue(8, net::HandoffQueue::Policy::Block);
  StreamProcessor processor(
      params, target,
      quiet ? StreamProcessor::LineSink{}
            : [](const std::string& line) { std::cout << line << "\n"; },
      [&](const std::string& w) {
        if (progress) std::cerr << "\n";
        std::cerr << "warning: " << w << "\n";
      });
  startOnMapFrom(o, processor);
  // A recording with ground truth: every frame scored as headless scores a script.
  RecordingScore truth(items.recording(), samePlace_deg,
                       expected ? expected->expectations : std::vector<Expectation>{});
  processor.setFrameHook(
      [&](const Pipeline& p, const PipelineFrame& f) { truth.add(p, f, items.secondsOf(f.t_ns)); });
  const auto wallStart = Clock::now();
  {
    SourceThread reader(items, speed, queue);
    QueueItems stream(queue, items.name(), {}, std::chrono::hours(1));
    auto lastDraw = Clock::now() - std::chrono::seconds(1);
    while (auto item = stream.next()) {
      const bool frame = std::holds_alternative<net::FrameItem>(*item);
      const std::int64_t t_ns = frame ? std::get<net::FrameItem>(*item).capture_ns : 0;
      if (!processor.consume(std::move(*item))) break;
      if (progress && frame && Clock::now() - lastDraw > std::chrono::milliseconds(100)) {
        const auto* p = processor.pipeline();
        drawProgress(processor.counts().frames, framesListed, items.secondsOf(t_ns), total_s,
                     p ? p->stage().graph().liveNodeCount() : 0);
        lastDraw = Clock::now();
      }
    }
    reader.stop();
  }
  if (progress) {
    const auto* p = processor.pipeline();
    drawProgress(processor.counts().frames, framesListed, total_s, total_s,
                 p ? p->stage().graph().liveNodeCount() : 0);
    std::cerr << "\n";
  }
  for (const std::string& p : items.problems()) std::cerr << "warning: " << p << "\n";
  const double wall_s = std::chrono::duration<double>(Clock::now() - wallStart).count();
  const std::size_t problems = problemsListed + items.problems().size();
  std::cout << "{\"summary\": true, \"mode\": \"replay\", \"recording\": "
            << jsonString(items.recording().root()) << ", \"frames_listed\": " << framesListed
            << ", \"frames_unreadable\": " << items.skipped() << ", \"problems\": " << problems
            << ", " << processor.summaryMembers() << ", \"groundtruth\": " << truth.json();
  bool passed = true;
  if (expected) {
    const std::vector<ExpectationResult> results = truth.evaluate();
    passed = std::all_of(results.begin(), results.end(),
                         [](const ExpectationResult& e) { return e.passed; });
    std::cout << ", \"expect\": " << jsonString(expected->path)
              << ", \"passed\": " << (passed ? "true" : "false")
              << ", \"expectations\": " << expectationsJson(results);
  }
  std::cout << ", \"wall_s\": " << wall_s
            << ", \"fps\": " << (wall_s > 0 ? processor.counts().frames / wall_s : 0.0) << "}"
            << std::endl;
  const auto& c = processor.counts();
  const bool saved = saveMapFrom(o, processor, "microsnap replay " + items.recording().root());
  return passed && saved && problems == 0 && c.undecodable == 0 && c.rejected == 0 ? 0 : 1;
}

}  // namespace microsnap::app
