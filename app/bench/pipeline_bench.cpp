// microsnap bench pipeline: the whole stage, measured, as JSON.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <random>
#include <sstream>

#include "app/cli/commands.h"
#include "app/report/json.h"
#include "app/report/statistics.h"
#include "app/simulation/experiment.h"
#include "graph/bearing_index.h"
#include "graph/route.h"

namespace microsnap::app {

int runPipelineBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench pipeline", args,
                  {"panorama", "seconds", "prior-nodes", "route", "pitch-rate", "weighting"});
  HeadlessScript script;
  script.path = "(bench pipeline)";
  script.panorama = o.text("panorama", bundledPanoramaPath());
  const double seconds = o.real("seconds", 60.0, 1.0, 3600.0);
  script.gyro.noise_deg_s = 0.05;
  script.startPitch_deg = -5.0;
  // The pivot, with the pitch sweeping (a new band of the panorama on every
  // turn) so the graph keeps growing: at 5 deg/s between -35 and +25
  // degrees, at 10 deg/s between -65 and +55, most of the sphere.
  const double pitchRate = o.real("pitch-rate", 5.0, 0.0, 20.0);
  for (double t = 0; t < seconds; t += 3.0) {
    MotionSegment m;
    m.kind = MotionSegment::Kind::Rotate;
    m.yawRate_deg_s = 30.0;
    const int leg = static_cast<int>(t / 3.0) % 4;
    m.pitchRate_deg_s = leg < 2 ? pitchRate : -pitchRate;
    if (static_cast<int>(t / 12.0) % 2 == 1) m.pitchRate_deg_s = -m.pitchRate_deg_s;
    m.duration_s = std::min(3.0, seconds - t);
    script.motion.push_back(m);
  }
  script.targets.push_back({TargetSelection::Kind::Bearing, 5.0, -5.0, -1, 0.5, 0});
  const int prior = o.integer("prior-nodes", 0, 0, 10000000);
  const int weighting = o.integer("weighting", 0, 0, 1);
  script.params.push_back({"weighting", std::to_string(weighting), 0});
  script.params.push_back({"priorNodes", std::to_string(prior), 0});
  // "tree" keeps the route in a shortest-path tree (the pipeline's default);
  // an algorithm's name searches anew each frame with it.
  const std::string route = o.text("route", "tree");
  script.params.push_back({"routeTree", route == "tree" ? "1" : "0", 0});
  if (route != "tree") script.params.push_back({"routeAlgorithm", route, 0});

  std::vector<double> pipeline, pipelineAtScale;
  std::vector<StageTimes> all;
  int framesAtScale = 0;
  const ExperimentSummary s = runExperiment(script, [&](const FrameRecord& f) {
    pipeline.push_back(f.ms.pipeline_ms());
    all.push_back(f.ms);
    if (f.nodes - prior >= 4000) {
      pipelineAtScale.push_back(f.ms.pipeline_ms());
      ++framesAtScale;
    }
  });
  auto med = [&](double StageTimes::*m) {
    std::vector<double> v;
    for (const StageTimes& t : all) v.push_back(t.*m);
    return median(v);
  };
  std::ostringstream out;
  out.precision(4);
  const double ms = median(pipeline);
  out << "{\"panorama\": " << jsonString(script.panorama) << ", \"seconds\": " << seconds
      << ", \"pitch_rate_deg_s\": " << pitchRate << ", \"frames\": " << s.frames
      << ", \"threads\": 1, \"route\": " << jsonString(route) << ", \"prior_nodes\": " << prior
      << ", \"weighting\": " << weighting << ", \"nodes\": " << s.nodes
      << ", \"active_nodes\": " << s.activeNodes << ", \"arcs\": " << s.arcs
      << ", \"fps\": " << (ms > 0 ? 1000.0 / ms : 0.0) << ", \"pipeline_ms_median\": " << ms
      << ", \"pipeline_ms_p90\": " << percentile(pipeline, 0.9)
      << ", \"frames_at_4000_nodes\": " << framesAtScale << ", \"fps_at_4000_nodes\": "
      << (pipelineAtScale.empty() ? 0.0 : 1000.0 / median(pipelineAtScale))
      << ", \"median_ms\": {\"decode\": " << med(&StageTimes::decode_ms)
      << ", \"features\": " << med(&StageTimes::features_ms)
      << ", \"vision\": " << med(&StageTimes::vision_ms)
      << ", \"persistence\": " << med(&StageTimes::persistence_ms)
      << ", \"matching\": " << med(&StageTimes::matching_ms)
      << ", \"insertion\": " << med(&StageTimes::insertion_ms)
      << ", \"route\": " << med(&StageTimes::route_ms) << "}"
      << ", \"false_closures\": " << s.falseClosures << ", \"loop_closures\": " << s.loopClosures
      << ", \"route_error_mean_deg\": " << s.routeErrorMean_deg
      << ", \"heuristic_scale\": " << s.heuristicScale << "}";
  std::cout << out.str() << std::endl;
  return 0;
}

}  // namespace microsnap::app
