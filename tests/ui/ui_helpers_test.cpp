// The window's pure helpers, without a window: the Route panel's words and
// arrow (positive yaw is a turn to the right, positive pitch up; on screen +x
// is right, +y down), the Graph panel's geometry across the +-180 seam, its
// azimuth labels, and the plots' scale.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "ui/graph_geometry.h"
#include "ui/plot_scale.h"
#include "ui/route_guidance.h"
#include "ui/snapshot.h"

namespace microsnap::ui {
namespace {

TEST(RouteGuidance, NegativeYawIsALeftTurnAndItsArrowPointsLeft) {
  // The pivot's route back to a node near the start, at 135 deg turned.
  const RouteGuidance g = routeGuidance(-74.9, 0.3);
  EXPECT_STREQ(g.turn, "left");
  EXPECT_STREQ(g.tilt, "up");
  EXPECT_EQ(g.text, "turn left 74.9 deg, up 0.3 deg");
  EXPECT_LT(g.arrowX, -0.99f);
  EXPECT_LT(g.arrowY, 0.0f) << "up is -y on screen";
}

TEST(RouteGuidance, PositiveYawIsARightTurnAndDownIsPlusY) {
  const RouteGuidance g = routeGuidance(30.0, -40.0);
  EXPECT_STREQ(g.turn, "right");
  EXPECT_STREQ(g.tilt, "down");
  EXPECT_EQ(g.text, "turn right 30.0 deg, down 40.0 deg");
  EXPECT_NEAR(g.arrowX, 0.6f, 1e-6f);
  EXPECT_NEAR(g.arrowY, 0.8f, 1e-6f);
}

TEST(RouteGuidance, TheArrowIsAUnitVectorAlongTheRotation) {
  for (const auto& [yaw, pitch] : std::vector<std::pair<double, double>>{
           {-240, 5}, {120, -3}, {0.5, 0}, {0, 12}, {-1e-3, -1e-3}}) {
    const RouteGuidance g = routeGuidance(yaw, pitch);
    EXPECT_NEAR(std::hypot(g.arrowX, g.arrowY), 1.0f, 1e-5f) << yaw << ", " << pitch;
    const bool right = yaw > 0, up = pitch > 0;
    EXPECT_EQ(g.arrowX > 0, right) << yaw;
    EXPECT_EQ(g.arrowY < 0, up) << pitch;
    EXPECT_STREQ(g.turn, yaw >= 0 ? "right" : "left");
  }
}

TEST(RouteGuidance, NothingToTurnHasNoArrow) {
  const RouteGuidance g = routeGuidance(0, 0);
  EXPECT_EQ(g.arrowX, 0.0f);
  EXPECT_EQ(g.arrowY, 0.0f);
  EXPECT_EQ(g.text, "turn right 0.0 deg, up 0.0 deg");
}

// The segments forEachSegmentCopy draws, as (az0, az1) pairs.
std::vector<std::pair<float, float>> segmentCopies(float az0, float az1, AzSpan span) {
  std::vector<std::pair<float, float>> out;
  forEachSegmentCopy(AzEl{az0, 0}, AzEl{az1, 0}, span,
                     [&](const AzEl& a, const AzEl& b) { out.emplace_back(a.az_deg, b.az_deg); });
  return out;
}

TEST(GraphGeometry, ASegmentAcrossTheSeamIsTheShortWayAtEveryCopyOnTheCanvas) {
  // The fitted canvas: 380 deg centred at 0.  170 -> -170 is 20 deg across
  // the seam, and both of its copies reach into the canvas.
  const auto copies = segmentCopies(170, -170, {-190, 190});
  ASSERT_EQ(copies.size(), 2u);
  for (const auto& [a, b] : copies) EXPECT_FLOAT_EQ(b - a, 20.0f);
  EXPECT_FLOAT_EQ(copies[0].first, -190.0f);  // the left edge's copy
  EXPECT_FLOAT_EQ(copies[1].first, 170.0f);   // the right edge's copy
}

TEST(GraphGeometry, ZoomedOutEveryCopyIsDrawn) {
  // 1200 deg of canvas: the segment appears about 1200 / 360 times.
  const auto copies = segmentCopies(170, -170, {-600, 600});
  ASSERT_EQ(copies.size(), 4u);
  for (std::size_t i = 0; i < copies.size(); ++i) {
    EXPECT_FLOAT_EQ(copies[i].second - copies[i].first, 20.0f);
    if (i > 0) {
      EXPECT_FLOAT_EQ(copies[i].first - copies[i - 1].first, 360.0f);
    }
    EXPECT_TRUE(copies[i].second >= -600 && copies[i].first <= 600);
  }
}

TEST(GraphGeometry, ASegmentAwayFromTheSeamIsDrawnOnceWhereItIs) {
  const auto copies = segmentCopies(-30, 40, {-190, 190});
  ASSERT_EQ(copies.size(), 1u);
  EXPECT_FLOAT_EQ(copies[0].first, -30.0f);
  EXPECT_FLOAT_EQ(copies[0].second, 40.0f);
}

TEST(GraphGeometry, TheOutlineOfAViewAt180AppearsOnBothEdges) {
  // A 60-deg wide view centred at 180, its corners as the snapshot has them
  // (azimuths in (-180, 180]).
  const std::vector<AzEl> outline = {{150, 20}, {-150, 20}, {-150, -20}, {150, -20}};
  std::vector<std::vector<AzEl>> copies;
  forEachOutlineCopy(outline, AzSpan{-190, 190},
                     [&](const std::vector<AzEl>& c) { copies.push_back(c); });
  ASSERT_EQ(copies.size(), 2u);
  for (const auto& c : copies) {
    ASSERT_EQ(c.size(), outline.size());
    for (std::size_t i = 1; i < c.size(); ++i) {
      EXPECT_LE(std::abs(c[i].az_deg - c[i - 1].az_deg), 60.0f) << "continuous across the seam";
    }
  }
  auto extent = [](const std::vector<AzEl>& c) {
    float lo = c[0].az_deg, hi = lo;
    for (const AzEl& p : c) lo = std::min(lo, p.az_deg), hi = std::max(hi, p.az_deg);
    return std::make_pair(lo, hi);
  };
  const auto left = extent(copies[0]), right = extent(copies[1]);
  EXPECT_FLOAT_EQ(left.first, -210.0f);  // reaches in over the left edge
  EXPECT_FLOAT_EQ(left.second, -150.0f);
  EXPECT_FLOAT_EQ(right.first, 150.0f);  // and over the right edge
  EXPECT_FLOAT_EQ(right.second, 210.0f);
}

TEST(GraphGeometry, AnOutlineInTheMiddleIsDrawnOnce) {
  const std::vector<AzEl> outline = {{-30, 20}, {30, 20}, {30, -20}, {-30, -20}};
  int copies = 0;
  forEachOutlineCopy(outline, AzSpan{-190, 190}, [&](const std::vector<AzEl>&) { ++copies; });
  EXPECT_EQ(copies, 1);
}

TEST(GraphGeometry, APointNearTheSeamAppearsAtEachCopyOnTheCanvas) {
  std::vector<float> offsets;
  forEachCopy(175, 175, AzSpan{-190, 190}, [&](float k) { offsets.push_back(k); });
  EXPECT_EQ(offsets, (std::vector<float>{-360, 0}));  // at -185 and at 175
  offsets.clear();
  forEachCopy(90, 90, AzSpan{-190, 190}, [&](float k) { offsets.push_back(k); });
  EXPECT_EQ(offsets, (std::vector<float>{0}));
}

TEST(GraphGeometry, UnwrapNearPicksTheNearestCopy) {
  EXPECT_FLOAT_EQ(unwrapNear(-170, 170), 190);
  EXPECT_FLOAT_EQ(unwrapNear(170, -170), -190);
  EXPECT_FLOAT_EQ(unwrapNear(10, 700), 730);
  EXPECT_FLOAT_EQ(unwrapNear(10, 0), 10);
}

TEST(GraphGeometry, TheSeamsLabelsReadMinus180OnTheLeftAnd180OnTheRight) {
  EXPECT_EQ(azimuthLabel(-180), "-180");
  EXPECT_EQ(azimuthLabel(180), "180");
  EXPECT_EQ(azimuthLabel(-540), "-180");
  EXPECT_EQ(azimuthLabel(540), "180");
  EXPECT_EQ(azimuthLabel(0), "0");
  EXPECT_EQ(azimuthLabel(-150), "-150");
  EXPECT_EQ(azimuthLabel(210), "-150");  // past the seam on the right: the bearing it stands for
  EXPECT_EQ(azimuthLabel(-210), "150");
  EXPECT_EQ(azimuthLabel(360), "0");
  for (int az = -720; az <= 720; az += 30) {
    EXPECT_EQ(azimuthLabel(az).find("\xe2"), std::string::npos) << "ASCII only: " << az;
  }
}

// The window's words for places carry the numbers the frame lines carry.
TEST(PlaceWords, OnePlaceAndNoDoorSayNothing) {
  EXPECT_EQ(placeLine(0, 1), "");
  EXPECT_EQ(placeLine(0, 2), "in place 0, one of 2 places");
  EXPECT_EQ(placeLine(3, 4), "in place 3, one of 4 places");
  EXPECT_EQ(doorsLine(0), "");
  EXPECT_EQ(doorsLine(1), "through 1 door, into another place");
  EXPECT_EQ(doorsLine(2), "through 2 doors, into another place");
}

TEST(PlotScale, TheTopIsAboveEveryValueShownAndIgnoresNoRoute) {
  const float nan = std::nanf("");
  const std::vector<float> v = {nan, 20, 75.5f, nan, 40};
  const float top = plotTop(v, 10);
  EXPECT_GE(top, 75.5f);
  EXPECT_FLOAT_EQ(top, 75.5f * 1.1f);
  EXPECT_FLOAT_EQ(plotTop({nan, nan}, 10), 11.0f);  // no route yet: the floor's scale
  EXPECT_FLOAT_EQ(plotTop({}, 10), 11.0f);
}

}  // namespace
}  // namespace microsnap::ui
