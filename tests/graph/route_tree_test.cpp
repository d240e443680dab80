// The route tree: kept up to date by the graph's arc log, it gives the length
// Dijkstra finds from the view, after any mix of arcs that appeared, went,
// grew and shrank, and its update costs what changed.
#include "graph/route_tree.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace microsnap::graph {
namespace {

features::Bearing treeBearing(double az, double el) {
  return {features::degToRad(az), features::degToRad(el)};
}

// The path is joined by arcs and its length and net rotation are what its
// arcs and its source's offset sum to.
void expectConsistent(const ViewGraph& g, const Route& r, const std::vector<RouteSource>& from) {
  ASSERT_FALSE(r.path.empty());
  double offset = -1;
  Rotation2 net;
  for (const RouteSource& s : from) {
    if (g.id(s.node) == r.path.front() && (offset < 0 || s.offset.length_deg() < offset)) {
      offset = s.offset.length_deg();
      net = s.offset;
    }
  }
  ASSERT_GE(offset, 0.0) << "the route starts at a node not in view";
  double length = offset;
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) {
    const auto a = g.findArc(g.nodeFromId(r.path[i]), g.nodeFromId(r.path[i + 1]));
    ASSERT_TRUE(a) << "no arc " << r.path[i] << " -> " << r.path[i + 1];
    length += g.lengthMap()[*a];
    net += g.rotation(*a);
  }
  EXPECT_NEAR(r.length_deg, length, 1e-9);
  EXPECT_NEAR(r.net.dyaw_deg, net.dyaw_deg, 1e-9);
  EXPECT_NEAR(r.net.dpitch_deg, net.dpitch_deg, 1e-9);
}

TEST(RouteTree, AgreesWithDijkstraAsArcsAppearGoGrowAndShrink) {
  // 400 batches of random changes on 80 nodes: new arcs, re-observed arcs
  // whose mean moves (longer or shorter), merges (arcs moved and erased), a
  // target that sometimes moves; after each batch, several views are routed.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> az(-180, 180), el(-40, 40), unit(0, 1);
  std::normal_distribution<double> noise(0.0, 1.0);
  ViewGraph g;
  g.logArcChanges(true);
  std::vector<features::Bearing> b;
  const int nodes = 80;
  for (int i = 0; i < nodes; ++i) {
    b.push_back(treeBearing(az(rng), el(rng)));
    g.addNode(Descriptor{}, 1, b.back(), 0, 0);
  }
  std::uniform_int_distribution<int> pick(0, nodes - 1);
  RouteTree tree;
  RoutePlanner planner;
  int target = 3, reachable = 0, unreachable = 0, rebuilt = 0, merges = 0;
  for (int batch = 0; batch < 400; ++batch) {
    const int changes = 1 + static_cast<int>(unit(rng) * 6);
    for (int c = 0; c < changes; ++c) {
      const int u = pick(rng), v = pick(rng);
      if (unit(rng) < 0.03) {
        if (g.merge(g.nodeFromId(g.representative(u)), g.nodeFromId(g.representative(v)))) ++merges;
        continue;
      }
      if (u == v || g.merged(g.nodeFromId(u)) || g.merged(g.nodeFromId(v))) continue;
      Rotation2 r = rotationBetween(b[u], b[v]);
      const double scale = std::max(0.05, 1.0 + 0.6 * noise(rng));
      g.connect(g.nodeFromId(u), g.nodeFromId(v), {r.dyaw_deg * scale, r.dpitch_deg * scale});
    }
    if (unit(rng) < 0.05) target = pick(rng);
    target = g.representative(target);
    const ViewGraph::ArcChanges log = g.takeArcChanges();
    for (int q = 0; q < 3; ++q) {
      std::vector<RouteSource> from;
      const int count = 1 + static_cast<int>(unit(rng) * 4);
      for (int s = 0; s < count; ++s) {
        from.push_back({g.nodeFromId(g.representative(pick(rng))), {unit(rng) * 3, unit(rng)}});
      }
      const Route t =
          tree.find(g, from, g.nodeFromId(target), q == 0 ? log : ViewGraph::ArcChanges{});
      if (tree.lastWork().rebuilt) ++rebuilt;
      const Route d = planner.find(g, from, g.nodeFromId(target), RouteAlgorithm::Dijkstra);
      ASSERT_EQ(t.reachable, d.reachable) << "batch " << batch << " view " << q;
      if (!d.reachable) {
        ++unreachable;
        continue;
      }
      ++reachable;
      ASSERT_NEAR(t.length_deg, d.length_deg, 1e-9 * (1 + d.length_deg))
          << "batch " << batch << " view " << q;
      expectConsistent(g, t, from);
      EXPECT_EQ(t.path.back(), target);
    }
  }
  // The run saw both outcomes, merges, and rebuilt only for new targets.
  EXPECT_GT(reachable, 600);
  EXPECT_GT(unreachable, 20);
  EXPECT_GT(merges, 5);
  EXPECT_LT(rebuilt, 40);
}

TEST(RouteTree, AnArcOffTheTreeCostsLittleAndAGrownTreeArcReroutes) {
  // A ladder: two rails of 200 nodes 1 degree apart, rungs between them.  The
  // target is at one end; the tree runs along the lower rail (shorter arcs).
  ViewGraph g;
  g.logArcChanges(true);
  const int n = 200;
  for (int i = 0; i < 2 * n; ++i)
    g.addNode(Descriptor{}, 1, treeBearing(i % n, i < n ? 0 : 1), 0, 0);
  for (int i = 0; i + 1 < n; ++i) {
    g.connect(g.nodeFromId(i), g.nodeFromId(i + 1), {1.0, 0});
    g.connect(g.nodeFromId(n + i), g.nodeFromId(n + i + 1), {1.1, 0});
  }
  for (int i = 0; i < n; ++i) g.connect(g.nodeFromId(i), g.nodeFromId(n + i), {0, 1});
  RouteTree tree;
  const std::vector<RouteSource> from = {{g.nodeFromId(n - 1), {0, 0}}};
  Route r = tree.find(g, from, g.nodeFromId(0), g.takeArcChanges());
  ASSERT_TRUE(r.reachable);
  EXPECT_TRUE(tree.lastWork().rebuilt);
  EXPECT_NEAR(r.length_deg, n - 1.0, 1e-9);

  // An arc of the upper rail shrinks a little: no lower-rail node gains, and
  // only the upper nodes beyond it are settled again.
  g.connect(g.nodeFromId(n + 150), g.nodeFromId(n + 151), {1.0, 0});
  r = tree.find(g, from, g.nodeFromId(0), g.takeArcChanges());
  EXPECT_FALSE(tree.lastWork().rebuilt);
  EXPECT_EQ(tree.lastWork().invalidated, 0);
  EXPECT_LE(tree.lastWork().settled, 2);
  EXPECT_NEAR(r.length_deg, n - 1.0, 1e-9);

  // A lower-rail arc near the target grows a lot: the nodes beyond it lose
  // their way, and the route goes up a rung, along the upper rail and down.
  g.connect(g.nodeFromId(10), g.nodeFromId(11), {200.0, 0}, 100);
  r = tree.find(g, from, g.nodeFromId(0), g.takeArcChanges());
  EXPECT_GT(tree.lastWork().invalidated, 150);
  RoutePlanner planner;
  const Route d = planner.find(g, from, g.nodeFromId(0), RouteAlgorithm::Dijkstra);
  ASSERT_TRUE(r.reachable);
  EXPECT_NEAR(r.length_deg, d.length_deg, 1e-9);
  expectConsistent(g, r, from);
  EXPECT_GT(r.length_deg, n);  // the detour costs
}

TEST(RouteTree, ARestoredGraphOrAnOverflowedLogIsBuiltAnew) {
  ViewGraph g;
  g.logArcChanges(true);
  for (int i = 0; i < 10; ++i) g.addNode(Descriptor{}, 1, treeBearing(i * 10.0, 0), 0, 0);
  for (int i = 0; i + 1 < 10; ++i) g.connect(g.nodeFromId(i), g.nodeFromId(i + 1), {10, 0});
  RouteTree tree;
  const std::vector<RouteSource> from = {{g.nodeFromId(9), {0, 0}}};
  EXPECT_NEAR(tree.find(g, from, g.nodeFromId(0), g.takeArcChanges()).length_deg, 90.0, 1e-9);
  // Re-observing one arc a thousand times overflows the log (more entries
  // than twice the arcs): it says so instead of listing them.
  for (int k = 0; k < 1000; ++k) g.connect(g.nodeFromId(3), g.nodeFromId(4), {5, 0});
  const ViewGraph::ArcChanges log = g.takeArcChanges();
  EXPECT_TRUE(log.everything);
  EXPECT_LE(log.arcs.size(), 2u * g.arcCount() + 1024u);
  const Route r = tree.find(g, from, g.nodeFromId(0), log);
  EXPECT_TRUE(tree.lastWork().rebuilt);
  EXPECT_LT(r.length_deg, 90.0);

  ViewGraph copy;
  copy.logArcChanges(true);
  std::vector<ViewGraph::NodeState> states;
  ViewGraph::ArcStates arcs;
  for (int i = 0; i < g.nodeCount(); ++i) {
    states.push_back(g.state(g.nodeFromId(i)));
    for (Digraph::OutArcIt a(g.digraph(), g.nodeFromId(i)); a != lemon::INVALID; ++a) {
      arcs.target.push_back(g.id(g.digraph().target(a)));
      arcs.value.push_back(g.rotation(a));
      arcs.count.push_back(g.count(a));
    }
    arcs.first.push_back(static_cast<std::uint32_t>(arcs.target.size()));
  }
  copy.restore(states, arcs);
  EXPECT_TRUE(copy.takeArcChanges().everything);
  // Not logging: nothing is kept.
  copy.logArcChanges(false);
  copy.connect(copy.nodeFromId(0), copy.nodeFromId(9), {10, 0});
  EXPECT_TRUE(copy.takeArcChanges().arcs.empty());
}

TEST(RouteTree, SaysWhyThereIsNoRoute) {
  ViewGraph g;
  g.logArcChanges(true);
  for (int i = 0; i < 4; ++i) g.addNode(Descriptor{}, 1, treeBearing(i * 10.0, 0), 0, 0);
  g.connect(g.nodeFromId(0), g.nodeFromId(1), {10, 0});
  g.connect(g.nodeFromId(2), g.nodeFromId(3), {10, 0});
  RouteTree tree;
  EXPECT_EQ(tree.find(g, {{g.nodeFromId(0), {0, 0}}}, lemon::INVALID, {}).why,
            Route::Unreachable::NoTarget);
  EXPECT_EQ(tree.find(g, {}, g.nodeFromId(1), g.takeArcChanges()).why,
            Route::Unreachable::NothingInView);
  const Route r = tree.find(g, {{g.nodeFromId(2), {0, 0}}}, g.nodeFromId(1), {});
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.why, Route::Unreachable::NotJoined);
  // Joined later, through the log.
  g.connect(g.nodeFromId(1), g.nodeFromId(2), {10, 0});
  const Route joined =
      tree.find(g, {{g.nodeFromId(3), {1, 0}}}, g.nodeFromId(1), g.takeArcChanges());
  ASSERT_TRUE(joined.reachable);
  EXPECT_EQ(joined.path, (std::vector<int>{3, 2, 1}));
  EXPECT_NEAR(joined.length_deg, 21.0, 1e-9);
  EXPECT_FALSE(tree.lastWork().rebuilt);
}

}  // namespace
}  // namespace microsnap::graph
