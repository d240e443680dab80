// The truth scorer's judgement of merged duplicates: a merge says two nodes
// are one point, and is false when their first sightings were of two places.
#include <gtest/gtest.h>

#include "app/simulation/truth_scorer.h"

namespace microsnap::app {
namespace {

const features::PinholeCamera kCamera = features::PinholeCamera::fromHorizontalFov(640, 480, 60);

// A frame of the still camera observing the given pixels as new nodes
// 0, 1, ... (`merges` none), or the merges alone.
FrameRecord frameOf(int index, const std::vector<cv::Point2f>& newNodes,
                    const std::vector<std::pair<int, int>>& merges = {}) {
  FrameRecord f;
  f.frame = index;
  f.t_s = 0.1 * index;
  f.pipeline.cameraToWorld = cv::Matx33d::eye();
  for (std::size_t i = 0; i < newNodes.size(); ++i) {
    f.pipeline.keypoints.emplace_back(newNodes[i], 20.0f);
    graph::Observation o;
    o.keypoint = static_cast<int>(i);
    o.node = static_cast<int>(i);
    o.kind = graph::Association::New;
    f.report.observations.push_back(o);
  }
  f.report.merges = merges;
  f.pipeline.report = f.report;
  return f;
}

ExperimentSummary scored(const std::vector<std::pair<int, int>>& merges) {
  TruthScorer scorer(1.0);
  // Nodes 0 and 1 a pixel apart (0.09 degrees: one point), node 2 200 px away.
  FrameRecord first = frameOf(0, {{300, 240}, {301, 240}, {500, 240}});
  scorer.add(kCamera, cv::Matx33d::eye(), first);
  FrameRecord then = frameOf(1, {}, merges);
  scorer.add(kCamera, cv::Matx33d::eye(), then);
  ExperimentSummary s;
  scorer.summarize(s);
  return s;
}

TEST(MergeScoring, OnePointMergedIsNotFalse) {
  const ExperimentSummary s = scored({{1, 0}});
  EXPECT_EQ(s.nodesMerged, 1);
  EXPECT_EQ(s.falseMerges, 0);
}

TEST(MergeScoring, TwoPlacesMergedAreAFalseMergeAndFailNoFalseClosures) {
  const ExperimentSummary s = scored({{1, 0}, {2, 0}});
  EXPECT_EQ(s.nodesMerged, 2);
  EXPECT_EQ(s.falseMerges, 1);
  TruthScorer judge(1.0);
  Expectation e;
  e.kind = Expectation::Kind::NoFalseClosures;
  const ExpectationResult r = judge.evaluate(e, s);
  EXPECT_FALSE(r.passed);
  EXPECT_NE(r.detail.find("1 false merges of 2"), std::string::npos) << r.detail;
}

TEST(MergeScoring, MergesOfNodesNeverSeenAreNotJudged) {
  // A benchmark's prior nodes have no first sighting: nothing to compare.
  const ExperimentSummary s = scored({{7, 9}});
  EXPECT_EQ(s.nodesMerged, 1);
  EXPECT_EQ(s.falseMerges, 0);
}

}  // namespace
}  // namespace microsnap::app
