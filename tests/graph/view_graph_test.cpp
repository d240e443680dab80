// The view graph's structure and maps.
#include "graph/view_graph.h"

#include <gtest/gtest.h>

namespace microsnap::graph {
namespace {

features::Bearing bearingDeg(double az, double el) {
  return {features::degToRad(az), features::degToRad(el)};
}

Descriptor unit(int i) {
  Descriptor d{};
  d[i % kDescriptorLength] = 1.0f;
  return d;
}

TEST(ViewGraph, ConnectAddsBothArcsWithTheInverseRotation) {
  ViewGraph g;
  const Node a = g.addNode(unit(0), 1, bearingDeg(0, 0), 0, 0);
  const Node b = g.addNode(unit(1), -1, bearingDeg(10, 5), 1, 1);
  EXPECT_TRUE(g.connect(a, b, {10, 5}));
  EXPECT_EQ(g.nodeCount(), 2);
  EXPECT_EQ(g.arcCount(), 2);
  const auto ab = g.findArc(a, b), ba = g.findArc(b, a);
  ASSERT_TRUE(ab && ba);
  EXPECT_DOUBLE_EQ(g.rotation(*ab).dyaw_deg, 10);
  EXPECT_DOUBLE_EQ(g.rotation(*ba).dyaw_deg, -10);
  EXPECT_DOUBLE_EQ(g.rotation(*ba).dpitch_deg, -5);
  EXPECT_DOUBLE_EQ(g.lengthMap()[*ab], std::hypot(10, 5));
  EXPECT_FALSE(g.connect(a, a, {1, 1}));  // no self loops
}

TEST(ViewGraph, RepeatedArcsTakeTheCountWeightedMean) {
  ViewGraph g;
  const Node a = g.addNode(unit(0), 1, bearingDeg(0, 0), 0, 0);
  const Node b = g.addNode(unit(1), 1, bearingDeg(10, 0), 1, 1);
  g.connect(a, b, {10, 0});
  EXPECT_FALSE(g.connect(a, b, {12, 0}));
  g.connect(b, a, {-14, 3});  // the same pair seen the other way round
  const Arc ab = *g.findArc(a, b);
  EXPECT_EQ(g.count(ab), 3);
  EXPECT_NEAR(g.rotation(ab).dyaw_deg, 12.0, 1e-12);  // (10 + 12 + 14) / 3
  EXPECT_NEAR(g.rotation(ab).dpitch_deg, -1.0, 1e-12);
  EXPECT_NEAR(g.rotation(*g.findArc(b, a)).dyaw_deg, -12.0, 1e-12);
  EXPECT_EQ(g.arcCount(), 2);
}

TEST(ViewGraph, BearingIsTheMeanDirectionOfItsObservations) {
  ViewGraph g;
  const Node n = g.addNode(unit(0), 1, bearingDeg(179, 0), 3, 100);
  g.observe(n, bearingDeg(-179, 2), 5, 200);  // across the seam
  EXPECT_NEAR(std::abs(features::radToDeg(g.bearing(n).azimuth_rad)), 180.0, 1e-3);
  EXPECT_NEAR(features::radToDeg(g.bearing(n).elevation_rad), 1.0, 1e-2);
  EXPECT_EQ(g.observations(n), 2);
  EXPECT_EQ(g.firstFrame(n), 3);
  EXPECT_EQ(g.lastFrame(n), 5);
  EXPECT_EQ(g.lastSeen_ns(n), 200);
}

TEST(ViewGraph, AReanchoredBearingForgetsTheObservationsBefore) {
  ViewGraph g;
  const Node n = g.addNode(unit(0), 1, bearingDeg(10, 0), 0, 0);
  const Node m = g.addNode(unit(1), 1, bearingDeg(40, 0), 0, 0);
  g.connect(n, m, {30, 0});
  g.observe(n, bearingDeg(10, 2), 1, 10);
  g.reanchor(n, bearingDeg(30, 0), 9, 90);
  EXPECT_NEAR(features::radToDeg(g.bearing(n).azimuth_rad), 30.0, 1e-9);
  EXPECT_NEAR(features::radToDeg(g.bearing(n).elevation_rad), 0.0, 1e-9);
  EXPECT_EQ(g.observations(n), 3);
  EXPECT_EQ(g.lastFrame(n), 9);
  g.observe(n, bearingDeg(32, 0), 10, 100);  // later ones average with it alone
  EXPECT_NEAR(features::radToDeg(g.bearing(n).azimuth_rad), 31.0, 1e-3);
  // The arc of 30 degrees now joins bearings 9 degrees apart: the heuristic
  // bound still holds (its scale is at most the arc's length over that).
  EXPECT_LE(g.heuristicScale() * bearingDistance_deg(g.bearing(n), g.bearing(m)),
            g.lengthMap()[*g.findArc(n, m)] + 1e-9);
}

TEST(ViewGraph, HeuristicScaleBoundsEveryArc) {
  ViewGraph g;
  const Node a = g.addNode(unit(0), 1, bearingDeg(0, 0), 0, 0);
  const Node b = g.addNode(unit(1), 1, bearingDeg(10, 0), 0, 0);
  const Node c = g.addNode(unit(2), 1, bearingDeg(20, 0), 0, 0);
  g.connect(a, b, {10, 0});
  EXPECT_DOUBLE_EQ(g.heuristicScale(), 1.0);
  g.connect(b, c, {5, 0});  // claims 5 degrees where the bearings say 10
  EXPECT_DOUBLE_EQ(g.heuristicScale(), 0.5);
  g.observe(c, bearingDeg(40, 0), 1, 1);  // mean now 30 degrees: 5 / 20 from b
  EXPECT_LE(g.heuristicScale(), 5.0 / 20.0 + 1e-9);
  for (Digraph::ArcIt arc(g.digraph()); arc != lemon::INVALID; ++arc) {
    const double between =
        bearingDistance_deg(g.bearing(g.digraph().source(arc)), g.bearing(g.digraph().target(arc)));
    EXPECT_LE(g.heuristicScale() * between, g.lengthMap()[arc] + 1e-9);
  }
}

TEST(Rotation, WrapsYawAcrossTheSeam) {
  EXPECT_DOUBLE_EQ(wrap180(190), -170);
  EXPECT_DOUBLE_EQ(wrap180(-190), 170);
  EXPECT_DOUBLE_EQ(wrap180(180), -180);
  const Rotation2 r = rotationBetween(bearingDeg(170, 0), bearingDeg(-170, 10));
  EXPECT_NEAR(r.dyaw_deg, 20, 1e-9);
  EXPECT_NEAR(r.dpitch_deg, 10, 1e-9);
}

}  // namespace
}  // namespace microsnap::graph
