// The truth scorer for a camera that moves inside its panorama's sphere (a
// script's `room` and `move`): a node is the point of the sphere it shows, so
// the same point seen from elsewhere, at another bearing, is the same node,
// and a route's true rotation is to where the target's point is seen from now.
#include <gtest/gtest.h>

#include "app/simulation/truth_scorer.h"

namespace microsnap::app {
namespace {

const features::PinholeCamera kCamera = features::PinholeCamera::fromHorizontalFov(640, 480, 60);
const features::Orientation kAhead = features::Orientation::fromDegrees(0, 0);
constexpr double kRoom_m = 5.0;

// The still camera (looking ahead) observing node 0 at `pixel`: new, or
// re-found as a loop closure; `target` 0 with a route of `netYaw_deg`.
FrameRecord frameSeeing(int index, cv::Point2d pixel, bool refound, double netYaw_deg = 0) {
  FrameRecord f;
  f.frame = index;
  f.t_s = 0.1 * index;
  f.yawTurned_deg = refound ? 360 : 0;
  f.pipeline.cameraToWorld = cv::Matx33d::eye();
  f.pipeline.keypoints.emplace_back(cv::Point2f(pixel), 20.0f);
  graph::Observation o;
  o.keypoint = 0;
  o.node = 0;
  o.kind = refound ? graph::Association::Refound : graph::Association::New;
  o.loopClosure = refound;
  f.report.observations.push_back(o);
  f.pipeline.report = f.report;
  f.pipeline.target = 0;
  f.pipeline.route.reachable = true;
  f.pipeline.route.net.dyaw_deg = netYaw_deg;
  return f;
}

// Where the point of the sphere at bearing `place` appears to the camera at `position_m`.
cv::Point2d pixelFrom(const cv::Vec3d& position_m, const features::Bearing& place) {
  const auto p = kCamera.pixelOf(
      features::bearingOf(kRoom_m * features::directionOf(place) - position_m), kAhead);
  EXPECT_TRUE(p.has_value());
  return p.value_or(cv::Point2d(-1, -1));
}

struct Scored {
  ExperimentSummary summary;
  RouteRecord route;  // the second frame's
};

// Node 0 first seen at (400, 240) from the centre of the room, then again,
// from `position_m`, at `pixel`; the second frame's viewpoint told or not.
Scored scored(const cv::Vec3d& position_m, cv::Point2d pixel, bool told, double netYaw_deg) {
  TruthScorer scorer(1.0);
  FrameRecord first = frameSeeing(0, {400, 240}, false);
  scorer.add(kCamera, cv::Matx33d::eye(), first, {{0, 0, 0}, kRoom_m});
  FrameRecord then = frameSeeing(1, pixel, true, netYaw_deg);
  scorer.add(kCamera, cv::Matx33d::eye(), then,
             told ? TrueViewpoint{position_m, kRoom_m} : TrueViewpoint{});
  Scored s;
  scorer.summarize(s.summary);
  s.route = then.route;
  return s;
}

TEST(ViewpointScoring, ThePointSeenFromElsewhereIsTheSameNode) {
  const features::Bearing place = kCamera.bearingAt({400, 240}, kAhead);
  const cv::Vec3d moved(1.5, 0, 0);
  const cv::Point2d there = pixelFrom(moved, place);
  ASSERT_GT(std::abs(there.x - 400), 50) << "the parallax is real: " << there;
  const Scored s = scored(moved, there, true, 0);
  EXPECT_EQ(s.summary.falseClosures, 0);
  // Scored as if the camera had not moved, the same observation is two places.
  EXPECT_EQ(scored(moved, there, false, 0).summary.falseClosures, 1);
  // And from the centre, the same pixel elsewhere would be another place.
  EXPECT_EQ(scored({0, 0, 0}, there, true, 0).summary.falseClosures, 1);
}

TEST(ViewpointScoring, TheRoutesTruthIsWhereTheTargetIsSeenFromNow) {
  const features::Bearing place = kCamera.bearingAt({400, 240}, kAhead);
  const cv::Vec3d moved(1.5, 0, 0);
  // From the centre the target is at azimuth ~8.5 deg; 1.5 m to the right of
  // it, the same point is to the left of straight ahead.
  const double fromCentre = features::radToDeg(place.azimuth_rad);
  const double fromHere = features::radToDeg(
      features::bearingOf(kRoom_m * features::directionOf(place) - moved).azimuth_rad);
  ASSERT_LT(fromHere, 0.0);
  const Scored s = scored(moved, pixelFrom(moved, place), true, fromCentre);
  EXPECT_NEAR(s.route.trueYaw_deg, fromHere, 1e-6);
  EXPECT_NEAR(s.route.error_deg, fromCentre - fromHere, 1e-3);  // and a trace of pitch
}

}  // namespace
}  // namespace microsnap::app
