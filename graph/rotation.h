// Rotations between bearings, as the view graph's arcs carry them.
#pragma once

#include <cmath>

#include "features/camera_model.h"

namespace microsnap::graph {

// Wraps an angle in degrees into [-180, 180).
inline double wrap180(double deg) {
  double w = std::fmod(deg + 180.0, 360.0);
  if (w < 0.0) w += 360.0;
  return w - 180.0;
}

// The rotation that turns the camera from one bearing to another: yaw (right
// positive) and pitch (up positive) in degrees, roll ignored.  As a 2-D vector
// these add along a path; their length is the arc length of the view graph.
struct Rotation2 {
  double dyaw_deg = 0.0;
  double dpitch_deg = 0.0;

  [[nodiscard]] double length_deg() const { return std::hypot(dyaw_deg, dpitch_deg); }
  [[nodiscard]] Rotation2 inverse() const { return {-dyaw_deg, -dpitch_deg}; }
  Rotation2& operator+=(const Rotation2& o) {
    dyaw_deg += o.dyaw_deg;
    dpitch_deg += o.dpitch_deg;
    return *this;
  }
  friend Rotation2 operator+(Rotation2 a, const Rotation2& b) { return a += b; }
};

// From bearing a to bearing b, yaw wrapped to [-180, 180).
inline Rotation2 rotationBetween(const features::Bearing& a, const features::Bearing& b) {
  return {wrap180(features::radToDeg(b.azimuth_rad - a.azimuth_rad)),
          features::radToDeg(b.elevation_rad - a.elevation_rad)};
}

// A bearing in degrees, for code that reads many bearings and should not
// convert each time (the route heuristic).
struct BearingDeg {
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
};

inline BearingDeg degreesOf(const features::Bearing& b) {
  return {features::radToDeg(b.azimuth_rad), features::radToDeg(b.elevation_rad)};
}

// The same metric on bearings (a flat cylinder: wrapped yaw, pitch), degrees.
inline double bearingDistance_deg(const features::Bearing& a, const features::Bearing& b) {
  return rotationBetween(a, b).length_deg();
}

// Whether bearingDistance_deg(a, b) <= radius_deg, decided as that decides
// it, but without its wrap (fmod) and hypot where a plain sum of squares is
// clear of the radius by far more than either rounds (1e-6 degrees: their
// rounding is below 1e-10).  For loops over many nodes.
inline bool bearingWithin_deg(const features::Bearing& a, const features::Bearing& b,
                              double radius_deg) {
  constexpr double kClear_deg = 1e-6;
  if (radius_deg > 1e-3) {
    double dyaw = features::radToDeg(b.azimuth_rad - a.azimuth_rad);
    dyaw -= 360.0 * std::nearbyint(dyaw / 360.0);
    const double dpitch = features::radToDeg(b.elevation_rad - a.elevation_rad);
    const double d2 = dyaw * dyaw + dpitch * dpitch;
    const double inner = radius_deg - kClear_deg, outer = radius_deg + kClear_deg;
    if (d2 < inner * inner) return true;
    if (d2 > outer * outer) return false;
  }
  return bearingDistance_deg(a, b) <= radius_deg;
}

}  // namespace microsnap::graph
