// The window's pure helpers, without a window: the Route panel's words and
// arrow (positive yaw is a turn to the right, positive pitch up; on screen +x
// is right, +y down).
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "ui/route_guidance.h"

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
    EXPECT_EQ(g.arrowX > 0, yaw > 0) << yaw;
    EXPECT_EQ(g.arrowY < 0, pitch > 0) << pitch;
    EXPECT_STREQ(g.turn, yaw >= 0 ? "right" : "left");
  }
}

TEST(RouteGuidance, NothingToTurnHasNoArrow) {
  const RouteGuidance g = routeGuidance(0, 0);
  EXPECT_EQ(g.arrowX, 0.0f);
  EXPECT_EQ(g.arrowY, 0.0f);
  EXPECT_EQ(g.text, "turn right 0.0 deg, up 0.0 deg");
}

}  // namespace
}  // namespace microsnap::ui
