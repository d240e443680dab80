// Weighting in the pipeline: a person who walks through the first turn of a
// pivot leaves nodes; with weighting, the three turns after it leave none of
// them active while the route is still found; without, all of them stay.
#include <gtest/gtest.h>

#include "app/simulation/experiment.h"

namespace microsnap::app {
namespace {

const std::string kPerson = std::string(MICROSNAP_TEST_ASSETS) + "/scripts/person.msnap";

struct WeightedRun {
  ExperimentSummary summary;
  bool lastRouted = false;
};

WeightedRun run(bool weighting) {
  HeadlessScript s = loadScript(kPerson);
  s.params.push_back({"weighting", weighting ? "1" : "0", 0});
  WeightedRun r;
  r.summary =
      runExperiment(s, [&](const FrameRecord& f) { r.lastRouted = f.pipeline.route.reachable; });
  return r;
}

TEST(WeightingPipeline, APersonLeavesNoActiveNodeAfterThreeTurns) {
  const WeightedRun on = run(true);
  EXPECT_GE(on.summary.personNodes, 50);  // the person was mapped
  EXPECT_EQ(on.summary.personNodesActive, 0);
  // The rest of the map stays: most nodes active, the loop closed, the route found.
  EXPECT_GT(on.summary.activeNodes, on.summary.nodes / 2);
  EXPECT_TRUE(on.summary.passed());
  EXPECT_TRUE(on.lastRouted);

  const WeightedRun off = run(false);
  EXPECT_EQ(off.summary.personNodes, on.summary.personNodes);  // the same first turn
  EXPECT_EQ(off.summary.personNodesActive, off.summary.personNodes);
  EXPECT_EQ(off.summary.activeNodes, off.summary.nodes);
}

}  // namespace
}  // namespace microsnap::app
