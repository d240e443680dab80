// microsnap bench route: the route search on a large graph, synthetic or a
// saved map's, measured, as JSON.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <random>
#include <sstream>

#include "app/cli/commands.h"
#include "app/map_file/map_file.h"
#include "app/report/json.h"
#include "app/report/statistics.h"
#include "graph/bearing_index.h"
#include "graph/route.h"

namespace microsnap::app {

namespace {

// Nodes spread evenly over the band of elevations +-40 degrees, each joined
// (both ways) to its k nearest: about 2k arcs per node, as insertion makes.
void buildSyntheticGraph(graph::ViewGraph& g, int nodes, int k, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> az(-features::kPi, features::kPi);
  const double band = std::sin(features::degToRad(40.0));
  std::uniform_real_distribution<double> sinEl(-band, band);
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
}

// One search's times and work over the queries.
struct RouteTiming {
  const char* name;
  std::vector<double> ms, settled;
};

}  // namespace

int runRouteBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench route", args,
                  {"nodes", "queries", "neighbours", "seed", "map", "landmarks", "prune"});
  const int queries = o.integer("queries", 200, 1, 1000000);
  const auto seed = static_cast<std::uint64_t>(o.integer("seed", 1, 0, 1 << 30));
  std::mt19937_64 rng(seed);
  graph::ViewGraph g;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string mapPath = o.text("map", "");
  if (o.has("map")) {
    if (o.has("nodes") || o.has("neighbours")) {
      throw UsageError(
          "microsnap bench route: --map takes the map's graph; --nodes and "
          "--neighbours are for synthetic graphs");
    }
    try {
      loadMap(mapPath, g);
    } catch (const MapError& e) {
      std::cerr << "error: microsnap bench route: --map: " << e.what() << "\n";
      return 2;
    }
  } else {
    buildSyntheticGraph(g, o.integer("nodes", 4000, 10, 20000000),
                        o.integer("neighbours", 12, 1, 100), rng);
  }
  const double build_s = msSince(t0) / 1000.0;
  // Queries between live nodes: a merged node has no arcs and stands for another.
  std::vector<int> live;
  for (int id = 0; id < g.nodeCount(); ++id) {
    if (!g.merged(g.nodeFromId(id))) live.push_back(id);
  }
  if (live.empty()) {
    std::cerr << "error: microsnap bench route: the graph has no nodes\n";
    return 2;
  }

  const auto t1 = std::chrono::steady_clock::now();
  const graph::RouteSnapshot snapshot(g);
  const double snapshot_ms = msSince(t1);
  // Landmarks: 16 by default on a map, none on a synthetic graph (where the
  // bearings bound well already, and 1M nodes would take 32 searches of all).
  const int landmarks = o.integer("landmarks", o.has("map") ? 16 : 0, 0, 64);
  const auto t2 = std::chrono::steady_clock::now();
  const graph::ViewGraph none;
  // ... on a copy without the arcs that are on no shortest route (--prune 1,
  // the default with --map).
  const bool prune = o.integer("prune", o.has("map") ? 1 : 0, 0, 1) == 1;
  const graph::RouteSnapshot withLandmarks(landmarks > 0 ? g : none, landmarks, prune);
  const double landmarks_ms = msSince(t2);
  graph::RoutePlanner planner;
  std::uniform_int_distribution<std::size_t> pick(0, live.size() - 1);
  using A = graph::RouteAlgorithm;
  RouteTiming dijkstra{"dijkstra", {}, {}}, aStar{"astar", {}, {}},
      bidirectional{"bidirectional", {}, {}}, aStarSnapshot{"astar_on_snapshot", {}, {}},
      bidirectionalSnapshot{"bidirectional_on_snapshot", {}, {}},
      aStarLandmarks{"astar_landmarks_on_snapshot", {}, {}};
  int mismatches = 0, unreachable = 0;
  for (int q = 0; q < queries; ++q) {
    const std::vector<graph::RouteSource> from = {{g.nodeFromId(live[pick(rng)]), {0.5, 0.2}}};
    const int to = live[pick(rng)];
    auto timed = [&](A a, const graph::RouteSnapshot* on, RouteTiming& t) {
      const auto start = std::chrono::steady_clock::now();
      const graph::Route r = on != nullptr ? planner.find(*on, from, to, a)
                                           : planner.find(g, from, g.nodeFromId(to), a);
      t.ms.push_back(msSince(start));
      t.settled.push_back(r.settled);
      return r;
    };
    const graph::Route d = timed(A::Dijkstra, nullptr, dijkstra);
    // Each search warms the caches for the next on the same graph, so the two
    // on each graph take turns going first.
    std::vector<graph::Route> others;
    if (q % 2 == 0) {
      others.push_back(timed(A::AStar, nullptr, aStar));
      others.push_back(timed(A::Bidirectional, nullptr, bidirectional));
      others.push_back(timed(A::AStar, &snapshot, aStarSnapshot));
      others.push_back(timed(A::Bidirectional, &snapshot, bidirectionalSnapshot));
    } else {
      others.push_back(timed(A::Bidirectional, nullptr, bidirectional));
      others.push_back(timed(A::AStar, nullptr, aStar));
      others.push_back(timed(A::Bidirectional, &snapshot, bidirectionalSnapshot));
      others.push_back(timed(A::AStar, &snapshot, aStarSnapshot));
    }
    if (landmarks > 0) others.push_back(timed(A::AStar, &withLandmarks, aStarLandmarks));
    if (!d.reachable) ++unreachable;
    // Exact: the same length as Dijkstra's (ties may take another path).
    for (const graph::Route& r : others) {
      if (r.reachable != d.reachable ||
          std::abs(r.length_deg - d.length_deg) > 1e-9 * std::max(1.0, d.length_deg)) {
        ++mismatches;
      }
    }
  }
  std::ostringstream out;
  out.precision(4);
  out << "{";
  if (o.has("map")) out << "\"map\": " << jsonString(mapPath) << ", ";
  out << "\"nodes\": " << g.nodeCount() << ", \"live_nodes\": " << live.size()
      << ", \"arcs\": " << g.arcCount() << ", \"arcs_per_node\": "
      << static_cast<double>(g.arcCount()) / static_cast<double>(live.size())
      << ", \"queries\": " << queries << ", \"build_s\": " << build_s
      << ", \"heuristic_scale\": " << g.heuristicScale() << ", \"unreachable\": " << unreachable
      << ", \"disagree_with_dijkstra\": " << mismatches
      << ", \"snapshot_build_ms\": " << snapshot_ms << ", \"landmarks\": " << landmarks;
  if (landmarks > 0) {
    out << ", \"snapshot_with_landmarks_build_ms\": " << landmarks_ms
        << ", \"snapshot_with_landmarks_pruned\": " << (prune ? "true" : "false")
        << ", \"snapshot_with_landmarks_arcs\": " << withLandmarks.arcCount();
  }
  for (const RouteTiming* t : {&dijkstra, &aStar, &bidirectional, &aStarSnapshot,
                               &bidirectionalSnapshot, &aStarLandmarks}) {
    if (t->ms.empty()) continue;
    out << ", \"" << t->name << "\": {\"ms_median\": " << median(t->ms)
        << ", \"ms_p90\": " << percentile(t->ms, 0.9)
        << ", \"settled_median\": " << median(t->settled) << "}";
  }
  out << "}";
  std::cout << out.str() << std::endl;
  return mismatches == 0 ? 0 : 1;
}

}  // namespace microsnap::app
