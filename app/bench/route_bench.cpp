// microsnap bench route: the route search on a large graph, measured, as JSON.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <random>
#include <sstream>

#include "app/cli/commands.h"
#include "app/report/statistics.h"
#include "graph/bearing_index.h"
#include "graph/route.h"

namespace microsnap::app {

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
