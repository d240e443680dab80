// microsnap bench ui: the window's frame time on synthetic graphs, and the
// processing rate with the window open against headless, as JSON.  Needs a
// display (Xvfb is fine: then the figures are llvmpipe's, on the CPU).
#include <algorithm>
#include <chrono>
#include <ctime>
#include <iostream>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "app/cli/commands.h"
#include "app/simulation/experiment.h"
#include "app/window_session/ui_session.h"
#include "ui/window.h"

namespace microsnap::app {

namespace {

// N nodes at random bearings (elevation within +-60), each joined to the 7
// that follow it in azimuth (about 14 arcs per node, as real graphs have
// after thinning), a 640x480 frame with 300 features, a 20-hop route.
std::shared_ptr<ui::ViewSnapshot> syntheticSnapshot(int nodes, std::uint64_t seed) {
  auto s = std::make_shared<ui::ViewSnapshot>();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> az(-180, 180), el(-60, 60), px(0, 640), py(0, 480);
  s->nodes.resize(static_cast<std::size_t>(nodes));
  for (int i = 0; i < nodes; ++i) s->nodes[i] = {i, az(rng), el(rng), 3, 14};
  std::vector<int> order(static_cast<std::size_t>(nodes));
  for (int i = 0; i < nodes; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return s->nodes[a].azimuth_deg < s->nodes[b].azimuth_deg; });
  for (int i = 0; i < nodes; ++i) {
    for (int k = 1; k <= 7 && i + k < nodes; ++k) s->arcs.emplace_back(order[i], order[i + k]);
  }
  s->arcCount = s->arcs.size() * 2;
  s->image = cv::Mat(480, 640, CV_8UC1);
  cv::randu(s->image, 0, 255);
  for (int i = 0; i < 300; ++i) {
    s->features.push_back({px(rng), py(rng), 6, static_cast<ui::FeatureState>(i % 4)});
  }
  s->route.targetSet = s->route.reachable = true;
  s->route.target = order[static_cast<std::size_t>(nodes / 2)];
  for (int k = 0; k < 20 && k < nodes; ++k) s->route.path.push_back(order[k * (nodes / 21)]);
  s->route.length_deg = 120;
  s->frame = 1;
  s->sequence = 1;
  s->source = "bench ui: synthetic graph";
  for (int i = 0; i < 300; ++i) {
    s->routeLength_deg.push_back(static_cast<float>(i % 100));
    s->framesPerSecond.push_back(24);
    s->stageMs.push_back({1, 3, 0.1f, 0.3f, 0.1f, 0.5f});
  }
  return s;
}

struct Spread {
  double median = 0, p95 = 0, mean = 0;
};

Spread spreadOf(std::vector<double> v) {
  Spread s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = v[v.size() / 2];
  s.p95 = v[static_cast<std::size_t>(0.95 * (v.size() - 1))];
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  return s;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU time of the calling thread, in seconds.
double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Timed {
  double wall_s = 0, cpu_s = 0;  // cpu_s: the processing thread's
};

// The window's processing of `source` (speed 0: unpaced) from opening it to
// its last frame, with the window open when `window` is set (it closes when
// the source ends).
Timed timedSession(const UiSource& source, const ui::WindowOptions* window) {
  ui::SnapshotSlot slot;
  ui::Controls controls;
  controls.speed = source.speed;
  Timed timed;
  std::string error;
  runWindowOver(slot, controls, window, [&] {
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = threadCpuSeconds();
    std::jthread watcher([&] {
      while (!controls.finished && !controls.quit) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      timed.wall_s = secondsSince(t0);
      controls.quit = true;
    });
    try {
      runSession(source, slot, controls);  // after the last frame it only waits for quit
    } catch (const std::exception& e) {
      error = e.what();
      controls.quit = true;
    }
    timed.cpu_s = threadCpuSeconds() - cpu0;
  });
  if (!error.empty()) throw std::runtime_error(error);
  return timed;
}

}  // namespace

int runUiBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench ui", args, {"frames", "script", "repeat"}, {});
  const int frames = o.integer("frames", 200, 10, 100000);
  const int repeat = o.integer("repeat", 3, 1, 100);
  const std::string scriptPath =
      o.text("script", std::string(MICROSNAP_ASSETS_DIR) + "/scripts/pivot.msnap");
  if (!ui::displayAvailable()) {
    std::cerr << "error: microsnap bench ui needs a display (try xvfb-run -a)\n";
    return 1;
  }
  std::ostringstream out;
  out.precision(4);
  out << "{\"frames\": " << frames << ", \"window\": [";
  const int sizes[] = {4000, 100000};
  for (std::size_t i = 0; i < 2; ++i) {
    ui::SnapshotSlot slot;
    slot.publish(syntheticSnapshot(sizes[i], 7));
    ui::Controls controls;
    controls.paused = true;
    std::vector<double> ms;
    ui::WindowOptions w;
    w.benchmarkFrames = frames;
    w.frameTimes_ms = &ms;
    ui::runWindow(slot, controls, w);
    const Spread s = spreadOf(ms);
    out << (i ? ", " : "") << "{\"nodes\": " << sizes[i] << ", \"arc_pairs\": " << sizes[i] * 7
        << ", \"frame_ms_median\": " << s.median << ", \"frame_ms_p95\": " << s.p95
        << ", \"fps\": " << (s.mean > 0 ? 1000.0 / s.mean : 0) << "}";
  }
  // Processing as fast as it goes: `microsnap headless`'s experiment, the
  // window's session without a window, and the session with the window open.
  // On a shared VM one run of the same code varies by 30% (45 or 60 fps, in
  // phases), so each repetition runs the three back to back, in an order
  // rotated from one repetition to the next, and the slowdowns are the medians
  // of each repetition's ratios.
  const HeadlessScript script = loadScript(scriptPath);
  UiSource source;
  source.path = scriptPath;
  source.params = pipelineParamsOf(script);
  source.speed = 0;
  std::vector<Timed> headless, session, withWindow;
  std::vector<double> drawn_hz, vsSession, vsHeadless, cpuShare;
  std::size_t scriptFrames = 0;
  for (int r = 0; r < repeat; ++r) {
    for (int k = 0; k < 3; ++k) {
      switch ((r + k) % 3) {
        case 0: {
          const auto t0 = std::chrono::steady_clock::now();
          const double cpu0 = threadCpuSeconds();
          scriptFrames = runExperiment(script).frames;
          headless.push_back({secondsSince(t0), threadCpuSeconds() - cpu0});
          break;
        }
        case 1:
          session.push_back(timedSession(source, nullptr));
          break;
        default: {
          std::int64_t drawn = 0;
          ui::WindowOptions w;
          w.closeWhenFinished = true;
          w.framesDrawn = &drawn;
          withWindow.push_back(timedSession(source, &w));
          drawn_hz.push_back(static_cast<double>(drawn) / withWindow.back().wall_s);
        }
      }
    }
    vsSession.push_back(withWindow.back().wall_s / session.back().wall_s - 1.0);
    vsHeadless.push_back(withWindow.back().wall_s / headless.back().wall_s - 1.0);
    cpuShare.push_back(withWindow.back().cpu_s / withWindow.back().wall_s);
  }
  const double n = static_cast<double>(scriptFrames);
  const auto median = [](const std::vector<Timed>& runs, double Timed::*field) {
    std::vector<double> v;
    for (const Timed& t : runs) v.push_back(t.*field);
    return spreadOf(v).median;
  };
  const auto list = [](const std::vector<double>& v) {
    std::ostringstream l;
    l.precision(4);
    l << '[';
    for (std::size_t i = 0; i < v.size(); ++i) l << (i ? ", " : "") << v[i];
    l << ']';
    return l.str();
  };
  const auto runFps = [&](const std::vector<Timed>& runs) {
    std::vector<double> fps;
    for (const Timed& t : runs) fps.push_back(n / t.wall_s);
    return list(fps);
  };
  out << "], \"script\": \"" << script.path << "\", \"script_frames\": " << scriptFrames
      << ", \"repeat\": " << repeat
      << ", \"headless_fps\": " << n / median(headless, &Timed::wall_s)
      << ", \"session_fps\": " << n / median(session, &Timed::wall_s)
      << ", \"with_window_fps\": " << n / median(withWindow, &Timed::wall_s)
      << ", \"window_redraw_hz\": " << spreadOf(drawn_hz).median
      << ", \"slowdown_vs_session\": " << spreadOf(vsSession).median
      << ", \"slowdown_vs_headless\": " << spreadOf(vsHeadless).median
      << ", \"processing_cpu_share_with_window\": " << spreadOf(cpuShare).median
      << ", \"processing_cpu_ms_per_frame\": {\"headless\": "
      << 1e3 * median(headless, &Timed::cpu_s) / n
      << ", \"session\": " << 1e3 * median(session, &Timed::cpu_s) / n
      << ", \"with_window\": " << 1e3 * median(withWindow, &Timed::cpu_s) / n
      << "}, \"runs\": {\"headless_fps\": " << runFps(headless)
      << ", \"session_fps\": " << runFps(session)
      << ", \"with_window_fps\": " << runFps(withWindow)
      << ", \"slowdown_vs_session\": " << list(vsSession)
      << ", \"slowdown_vs_headless\": " << list(vsHeadless) << "}}";
  std::cout << out.str() << std::endl;
  return 0;
}

}  // namespace microsnap::app
