// Bidirectional A*: on many small random graphs, seeded, it finds a route
// exactly when LEMON's Dijkstra does, of the same length, and a real one
// (its arcs exist, its length is its offset plus its arcs).  Directed graphs
// with lengths that differ both ways exercise the backward search's in-arcs;
// view graphs exercise RoutePlanner on the live graph and on a snapshot.
// A* with landmarks (ALT) is checked the same way.
#include <gtest/gtest.h>
#include <lemon/dijkstra.h>
#include <lemon/list_graph.h>
#include <lemon/static_graph.h>

#include <random>

#include "graph/astar.h"
#include "graph/route.h"

namespace microsnap::graph {
namespace {

bool sameLength(double a, double b) {
  return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b));
}

// A directed graph with bearings, arc lengths, arc rotations and the scale
// that keeps the bearing heuristic consistent on it.
struct DirectedGraph {
  lemon::ListDigraph g;
  lemon::ListDigraph::ArcMap<double> length{g};
  lemon::ListDigraph::ArcMap<Rotation2> rotation{g};
  lemon::ListDigraph::NodeMap<BearingDeg> bearing{g};
  double scale = 1.0;
};

struct Shape {
  int nodes;
  int arcs;
  double zeroShare;    // nodes with a twin joined by arcs of length 0
  double bearingSpan;  // bearings within +-span degrees: a small span makes
                       // arcs long against bearings, a large one makes the
                       // scale small (arcs that disagree with bearings)
  bool fromBearings;   // lengths from the bearings (times 1..1.5), else random
};

void randomDirectedGraph(DirectedGraph& d, const Shape& s, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> az(-s.bearingSpan, s.bearingSpan);
  std::uniform_real_distribution<double> el(-std::min(80.0, s.bearingSpan),
                                            std::min(80.0, s.bearingSpan));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> node(0, s.nodes - 1);
  for (int i = 0; i < s.nodes; ++i) {
    const lemon::ListDigraph::Node n = d.g.addNode();
    d.bearing[n] = {az(rng), el(rng)};
  }
  for (int k = 0; k < s.arcs && s.nodes > 1; ++k) {
    const int u = node(rng), v = node(rng);
    if (u == v) continue;
    const auto a = d.g.addArc(d.g.nodeFromId(u), d.g.nodeFromId(v));
    const double between =
        bearingDistance_deg(d.bearing[d.g.nodeFromId(u)], d.bearing[d.g.nodeFromId(v)]);
    const double len = s.fromBearings ? between * (1.0 + 0.5 * unit(rng)) : 30.0 * unit(rng);
    d.length[a] = len;
    d.rotation[a] = {len, 0.0};
    if (between > 1e-9) d.scale = std::min(d.scale, len / between);
  }
  // Arcs of length 0 between twins, nodes at one bearing (as duplicates of one
  // point are), one way or both: they leave the heuristic scale as it is.
  for (int i = 1; i < s.nodes; ++i) {
    if (unit(rng) >= s.zeroShare) continue;
    const lemon::ListDigraph::Node twin = d.g.nodeFromId(i), of = d.g.nodeFromId(i - 1);
    d.bearing[twin] = d.bearing[of];
    for (lemon::ListDigraph::InArcIt a(d.g, twin); a != lemon::INVALID; ++a) {
      // Arcs already there keep the scale consistent with the moved bearing.
      const double between = bearingDistance_deg(d.bearing[d.g.source(a)], d.bearing[twin]);
      if (between > 1e-9) d.scale = std::min(d.scale, d.length[a] / between);
    }
    for (lemon::ListDigraph::OutArcIt a(d.g, twin); a != lemon::INVALID; ++a) {
      const double between = bearingDistance_deg(d.bearing[twin], d.bearing[d.g.target(a)]);
      if (between > 1e-9) d.scale = std::min(d.scale, d.length[a] / between);
    }
    const int ways = std::uniform_int_distribution<int>(0, 2)(rng);
    if (ways != 1) {
      const auto a = d.g.addArc(of, twin);
      d.length[a] = 0.0;
      d.rotation[a] = {};
    }
    if (ways != 0) {
      const auto a = d.g.addArc(twin, of);
      d.length[a] = 0.0;
      d.rotation[a] = {};
    }
  }
}

// Sources: a few random nodes with random offsets (a node listed twice keeps
// its smaller offset, as RoutePlanner does).
SourceOffsets randomSources(int nodes, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> node(0, nodes - 1), count(1, 4);
  std::uniform_real_distribution<double> offset(0.0, 20.0);
  SourceOffsets sources;
  for (int n = count(rng); n > 0; --n) {
    const Rotation2 o{offset(rng), offset(rng) * 0.5};
    const auto [it, fresh] = sources.emplace(node(rng), o);
    if (!fresh && o.length_deg() < it->second.length_deg()) it->second = o;
  }
  return sources;
}

// Dijkstra's length from the sources (each at its offset) to the target, or -1.
double dijkstraLength(const DirectedGraph& d, const SourceOffsets& sources, int target) {
  lemon::Dijkstra<lemon::ListDigraph, lemon::ListDigraph::ArcMap<double>> search(d.g, d.length);
  search.init();
  for (const auto& [id, offset] : sources)
    search.addSource(d.g.nodeFromId(id), offset.length_deg());
  search.start(d.g.nodeFromId(target));
  return search.reached(d.g.nodeFromId(target)) ? search.dist(d.g.nodeFromId(target)) : -1.0;
}

// The route is a route: from a source, along arcs that exist, to the target,
// its length the source's offset plus its arcs' (the shortest such arc
// between two nodes).
template <typename GR, typename LEN>
void expectARealRoute(const GR& g, const LEN& length, const SourceOffsets& sources, int target,
                      const Route& r) {
  ASSERT_FALSE(r.path.empty());
  ASSERT_TRUE(sources.contains(r.path.front()));
  EXPECT_EQ(r.path.back(), target);
  double sum = sources.at(r.path.front()).length_deg();
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) {
    double shortest = std::numeric_limits<double>::infinity();
    for (typename GR::OutArcIt a(g, g.nodeFromId(r.path[i])); a != lemon::INVALID; ++a) {
      if (g.id(g.target(a)) == r.path[i + 1]) shortest = std::min(shortest, length[a]);
    }
    ASSERT_LT(shortest, std::numeric_limits<double>::infinity()) << "no arc " << r.path[i];
    sum += shortest;
  }
  EXPECT_TRUE(sameLength(sum, r.length_deg)) << sum << " " << r.length_deg;
}

// Runs every case of a shape: `graphs` graphs, each with `queries` queries
// (random sources and targets, and the target among the sources now and then).
void expectExactOn(const Shape& s, int graphs, int queries, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  BiSearchState state;
  int reachable = 0, unreachable = 0, targetInView = 0;
  double scaleMin = 1.0, scaleMax = 0.0;
  for (int gi = 0; gi < graphs; ++gi) {
    DirectedGraph d;
    randomDirectedGraph(d, s, rng);
    scaleMin = std::min(scaleMin, d.scale);
    scaleMax = std::max(scaleMax, d.scale);
    // The same graph as a StaticDigraph with the same node ids (arcs grouped
    // by source, so numbered otherwise).
    std::vector<std::pair<int, int>> arcList;
    std::vector<lemon::ListDigraph::Arc> arcOf;
    for (int u = 0; u < s.nodes; ++u) {
      for (lemon::ListDigraph::OutArcIt a(d.g, d.g.nodeFromId(u)); a != lemon::INVALID; ++a) {
        arcList.emplace_back(u, d.g.id(d.g.target(a)));
        arcOf.push_back(a);
      }
    }
    lemon::StaticDigraph copy;
    copy.build(s.nodes, arcList.begin(), arcList.end());
    lemon::StaticDigraph::ArcMap<double> copyLength(copy);
    lemon::StaticDigraph::ArcMap<Rotation2> copyRotation(copy);
    lemon::StaticDigraph::NodeMap<BearingDeg> copyBearing(copy);
    for (std::size_t k = 0; k < arcOf.size(); ++k) {
      copyLength[copy.arc(static_cast<int>(k))] = d.length[arcOf[k]];
      copyRotation[copy.arc(static_cast<int>(k))] = d.rotation[arcOf[k]];
    }
    for (int u = 0; u < s.nodes; ++u) copyBearing[copy.node(u)] = d.bearing[d.g.nodeFromId(u)];
    const RouteMaps maps(d.g, d.length, d.rotation, d.bearing, d.scale);
    const RouteMaps copyMaps(copy, copyLength, copyRotation, copyBearing, d.scale);
    std::uniform_int_distribution<int> node(0, s.nodes - 1);
    for (int q = 0; q < queries; ++q) {
      const SourceOffsets sources = randomSources(s.nodes, rng);
      const int target = q % 5 == 0 ? sources.begin()->first : node(rng);
      const double expected = dijkstraLength(d, sources, target);
      const Route r = bidirectionalAStar(maps, sources, d.g.nodeFromId(target), state);
      ASSERT_EQ(r.reachable, expected >= 0) << "graph " << gi << " query " << q;
      // The copy keeps the node ids.
      const SourceOffsets& copySources = sources;
      const int copyTarget = target;
      const Route c = bidirectionalAStar(copyMaps, copySources, copy.nodeFromId(copyTarget), state);
      ASSERT_EQ(c.reachable, expected >= 0) << "copy, graph " << gi << " query " << q;
      if (expected < 0) {
        ++unreachable;
        continue;
      }
      ++reachable;
      targetInView += sources.contains(target);
      ASSERT_TRUE(sameLength(r.length_deg, expected))
          << "graph " << gi << " query " << q << ": " << r.length_deg << " against " << expected;
      ASSERT_TRUE(sameLength(c.length_deg, expected)) << "copy, graph " << gi << " query " << q;
      expectARealRoute(d.g, d.length, sources, target, r);
      expectARealRoute(copy, copyLength, copySources, copyTarget, c);
      EXPECT_NEAR(r.net.dyaw_deg,
                  r.length_deg - sources.at(r.path.front()).length_deg() +
                      sources.at(r.path.front()).dyaw_deg,
                  1e-9);
    }
  }
  std::printf(
      "[ figure   ] %d nodes, %d arcs, bearings +-%.0f deg, heuristic scale %.3g..%.3g: %d "
      "routes, %d unreachable, %d with the target in view\n",
      s.nodes, s.arcs, s.bearingSpan, scaleMin, scaleMax, reachable, unreachable, targetInView);
  EXPECT_GT(reachable, 0);
}

TEST(BidirectionalRoute, AgreesWithDijkstraOnRandomDirectedGraphs) {
  // Lengths from bearings (scale near 1), lengths different both ways.
  expectExactOn({30, 90, 0.0, 60.0, true}, 150, 20, 1);
  // Sparse: many targets unreachable, and one-way arcs.
  expectExactOn({30, 35, 0.0, 60.0, true}, 150, 20, 2);
  // Nodes with twins at the same bearing, joined by arcs of length 0.
  expectExactOn({25, 80, 0.3, 60.0, true}, 150, 20, 3);
  // Random lengths that disagree with the bearings: the scale is small.
  expectExactOn({25, 80, 0.0, 170.0, false}, 150, 20, 4);
  // Random lengths over close bearings: the scale is large, the heuristic strong.
  expectExactOn({25, 80, 0.0, 2.0, false}, 150, 20, 5);
  // Dense and larger, with twins.
  expectExactOn({120, 900, 0.1, 90.0, true}, 30, 30, 6);
}

TEST(BidirectionalRoute, OneNodeAndTwoNodes) {
  DirectedGraph d;
  const auto a = d.g.addNode();
  d.bearing[a] = {10, 0};
  BiSearchState state;
  const RouteMaps maps(d.g, d.length, d.rotation, d.bearing, d.scale);
  const Route alone = bidirectionalAStar(maps, {{0, Rotation2{3, 4}}}, a, state);
  ASSERT_TRUE(alone.reachable);
  EXPECT_EQ(alone.path, std::vector<int>{0});
  EXPECT_EQ(alone.length_deg, 5.0);
  EXPECT_EQ(alone.net.dyaw_deg, 3.0);
  // A second node with no arcs: not joined.
  const auto b = d.g.addNode();
  d.bearing[b] = {20, 0};
  const RouteMaps maps2(d.g, d.length, d.rotation, d.bearing, d.scale);
  EXPECT_FALSE(bidirectionalAStar(maps2, {{0, Rotation2{}}}, b, state).reachable);
  // One arc, one way: b is reached from a, a not from b.
  const auto arc = d.g.addArc(a, b);
  d.length[arc] = 10.0;
  d.rotation[arc] = {10.0, 0.0};
  const Route ab = bidirectionalAStar(maps2, {{0, Rotation2{1, 0}}}, b, state);
  ASSERT_TRUE(ab.reachable);
  EXPECT_EQ(ab.path, (std::vector<int>{0, 1}));
  EXPECT_EQ(ab.length_deg, 11.0);
  EXPECT_EQ(ab.net.dyaw_deg, 11.0);
  EXPECT_FALSE(bidirectionalAStar(maps2, {{1, Rotation2{}}}, a, state).reachable);
}

TEST(BidirectionalRoute, TheTargetInViewOrABetterWayRound) {
  // A ring: the target 0 is in view, 30 degrees off axis, but node 1 is in
  // view 1 degree off axis and one 10-degree arc away.
  ViewGraph g;
  for (int i = 0; i < 36; ++i) {
    g.addNode(Descriptor{}, 1, {features::degToRad(i * 10.0), 0.0}, i, i);
  }
  for (int i = 0; i < 36; ++i) g.connect(g.nodeFromId(i), g.nodeFromId((i + 1) % 36), {10, 0});
  RoutePlanner planner;
  const RouteSnapshot snapshot(g);
  const std::vector<RouteSource> view = {{g.nodeFromId(0), {30, 0}}, {g.nodeFromId(1), {1, 0}}};
  for (const bool onSnapshot : {false, true}) {
    const Route r = onSnapshot
                        ? planner.find(snapshot, view, 0, RouteAlgorithm::Bidirectional)
                        : planner.find(g, view, g.nodeFromId(0), RouteAlgorithm::Bidirectional);
    ASSERT_TRUE(r.reachable);
    EXPECT_EQ(r.path, (std::vector<int>{1, 0}));
    EXPECT_NEAR(r.length_deg, 11.0, 1e-12);
    EXPECT_NEAR(r.net.dyaw_deg, -9.0, 1e-12);  // 1 degree right of axis, then 10 left
    // Only the target in view: the route is its offset.
    const Route here = onSnapshot ? planner.find(snapshot, {{g.nodeFromId(5), {2, 0}}}, 5,
                                                 RouteAlgorithm::Bidirectional)
                                  : planner.find(g, {{g.nodeFromId(5), {2, 0}}}, g.nodeFromId(5),
                                                 RouteAlgorithm::Bidirectional);
    ASSERT_TRUE(here.reachable);
    EXPECT_EQ(here.path, std::vector<int>{5});
    EXPECT_EQ(here.length_deg, 2.0);
  }
}

// View graphs (arcs both ways) as the pipeline's, with noise on the arcs:
// bidirectional on the graph and on the snapshot against Dijkstra, from sets
// of visible nodes with different offsets.
void randomViewGraph(ViewGraph& g, int nodes, int k, double noise_deg, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> az(-180, 180), el(-40, 40);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<features::Bearing> b;
  for (int i = 0; i < nodes; ++i) {
    b.push_back({features::degToRad(az(rng)), features::degToRad(el(rng))});
    g.addNode(Descriptor{}, 1, b.back(), 0, 0);
  }
  for (int i = 0; i < nodes; ++i) {
    std::vector<std::pair<double, int>> near;
    for (int j = 0; j < nodes; ++j) {
      if (j != i) near.emplace_back(bearingDistance_deg(b[i], b[j]), j);
    }
    std::partial_sort(near.begin(), near.begin() + k, near.end());
    for (int n = 0; n < k; ++n) {
      Rotation2 r = rotationBetween(b[i], b[near[n].second]);
      r = {r.dyaw_deg + noise_deg * noise(rng), r.dpitch_deg};
      g.connect(g.nodeFromId(i), g.nodeFromId(near[n].second), r);
    }
  }
}

// The offset RoutePlanner starts a route at a node with: the smallest listed.
Rotation2 offsetRotation(const std::vector<RouteSource>& from, int id) {
  Rotation2 best{1e300, 0};
  for (const RouteSource& f : from) {
    if (Digraph::id(f.node) == id && f.offset.length_deg() < best.length_deg()) best = f.offset;
  }
  return best;
}
double offsetOf(const std::vector<RouteSource>& from, int id) {
  return offsetRotation(from, id).length_deg();
}
double sumLengths(const ViewGraph& g, const std::vector<int>& path) {
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    sum += g.lengthMap()[*g.findArc(g.nodeFromId(path[i]), g.nodeFromId(path[i + 1]))];
  }
  return sum;
}

TEST(BidirectionalRoute, AgreesWithDijkstraOnViewGraphs) {
  std::mt19937_64 rng(17);
  RoutePlanner planner;
  long dijkstraWork = 0, bidirectionalWork = 0;
  for (const double noise : {0.0, 0.5, 5.0}) {
    for (const int k : {2, 4, 8}) {
      ViewGraph g;
      randomViewGraph(g, 400, k, noise, rng);
      const RouteSnapshot snapshot(g);
      std::uniform_int_distribution<int> pick(0, g.nodeCount() - 1), count(1, 6);
      std::uniform_real_distribution<double> offset(-20, 20);
      for (int q = 0; q < 60; ++q) {
        std::vector<RouteSource> from;
        for (int n = count(rng); n > 0; --n)
          from.push_back({g.nodeFromId(pick(rng)), {offset(rng), offset(rng)}});
        const int target = q % 7 == 0 ? g.id(from.back().node) : pick(rng);
        const Route d = planner.find(g, from, g.nodeFromId(target), RouteAlgorithm::Dijkstra);
        const Route b = planner.find(g, from, g.nodeFromId(target), RouteAlgorithm::Bidirectional);
        const Route s = planner.find(snapshot, from, target, RouteAlgorithm::Bidirectional);
        ASSERT_EQ(b.reachable, d.reachable) << "noise " << noise << " k " << k << " query " << q;
        ASSERT_EQ(s.reachable, d.reachable);
        EXPECT_EQ(b.why, d.why);
        if (!d.reachable) continue;
        ASSERT_TRUE(sameLength(b.length_deg, d.length_deg))
            << "noise " << noise << " k " << k << " query " << q << ": " << b.length_deg
            << " against " << d.length_deg;
        ASSERT_TRUE(sameLength(s.length_deg, d.length_deg));
        // The snapshot keeps the ids: the very same route.
        EXPECT_EQ(s.path, b.path);
        EXPECT_EQ(s.settled, b.settled);
        const Rotation2 arcs = sumRotations(g, b.path);
        Rotation2 first;
        for (const RouteSource& f : from) {
          if (g.id(f.node) == b.path.front() &&
              (first.length_deg() == 0 || f.offset.length_deg() < first.length_deg())) {
            first = f.offset;
          }
        }
        EXPECT_NEAR(b.net.dyaw_deg, arcs.dyaw_deg + first.dyaw_deg, 1e-9);
        EXPECT_NEAR(b.net.dpitch_deg, arcs.dpitch_deg + first.dpitch_deg, 1e-9);
        dijkstraWork += d.settled;
        bidirectionalWork += b.settled;
      }
    }
  }
  std::printf("[ figure   ] view graphs: bidirectional settles %.0f%% of Dijkstra's nodes\n",
              100.0 * static_cast<double>(bidirectionalWork) / static_cast<double>(dijkstraWork));
  EXPECT_LT(bidirectionalWork, dijkstraWork);
}

// A* on a snapshot with landmarks against Dijkstra: exact where the bearings
// bound nothing (noisy arcs, scale near 0) and on graphs in several parts;
// and on snapshots pruned of arcs that are on no shortest route (bidirectional
// too), where the lengths stay.
TEST(LandmarkRoute, AgreesWithDijkstraAndSettlesLess) {
  std::mt19937_64 rng(23);
  RoutePlanner planner;
  long dijkstraWork = 0, landmarkWork = 0;
  for (const double noise : {0.0, 5.0}) {
    for (const int k : {2, 6}) {
      ViewGraph g;
      randomViewGraph(g, 400, k, noise, rng);
      // A few merged nodes: no arcs, never chosen as landmarks.
      for (int id = 0; id + 1 < 12; id += 4) g.merge(g.nodeFromId(id), g.nodeFromId(id + 1));
      for (const int marks : {1, 4, 16}) {
        // Pruned: without the arcs longer than two others between their ends.
        const bool prune = marks != 4;
        const RouteSnapshot snapshot(g, marks, prune);
        if (prune) {
          EXPECT_LE(snapshot.arcCount(), g.arcCount());
        } else {
          EXPECT_EQ(snapshot.arcCount(), g.arcCount());
        }
        ASSERT_NE(snapshot.landmarks(), nullptr);
        EXPECT_LE(snapshot.landmarks()->count(), marks);
        for (const int l : snapshot.landmarks()->nodes()) EXPECT_FALSE(g.merged(g.nodeFromId(l)));
        std::uniform_int_distribution<int> pick(0, g.nodeCount() - 1), count(1, 6);
        std::uniform_real_distribution<double> offset(-20, 20);
        for (int q = 0; q < 60; ++q) {
          std::vector<RouteSource> from;
          for (int n = count(rng); n > 0; --n) {
            from.push_back({g.nodeFromId(pick(rng)), {offset(rng), offset(rng)}});
          }
          const int target = q % 7 == 0 ? g.id(from.back().node) : pick(rng);
          const Route d = planner.find(g, from, g.nodeFromId(target), RouteAlgorithm::Dijkstra);
          const Route a = planner.find(snapshot, from, target, RouteAlgorithm::AStar);
          const Route b = planner.find(snapshot, from, target, RouteAlgorithm::Bidirectional);
          ASSERT_EQ(b.reachable, d.reachable);
          if (d.reachable) {
            ASSERT_TRUE(sameLength(b.length_deg, d.length_deg));
          }
          ASSERT_EQ(a.reachable, d.reachable)
              << "noise " << noise << " k " << k << " landmarks " << marks << " query " << q;
          if (!d.reachable) continue;
          ASSERT_TRUE(sameLength(a.length_deg, d.length_deg))
              << "noise " << noise << " k " << k << " landmarks " << marks << " query " << q << ": "
              << a.length_deg << " against " << d.length_deg;
          const Rotation2 arcs = sumRotations(g, a.path);
          EXPECT_NEAR(a.length_deg, sumLengths(g, a.path) + offsetOf(from, a.path.front()), 1e-9);
          EXPECT_NEAR(a.net.dyaw_deg, arcs.dyaw_deg + offsetRotation(from, a.path.front()).dyaw_deg,
                      1e-9);
          if (marks == 16) {
            dijkstraWork += d.settled;
            landmarkWork += a.settled;
          }
        }
      }
    }
  }
  std::printf("[ figure   ] view graphs: A* with 16 landmarks settles %.0f%% of Dijkstra's nodes\n",
              100.0 * static_cast<double>(landmarkWork) / static_cast<double>(dijkstraWork));
  EXPECT_LT(landmarkWork, dijkstraWork / 2);
}

TEST(LandmarkRoute, OnADirectedGraphAndWithoutArcs) {
  // One-way arcs with lengths that differ both ways: both landmark terms.
  std::mt19937_64 rng(29);
  for (int gi = 0; gi < 60; ++gi) {
    DirectedGraph d;
    randomDirectedGraph(d, {30, 70, 0.2, 60.0, false}, rng);
    std::vector<double> from, to;
    // Landmark rows by hand: every node a landmark, so the bound is exact.
    const int n = 30;
    std::vector<double> rows(static_cast<std::size_t>(n) * 2 * n);
    for (int l = 0; l < n; ++l) {
      distancesOf(d.g, d.length, l, false, from);
      distancesOf(d.g, d.length, l, true, to);
      for (int v = 0; v < n; ++v) {
        rows[static_cast<std::size_t>(v) * 2 * n + 2 * l] = from[v];
        rows[static_cast<std::size_t>(v) * 2 * n + 2 * l + 1] = to[v];
      }
    }
    const Landmarks marks(n, rows);
    const RouteMaps maps(d.g, d.length, d.rotation, d.bearing, d.scale, &marks);
    SearchState state;
    for (int q = 0; q < 20; ++q) {
      const SourceOffsets sources = randomSources(n, rng);
      const int target = std::uniform_int_distribution<int>(0, n - 1)(rng);
      const double expected = dijkstraLength(d, sources, target);
      const Route r = aStar(maps, sources, d.g.nodeFromId(target), state);
      ASSERT_EQ(r.reachable, expected >= 0) << "graph " << gi << " query " << q;
      if (expected >= 0) {
        ASSERT_TRUE(sameLength(r.length_deg, expected)) << "graph " << gi << " query " << q;
        expectARealRoute(d.g, d.length, sources, target, r);
      }
    }
  }
  // A graph without arcs has no landmarks.
  ViewGraph g;
  g.addNode(Descriptor{}, 1, {0, 0}, 0, 0);
  EXPECT_EQ(RouteSnapshot(g, 4).landmarks(), nullptr);
}

TEST(BidirectionalRoute, NothingInViewAndNoTarget) {
  ViewGraph g;
  const Node a = g.addNode(Descriptor{}, 1, {0, 0}, 0, 0);
  RoutePlanner planner;
  EXPECT_EQ(planner.find(g, {}, a, RouteAlgorithm::Bidirectional).why,
            Route::Unreachable::NothingInView);
  EXPECT_EQ(planner.find(g, {{a, {}}}, lemon::INVALID, RouteAlgorithm::Bidirectional).why,
            Route::Unreachable::NoTarget);
  const RouteSnapshot snapshot(g);
  EXPECT_EQ(planner.find(snapshot, {{a, {}}}, 1, RouteAlgorithm::Bidirectional).why,
            Route::Unreachable::NoTarget);
  const Route here = planner.find(snapshot, {{a, {}}}, 0, RouteAlgorithm::Bidirectional);
  ASSERT_TRUE(here.reachable);
  EXPECT_EQ(here.length_deg, 0.0);
}

}  // namespace
}  // namespace microsnap::graph
