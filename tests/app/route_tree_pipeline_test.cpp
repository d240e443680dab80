// The route kept in a tree (routeTree 1, the default) against the route
// searched anew each frame (routeTree 0) on graphs the pipeline builds: every
// frame gives the same route, for less work.
#include <gtest/gtest.h>

#include <cmath>

#include "app/simulation/experiment.h"

namespace microsnap::app {
namespace {

struct FrameRoute {
  int target = -1;
  bool reachable = false;
  std::string why;
  double length_deg = 0, yaw_deg = 0, pitch_deg = 0;
  int settled = 0;
};

std::vector<FrameRoute> routesOf(const std::string& script, bool tree, std::string& digest) {
  HeadlessScript s = loadScript(script);
  s.width = 320;  // a quarter of the pixels: a graph of the same kind, sooner
  s.height = 240;
  s.params.push_back({"routeTree", tree ? "1" : "0", 0});
  std::vector<FrameRoute> routes;
  const ExperimentSummary summary = runExperiment(s, [&](const FrameRecord& f) {
    const PipelineFrame& p = f.pipeline;
    routes.push_back({p.target, p.route.reachable, p.routeWhy, p.route.length_deg,
                      p.route.net.dyaw_deg, p.route.net.dpitch_deg, p.route.settled});
  });
  digest = summary.graphDigest;
  return routes;
}

void expectSameRoutes(const std::string& script, int minRouted) {
  std::string searchedDigest, treeDigest;
  const std::vector<FrameRoute> searched = routesOf(script, false, searchedDigest);
  const std::vector<FrameRoute> kept = routesOf(script, true, treeDigest);
  EXPECT_EQ(treeDigest, searchedDigest);  // the route does not touch the graph
  ASSERT_EQ(kept.size(), searched.size());
  long searchedWork = 0, treeWork = 0;
  int routed = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const FrameRoute& a = searched[i];
    const FrameRoute& b = kept[i];
    ASSERT_EQ(b.target, a.target) << "frame " << i;
    ASSERT_EQ(b.reachable, a.reachable) << "frame " << i;
    EXPECT_EQ(b.why, a.why) << "frame " << i;
    if (!a.reachable) continue;
    ++routed;
    EXPECT_NEAR(b.length_deg, a.length_deg, 1e-9 * (1 + a.length_deg)) << "frame " << i;
    // A route of equal length may take another path; none did on these runs,
    // and a path that differed would show in its net rotation.
    EXPECT_NEAR(b.yaw_deg, a.yaw_deg, 1e-6) << "frame " << i;
    EXPECT_NEAR(b.pitch_deg, a.pitch_deg, 1e-6) << "frame " << i;
    searchedWork += a.settled;
    treeWork += b.settled;
  }
  EXPECT_GE(routed, minRouted);
  // The tree settles what changed; the search, what lies nearer than the target.
  EXPECT_LT(treeWork * 2, searchedWork) << "tree " << treeWork << ", searched " << searchedWork;
}

TEST(RouteTreePipeline, ALoopAndSwaysRouteAsTheSearchDoes) {
  // Turns past the loop's closure (merged duplicates, arcs whose means
  // move), and a hand-held run: sways, dropped frames and gyro readings.
  expectSameRoutes(std::string(MICROSNAP_TEST_SCRIPTS) + "/live-pivot-320.msnap", 100);
  expectSameRoutes(std::string(MICROSNAP_TEST_ASSETS) + "/scripts/handheld.msnap", 200);
}

TEST(RouteTreePipeline, ATargetThatMovesRoutesAsTheSearchDoes) {
  // Two targets, one after the other: the tree is built anew for the second.
  expectSameRoutes(std::string(MICROSNAP_TEST_SCRIPTS) + "/two-targets.msnap", 30);
}

}  // namespace
}  // namespace microsnap::app
