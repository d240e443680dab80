// How much of the sphere the camera truly saw (the truth scorer's
// view_covered_sq_deg): one view is its frustum's solid angle, a full turn
// the band between its top and bottom edges, and views seen again add nothing.
#include <gtest/gtest.h>

#include <cmath>

#include "app/simulation/truth_scorer.h"

namespace microsnap::app {
namespace {

using features::Orientation;

double coveredAfter(const std::vector<Orientation>& views) {
  const features::PinholeCamera camera = features::PinholeCamera::fromHorizontalFov(640, 480, 60);
  TruthScorer scorer;
  for (std::size_t i = 0; i < views.size(); ++i) {
    FrameRecord f;
    f.frame = static_cast<int>(i);
    f.t_s = 0.1 * static_cast<double>(i);
    f.pipeline.cameraToWorld = features::cameraToWorld(views[i]);
    f.pipeline.nodes = 50;
    scorer.add(camera, features::cameraToWorld(views[i]), f);
  }
  ExperimentSummary s;
  scorer.summarize(s);
  EXPECT_NEAR(s.nodesPer100SqDeg, 100.0 * 50 / s.viewCovered_sqdeg, 1e-9);
  return s.viewCovered_sqdeg;
}

TEST(ViewCoverage, OneViewIsItsSolidAngle) {
  // 60 by 46.8 degrees: 4 asin(sin 30 sin 23.4) sr = 2625 square degrees; the
  // 1-degree cells its edges cut count whole (about 210 cells of them).
  const double half_v = std::atan(240.0 / (320.0 / std::tan(features::degToRad(30))));
  const double exact = features::radToDeg(features::radToDeg(
      4 * std::asin(std::sin(features::degToRad(30)) * std::sin(half_v))));
  const double one = coveredAfter({Orientation::fromDegrees(0, 0)});
  EXPECT_GT(one, exact);
  EXPECT_LT(one, exact + 260);
  // The same view again covers nothing new.
  EXPECT_NEAR(coveredAfter({Orientation::fromDegrees(0, 0), Orientation::fromDegrees(0, 0)}), one,
              1e-9);
}

TEST(ViewCoverage, AFullTurnCoversTheBandOfItsVerticalField) {
  std::vector<Orientation> turn;
  for (int yaw = 0; yaw < 360; yaw += 10) turn.push_back(Orientation::fromDegrees(yaw, 0));
  // The band within +-23.4 degrees of the horizon: 360 * (2 sin 23.4 deg) rad.
  const double half_v = std::atan(240.0 / (320.0 / std::tan(features::degToRad(30))));
  const double band = 360.0 * features::radToDeg(2 * std::sin(half_v));
  const double covered = coveredAfter(turn);
  EXPECT_GT(covered, band);
  EXPECT_LT(covered, band * 1.06);  // the two rows of cells its edges cut
  // Twice round covers it once.
  std::vector<Orientation> twice = turn;
  twice.insert(twice.end(), turn.begin(), turn.end());
  EXPECT_NEAR(coveredAfter(twice), covered, 1e-9);
}

}  // namespace
}  // namespace microsnap::app
