// Routes: LEMON's Dijkstra and our A* agree, and both find the true shortest path;
// A* on a snapshot gives the very routes of A* on the graph.
#include "graph/route.h"

#include <gtest/gtest.h>

#include <random>

namespace microsnap::graph {
namespace {

features::Bearing deg(double az, double el) {
  return {features::degToRad(az), features::degToRad(el)};
}

// Nodes at random bearings, each joined to its `k` nearest, arc values the
// bearing differences scaled by 1 + N(0, relative) and moved by N(0, noise_deg)
// (either makes the heuristic scale drop below 1).
void randomGraph(ViewGraph& g, int nodes, int k, double noise_deg, double relative,
                 std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> az(-180, 180), el(-40, 40);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<features::Bearing> b;
  for (int i = 0; i < nodes; ++i) {
    b.push_back(deg(az(rng), el(rng)));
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
      const double scale = 1.0 + relative * noise(rng);
      r = {r.dyaw_deg * scale + noise_deg * noise(rng), r.dpitch_deg * scale};
      g.connect(g.nodeFromId(i), g.nodeFromId(near[n].second), r);
    }
  }
}

TEST(Route, FollowsTheShortWayRound) {
  // A ring of 36 nodes 10 degrees apart: from 350 degrees, node 0 is one arc away.
  ViewGraph g;
  for (int i = 0; i < 36; ++i) g.addNode(Descriptor{}, 1, deg(i * 10.0, 0), i, i);
  for (int i = 0; i < 36; ++i) g.connect(g.nodeFromId(i), g.nodeFromId((i + 1) % 36), {10, 0});
  RoutePlanner planner;
  for (const auto algorithm : {RouteAlgorithm::Dijkstra, RouteAlgorithm::AStar}) {
    const Route r = planner.find(g, {{g.nodeFromId(35), {2, 0}}}, g.nodeFromId(0), algorithm);
    ASSERT_TRUE(r.reachable);
    EXPECT_EQ(r.path, (std::vector<int>{35, 0}));
    EXPECT_NEAR(r.length_deg, 12.0, 1e-9);
    EXPECT_NEAR(r.net.dyaw_deg, 12.0, 1e-9);
    const Route back = planner.find(g, {{g.nodeFromId(5), {0, 0}}}, g.nodeFromId(1), algorithm);
    EXPECT_NEAR(back.net.dyaw_deg, -40.0, 1e-9);  // turn left
  }
}

TEST(Route, StartsFromTheBestVisibleNode) {
  ViewGraph g;
  for (int i = 0; i < 10; ++i) g.addNode(Descriptor{}, 1, deg(i * 10.0, 0), i, i);
  for (int i = 0; i + 1 < 10; ++i) g.connect(g.nodeFromId(i), g.nodeFromId(i + 1), {10, 0});
  RoutePlanner planner;
  // Node 2 is 25 degrees off axis, node 4 only 5: from 4 the target 9 is 5 + 50.
  const std::vector<RouteSource> sources = {{g.nodeFromId(2), {-25, 0}}, {g.nodeFromId(4), {5, 0}}};
  for (const auto algorithm : {RouteAlgorithm::Dijkstra, RouteAlgorithm::AStar}) {
    const Route r = planner.find(g, sources, g.nodeFromId(9), algorithm);
    ASSERT_TRUE(r.reachable);
    EXPECT_EQ(r.path.front(), 4);
    EXPECT_NEAR(r.length_deg, 55.0, 1e-9);
    EXPECT_NEAR(r.net.dyaw_deg, 55.0, 1e-9);
  }
}

TEST(Route, UnreachableTargetsSaySo) {
  ViewGraph g;
  const Node a = g.addNode(Descriptor{}, 1, deg(0, 0), 0, 0);
  const Node b = g.addNode(Descriptor{}, 1, deg(10, 0), 0, 0);
  const Node lonely = g.addNode(Descriptor{}, 1, deg(50, 0), 0, 0);
  g.connect(a, b, {10, 0});
  RoutePlanner planner;
  for (const auto algorithm : {RouteAlgorithm::Dijkstra, RouteAlgorithm::AStar}) {
    EXPECT_FALSE(planner.find(g, {{a, {}}}, lonely, algorithm).reachable);
    EXPECT_FALSE(planner.find(g, {}, b, algorithm).reachable);
  }
}

TEST(Route, AStarIsExactAndDoesLessWork) {
  struct Case {
    double noise_deg, relative;
  };
  for (const Case c : {Case{0, 0}, Case{0, 0.02}, Case{1, 0}, Case{5, 0}}) {
    const double noise = c.noise_deg;
    ViewGraph g;
    randomGraph(g, 3000, 7, c.noise_deg, c.relative, 42 + static_cast<int>(noise));
    RoutePlanner planner;
    const RouteSnapshot snapshot(g);
    std::mt19937_64 rng(7);
    std::uniform_int_distribution<int> pick(0, g.nodeCount() - 1);
    long dijkstraWork = 0, aStarWork = 0;
    for (int q = 0; q < 40; ++q) {
      const std::vector<RouteSource> from = {{g.nodeFromId(pick(rng)), {1.0, 0.5}}};
      const Node to = g.nodeFromId(pick(rng));
      const Route d = planner.find(g, from, to, RouteAlgorithm::Dijkstra);
      const Route a = planner.find(g, from, to, RouteAlgorithm::AStar);
      const Route s = planner.find(snapshot, from, g.id(to));
      ASSERT_EQ(d.reachable, a.reachable);
      ASSERT_EQ(d.reachable, s.reachable);
      if (!d.reachable) continue;
      ASSERT_NEAR(a.length_deg, d.length_deg, 1e-9) << "noise " << noise << " query " << q;
      ASSERT_NEAR(s.length_deg, d.length_deg, 1e-9) << "snapshot, noise " << noise;
      EXPECT_EQ(s.path, a.path);
      EXPECT_NEAR(s.net.dyaw_deg, a.net.dyaw_deg, 1e-9);
      const Rotation2 arcs = sumRotations(g, a.path);
      EXPECT_NEAR(a.net.dyaw_deg, arcs.dyaw_deg + 1.0, 1e-9);
      dijkstraWork += d.settled;
      aStarWork += a.settled;
    }
    std::printf(
        "[ figure   ] arc noise %.0f deg + %.0f%%: heuristic scale %.3f, A* settles %.0f%% of "
        "Dijkstra's nodes\n",
        noise, 100 * c.relative, g.heuristicScale(), 100.0 * aStarWork / dijkstraWork);
    EXPECT_LE(aStarWork, dijkstraWork);
    // Arc values that agree with the bearings up to a few percent keep A* far ahead.
    if (c.noise_deg == 0) {
      EXPECT_LT(aStarWork, dijkstraWork / 2);
    }
  }
}

// Nodes 10 degrees apart on a grid, each joined to its four neighbours by the
// exact rotation: many routes of equal length and equal priority, so routes
// agree only where ties are broken the same way.
void gridGraph(ViewGraph& g, int columns, int rows) {
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) g.addNode(Descriptor{}, 1, deg(c * 10.0, r * 10.0), 0, 0);
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      const Node n = g.nodeFromId(r * columns + c);
      if (c + 1 < columns) g.connect(n, g.nodeFromId(r * columns + c + 1), {10, 0});
      if (r + 1 < rows) g.connect(n, g.nodeFromId((r + 1) * columns + c), {0, 10});
    }
  }
}

// From a few sets of visible nodes to every node: the snapshot's route is the
// graph's, bit for bit, work included.
void expectSnapshotRoutesAreTheGraphs(const ViewGraph& g, std::uint64_t seed) {
  const RouteSnapshot snapshot(g);
  ASSERT_EQ(snapshot.nodeCount(), g.nodeCount());
  RoutePlanner planner;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, g.nodeCount() - 1), count(1, 3);
  std::uniform_real_distribution<double> offset(-20, 20);
  int reachable = 0, notJoined = 0;
  for (int set = 0; set < 6; ++set) {
    std::vector<RouteSource> from;
    for (int n = count(rng); n > 0; --n) {
      from.push_back({g.nodeFromId(pick(rng)), {offset(rng), offset(rng)}});
    }
    for (int target = 0; target < g.nodeCount(); ++target) {
      const Route live = planner.find(g, from, g.nodeFromId(target), RouteAlgorithm::AStar);
      const Route copy = planner.find(snapshot, from, target);
      ASSERT_EQ(copy.reachable, live.reachable) << "set " << set << " target " << target;
      EXPECT_EQ(copy.why, live.why);
      EXPECT_EQ(copy.path, live.path) << "set " << set << " target " << target;
      EXPECT_EQ(copy.settled, live.settled);
      EXPECT_EQ(copy.length_deg, live.length_deg);
      EXPECT_EQ(copy.net.dyaw_deg, live.net.dyaw_deg);
      EXPECT_EQ(copy.net.dpitch_deg, live.net.dpitch_deg);
      reachable += live.reachable;
      notJoined += live.why == Route::Unreachable::NotJoined;
    }
  }
  std::printf("[ figure   ] %d nodes: %d routes, %d not joined\n", g.nodeCount(), reachable,
              notJoined);
}

TEST(RouteSnapshot, GivesTheGraphsRoutesOnRandomGraphs) {
  {
    ViewGraph g;  // consistent arcs: A* far ahead of Dijkstra
    randomGraph(g, 600, 7, 0, 0, 11);
    expectSnapshotRoutesAreTheGraphs(g, 1);
  }
  {
    ViewGraph g;  // noisy arcs: the heuristic scale drops
    randomGraph(g, 600, 5, 1, 0.02, 12);
    expectSnapshotRoutesAreTheGraphs(g, 2);
  }
  {
    ViewGraph g;  // two nearest only: islands, so targets that are not joined
    randomGraph(g, 600, 2, 0, 0, 13);
    expectSnapshotRoutesAreTheGraphs(g, 3);
  }
}

TEST(RouteSnapshot, GivesTheGraphsRoutesWhereManyTie) {
  ViewGraph g;
  gridGraph(g, 24, 8);
  expectSnapshotRoutesAreTheGraphs(g, 4);
}

TEST(RouteSnapshot, LeavesOutNodesAddedAfterIt) {
  ViewGraph g;
  gridGraph(g, 6, 2);
  const RouteSnapshot snapshot(g);
  const Node late = g.addNode(Descriptor{}, 1, deg(0, -10), 0, 0);
  g.connect(late, g.nodeFromId(0), {0, 10});
  RoutePlanner planner;
  const Route r = planner.find(snapshot, {{late, {}}, {g.nodeFromId(1), {1, 0}}}, 5);
  ASSERT_TRUE(r.reachable);
  EXPECT_EQ(r.path, (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(planner.find(snapshot, {{late, {}}}, 5).why, Route::Unreachable::NothingInView);
  EXPECT_EQ(planner.find(snapshot, {{late, {}}}, g.id(late)).why, Route::Unreachable::NoTarget);
}

}  // namespace
}  // namespace microsnap::graph
