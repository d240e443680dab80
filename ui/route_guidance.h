// What the Route panel tells the user to do with a route's net rotation: the
// words ("turn left 74.9 deg, up 0.3 deg") and the arrow on screen.  One pure
// function, so the panel draws and the state JSON exports the same thing, and
// a test holds both to the project's convention (graph/rotation.h): positive
// yaw is a turn to the RIGHT, positive pitch is UP; on screen +x is right and
// +y is down.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace microsnap::ui {

struct RouteGuidance {
  const char* turn = "right";  // "right" (dyaw >= 0) or "left"
  const char* tilt = "up";     // "up" (dpitch >= 0) or "down"
  std::string text;            // "turn left 74.9 deg, up 0.3 deg"
  // The arrow's direction on screen, unit length: +x right, +y down; (0, 0)
  // when there is nothing to turn.
  float arrowX = 0, arrowY = 0;
};

inline RouteGuidance routeGuidance(double dyaw_deg, double dpitch_deg) {
  RouteGuidance g;
  g.turn = dyaw_deg >= 0 ? "right" : "left";
  g.tilt = dpitch_deg >= 0 ? "up" : "down";
  char text[96];
  std::snprintf(text, sizeof text, "turn %s %.1f deg, %s %.1f deg", g.turn, std::abs(dyaw_deg),
                g.tilt, std::abs(dpitch_deg));
  g.text = text;
  const double length = std::hypot(dyaw_deg, dpitch_deg);
  if (length > 0) {
    g.arrowX = static_cast<float>(dyaw_deg / length);     // right is +x
    g.arrowY = static_cast<float>(-dpitch_deg / length);  // up is -y
  }
  return g;
}

}  // namespace microsnap::ui
