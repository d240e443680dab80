// Weighting and deactivation on the view graph (thesis 6.4): arcs gain weight
// when observed again and lose it when a node is missed; an arc at 0 is not
// routed; a node without an active arc is inactive until reactivated.
#include <gtest/gtest.h>

#include <cmath>

#include "graph/route.h"
#include "graph/route_tree.h"
#include "graph/view_graph.h"

namespace microsnap::graph {
namespace {

features::Bearing weightBearing(double az) {
  return {features::degToRad(az), 0.0};
}

// A chain 0 - 1 - 2 - 3 with a spur 1 - 4, arcs 10 degrees long.
void chain(ViewGraph& g) {
  for (const double az : {0.0, 10.0, 20.0, 30.0, 15.0}) {
    g.addNode(Descriptor{}, 1, weightBearing(az), 0, 0);
  }
  for (const auto& [u, v] : {std::pair{0, 1}, {1, 2}, {2, 3}, {1, 4}}) {
    g.connect(g.nodeFromId(u), g.nodeFromId(v), {10, 0});
  }
}

TEST(Weighting, ArcsGainWeightUpToTheCapAndLoseItWhenANodeIsMissed) {
  ViewGraph g;
  g.setWeightCap(3);
  chain(g);
  const Arc a = *g.findArc(g.nodeFromId(1), g.nodeFromId(4));
  const Arc back = *g.findArc(g.nodeFromId(4), g.nodeFromId(1));
  EXPECT_EQ(g.weight(a), 1.0f);
  g.connect(g.nodeFromId(1), g.nodeFromId(4), {10, 0});
  EXPECT_EQ(g.weight(a), 2.0f);
  EXPECT_EQ(g.weight(back), 2.0f);
  for (int k = 0; k < 5; ++k) g.connect(g.nodeFromId(4), g.nodeFromId(1), {10, 0});
  EXPECT_EQ(g.weight(a), 3.0f);  // capped

  // Node 4 is missed three times: its one arc pair goes to 0, and so does 4.
  EXPECT_EQ(g.weaken(g.nodeFromId(4), 1.0f), 0);
  EXPECT_EQ(g.weaken(g.nodeFromId(4), 1.0f), 0);
  EXPECT_TRUE(std::isfinite(g.lengthMap()[a]));
  EXPECT_EQ(g.weaken(g.nodeFromId(4), 1.0f), 1);  // 4 only: 1 keeps its other arcs
  EXPECT_EQ(g.weight(a), 0.0f);
  EXPECT_TRUE(std::isinf(g.lengthMap()[a]));
  EXPECT_TRUE(std::isinf(g.lengthMap()[back]));
  EXPECT_FALSE(g.active(g.nodeFromId(4)));
  EXPECT_TRUE(g.active(g.nodeFromId(1)));
  EXPECT_EQ(g.activeNodeCount(), 4);
  EXPECT_EQ(g.liveNodeCount(), 5);  // kept, not deleted
  EXPECT_EQ(g.arcCount(), 8);
}

TEST(Weighting, RoutesAvoidInactiveArcsAndReactivationRestoresThem) {
  ViewGraph g;
  g.logArcChanges(true);
  chain(g);
  RoutePlanner planner;
  RouteTree tree;
  const std::vector<RouteSource> from = {{g.nodeFromId(4), {0, 0}}};
  const Route before = tree.find(g, from, g.nodeFromId(3), g.takeArcChanges());
  ASSERT_TRUE(before.reachable);
  EXPECT_NEAR(before.length_deg, 30.0, 1e-9);

  g.weaken(g.nodeFromId(4), 1.0f);  // 4's only arc pair: 4 inactive
  for (const auto algorithm :
       {RouteAlgorithm::Dijkstra, RouteAlgorithm::AStar, RouteAlgorithm::Bidirectional}) {
    EXPECT_FALSE(planner.find(g, from, g.nodeFromId(3), algorithm).reachable);
  }
  EXPECT_FALSE(tree.find(g, from, g.nodeFromId(3), g.takeArcChanges()).reachable);
  EXPECT_FALSE(tree.lastWork().rebuilt);  // the log carried the change

  // Seen again: 4 and its arcs to active nodes come back at weight 1.
  EXPECT_TRUE(g.reactivate(g.nodeFromId(4)));
  EXPECT_FALSE(g.reactivate(g.nodeFromId(4)));
  EXPECT_EQ(g.weight(*g.findArc(g.nodeFromId(4), g.nodeFromId(1))), 1.0f);
  const Route after = tree.find(g, from, g.nodeFromId(3), g.takeArcChanges());
  ASSERT_TRUE(after.reachable);
  EXPECT_NEAR(after.length_deg, 30.0, 1e-9);
  EXPECT_EQ(g.activeNodeCount(), 5);
}

TEST(Weighting, ANewObservationOfAnInactivePairRevivesBothNodes) {
  ViewGraph g;
  chain(g);
  // Miss 3 until its only arc (to 2) is gone; 2 keeps its arc to 1.
  g.weaken(g.nodeFromId(3), 1.0f);
  ASSERT_FALSE(g.active(g.nodeFromId(3)));
  g.connect(g.nodeFromId(2), g.nodeFromId(3), {10, 0});
  EXPECT_TRUE(g.active(g.nodeFromId(3)));
  EXPECT_EQ(g.weight(*g.findArc(g.nodeFromId(3), g.nodeFromId(2))), 1.0f);
  EXPECT_TRUE(std::isfinite(g.lengthMap()[*g.findArc(g.nodeFromId(2), g.nodeFromId(3))]));
  // An inactive node merged into another is counted as merged, not inactive.
  g.weaken(g.nodeFromId(3), 1.0f);
  ASSERT_FALSE(g.active(g.nodeFromId(3)));
  ASSERT_TRUE(g.merge(g.nodeFromId(2), g.nodeFromId(3)));
  EXPECT_EQ(g.activeNodeCount(), 4);
  EXPECT_EQ(g.liveNodeCount(), 4);
}

}  // namespace
}  // namespace microsnap::graph
