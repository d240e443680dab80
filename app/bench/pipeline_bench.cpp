// microsnap bench pipeline / bench route: the whole stage and the route
// search, measured, as JSON.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <random>
#include <sstream>

#include "app/cli/commands.h"
#include "app/simulation/experiment.h"
#include "app/report/json.h"
#include "app/report/statistics.h"
#include "graph/bearing_index.h"
#include "graph/route.h"

namespace microsnap::app {

int runPipelineBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench pipeline", args,
                  {"panorama", "seconds", "prior-nodes", "route"});
  HeadlessScript script;
  script.path = "(bench pipeline)";
  script.panorama = o.text("panorama", bundledPanoramaPath());
  const double seconds = o.real("seconds", 60.0, 1.0, 3600.0);
  script.gyro.noise_deg_s = 0.05;
  script.startPitch_deg = -5.0;
  // The pivot, with the pitch sweeping between -35 and +25 degrees (a new band
  // of the panorama on every turn) so the graph keeps growing.
  for (double t = 0; t < seconds; t += 3.0) {
    MotionSegment m;
    m.kind = MotionSegment::Kind::Rotate;
    m.yawRate_deg_s = 30.0;
    const int leg = static_cast<int>(t / 3.0) % 4;
    m.pitchRate_deg_s = leg < 2 ? 5.0 : -5.0;
    if (static_cast<int>(t / 12.0) % 2 == 1) m.pitchRate_deg_s = -m.pitchRate_deg_s;
    m.duration_s = std::min(3.0, seconds - t);
    script.motion.push_back(m);
  }
  script.targets.push_back({TargetSelection::Kind::Bearing, 5.0, -5.0, -1, 0.5, 0});
  const int prior = o.integer("prior-nodes", 0, 0, 10000000);
  script.params.push_back({"priorNodes", std::to_string(prior), 0});
  script.params.push_back({"routeAlgorithm", o.text("route", "dijkstra"), 0});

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
      << ", \"frames\": " << s.frames << ", \"threads\": 1, \"prior_nodes\": " << prior
      << ", \"nodes\": " << s.nodes << ", \"arcs\": " << s.arcs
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

int runRouteBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench route", args, {"nodes", "queries", "neighbours", "seed"});
  const int nodes = o.integer("nodes", 4000, 10, 20000000);
  const int queries = o.integer("queries", 200, 1, 1000000);
  const int k = o.integer("neighbours", 12, 1, 100);
  const auto seed = static_cast<std::uint64_t>(o.integer("seed", 1, 0, 1 << 30));

  // Nodes spread evenly over the band of elevations +-40 degrees, each joined
  // (both ways) to its k nearest: about 2k arcs per node, as insertion makes.
  const auto t0 = std::chrono::steady_clock::now();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> az(-features::kPi, features::kPi);
  const double band = std::sin(features::degToRad(40.0));
  std::uniform_real_distribution<double> sinEl(-band, band);
  graph::ViewGraph g;
  const double area_deg2 = 360.0 * 80.0;
  const double spacing_deg = std::sqrt(area_deg2 / nodes);
  graph::BearingIndex index(std::max(0.05, spacing_deg));
  std::vector<features::Bearing> b(nodes);
  for (int i = 0; i < nodes; ++i) b[i] = {az(rng), std::asin(sinEl(rng))};
  // Ids in the order a camera sweeping the band would create them (strips of
  // elevation, azimuth back and forth), as in a real graph, where consecutive
  // ids are neighbours in space.
  const double strip = std::max(1.0, 8.0 * spacing_deg);
  std::sort(b.begin(), b.end(), [&](const features::Bearing& p, const features::Bearing& q) {
    const int sp = static_cast<int>((features::radToDeg(p.elevation_rad) + 90.0) / strip);
    const int sq = static_cast<int>((features::radToDeg(q.elevation_rad) + 90.0) / strip);
    if (sp != sq) return sp < sq;
    return (sp % 2 == 0) ? p.azimuth_rad < q.azimuth_rad : p.azimuth_rad > q.azimuth_rad;
  });
  for (int i = 0; i < nodes; ++i) {
    g.addNode(graph::Descriptor{}, 1, b[i], 0, 0);
    index.place(i, b[i]);
  }
  std::vector<int> near;
  std::vector<std::pair<double, int>> ranked;
  for (int i = 0; i < nodes; ++i) {
    double radius = 2.5 * spacing_deg;
    for (;; radius *= 2) {
      near.clear();
      index.query(b[i], radius, near);
      ranked.clear();
      for (const int j : near) {
        const double d = graph::bearingDistance_deg(b[i], b[j]);
        if (j != i && d <= radius) ranked.emplace_back(d, j);
      }
      if (static_cast<int>(ranked.size()) >= k || radius > 360) break;
    }
    const int take = std::min<int>(k, static_cast<int>(ranked.size()));
    std::partial_sort(ranked.begin(), ranked.begin() + take, ranked.end());
    for (int n = 0; n < take; ++n) {
      g.connect(g.nodeFromId(i), g.nodeFromId(ranked[n].second),
                graph::rotationBetween(b[i], b[ranked[n].second]));
    }
  }
  const double build_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const auto t1 = std::chrono::steady_clock::now();
  const graph::RouteSnapshot snapshot(g);
  const double snapshot_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  graph::RoutePlanner planner;
  std::uniform_int_distribution<int> pick(0, nodes - 1);
  std::vector<double> dijkstraMs, aStarMs, snapshotMs, dijkstraSettled, aStarSettled;
  int mismatches = 0, unreachable = 0;
  for (int q = 0; q < queries; ++q) {
    const std::vector<graph::RouteSource> from = {{g.nodeFromId(pick(rng)), {0.5, 0.2}}};
    const graph::Node to = g.nodeFromId(pick(rng));
    auto timed = [&](graph::RouteAlgorithm a, std::vector<double>& ms) {
      const auto t = std::chrono::steady_clock::now();
      graph::Route r = planner.find(g, from, to, a);
      ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count());
      return r;
    };
    const graph::Route d = timed(graph::RouteAlgorithm::Dijkstra, dijkstraMs);
    const graph::Route a = timed(graph::RouteAlgorithm::AStar, aStarMs);
    const auto ts = std::chrono::steady_clock::now();
    const graph::Route s = planner.find(snapshot, from, g.id(to));
    snapshotMs.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - ts).count());
    if (s.reachable != d.reachable || std::abs(s.length_deg - d.length_deg) > 1e-6) ++mismatches;
    dijkstraSettled.push_back(d.settled);
    aStarSettled.push_back(a.settled);
    if (!d.reachable) ++unreachable;
    if (d.reachable != a.reachable || std::abs(d.length_deg - a.length_deg) > 1e-6) ++mismatches;
  }
  std::ostringstream out;
  out.precision(4);
  out << "{\"nodes\": " << nodes << ", \"arcs\": " << g.arcCount()
      << ", \"arcs_per_node\": " << static_cast<double>(g.arcCount()) / nodes
      << ", \"queries\": " << queries << ", \"build_s\": " << build_s
      << ", \"heuristic_scale\": " << g.heuristicScale() << ", \"unreachable\": " << unreachable
      << ", \"astar_disagrees_with_dijkstra\": " << mismatches
      << ", \"dijkstra\": {\"ms_median\": " << median(dijkstraMs)
      << ", \"ms_p90\": " << percentile(dijkstraMs, 0.9)
      << ", \"settled_median\": " << median(dijkstraSettled) << "}"
      << ", \"astar\": {\"ms_median\": " << median(aStarMs)
      << ", \"ms_p90\": " << percentile(aStarMs, 0.9)
      << ", \"settled_median\": " << median(aStarSettled) << "}"
      << ", \"astar_on_snapshot\": {\"snapshot_build_ms\": " << snapshot_ms
      << ", \"ms_median\": " << median(snapshotMs)
      << ", \"ms_p90\": " << percentile(snapshotMs, 0.9) << "}}";
  std::cout << out.str() << std::endl;
  return mismatches == 0 ? 0 : 1;
}

}  // namespace microsnap::app
