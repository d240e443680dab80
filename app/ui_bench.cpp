// microsnap bench ui: the window's frame time on synthetic graphs, and the
// processing rate with the window open against headless, as JSON.  Needs a
// display (Xvfb is fine: then the figures are llvmpipe's, on the CPU).
#include <algorithm>
#include <chrono>
#include <iostream>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>

#include "app/commands.h"
#include "app/experiment.h"
#include "app/ui_session.h"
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

}  // namespace

int runUiBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench ui", args, {"frames", "script"}, {});
  const int frames = o.integer("frames", 200, 10, 100000);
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
  // Processing with the window open (as fast as it goes) against headless.
  const HeadlessScript script = loadScript(scriptPath);
  auto t0 = std::chrono::steady_clock::now();
  const ExperimentSummary headless = runExperiment(script);
  const double headless_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  UiSource source;
  source.path = scriptPath;
  source.params = pipelineParamsOf(script);
  source.speed = 0;
  ui::WindowOptions w;
  w.closeWhenFinished = true;
  t0 = std::chrono::steady_clock::now();
  runWithUi(source, w);
  const double ui_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out << "], \"script\": \"" << script.path << "\", \"script_frames\": " << headless.frames
      << ", \"headless_fps\": " << headless.frames / headless_s
      << ", \"with_window_fps\": " << headless.frames / ui_s
      << ", \"slowdown\": " << (headless_s > 0 ? ui_s / headless_s - 1.0 : 0) << "}";
  std::cout << out.str() << std::endl;
  return 0;
}

}  // namespace microsnap::app
