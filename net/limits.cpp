#include "net/limits.h"

#include <cmath>
#include <cstdio>

namespace microsnap::net {

namespace {

std::string number(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// The focal length, pixels, that gives `side` pixels this field of view.
double focalFor(double side, double fov_deg) {
  constexpr double kPi = 3.14159265358979323846;
  return 0.5 * side / std::tan(0.5 * fov_deg * kPi / 180.0);
}

}  // namespace

std::string cameraProblem(double width, double height, double fx, double fy, double cx, double cy,
                          const std::array<double, 4>* distortion) {
  const double max = kMaxImageSide_px;
  for (const auto& [name, side] : {std::pair{"width", width}, std::pair{"height", height}}) {
    if (!(side >= 1 && side <= max) || side != std::floor(side)) {
      return std::string(name) + " " + number(side) + " is not a whole number of pixels in 1.." +
             number(max);
    }
  }
  struct Focal {
    const char* name;
    double f, side;
  };
  for (const Focal& f : {Focal{"fx", fx, width}, Focal{"fy", fy, height}}) {
    const double lo = focalFor(f.side, kMaxFieldOfView_deg);
    const double hi = focalFor(f.side, kMinFieldOfView_deg);
    if (!(f.f >= lo && f.f <= hi)) {
      return std::string(f.name) + " " + number(f.f) + " px is not a focal length for " +
             number(f.side) + " px (a field of view of " + number(kMinFieldOfView_deg) + ".." +
             number(kMaxFieldOfView_deg) + " deg needs " + number(lo) + ".." + number(hi) + " px)";
    }
  }
  if (!(fx / fy <= kMaxPixelAspect && fy / fx <= kMaxPixelAspect)) {
    return "fx/fy " + number(fx / fy) + " is not a pixel aspect within 1/" +
           number(kMaxPixelAspect) + ".." + number(kMaxPixelAspect);
  }
  struct Centre {
    const char* name;
    double c, side;
  };
  for (const Centre& c : {Centre{"cx", cx, width}, Centre{"cy", cy, height}}) {
    if (!(c.c >= -0.5 * c.side && c.c <= 1.5 * c.side)) {
      return std::string(c.name) + " " + number(c.c) + " px is not a principal point for " +
             number(c.side) + " px (" + number(-0.5 * c.side) + ".." + number(1.5 * c.side) + ")";
    }
  }
  if (distortion) {
    static constexpr const char* kNames[] = {"k1", "k2", "p1", "p2"};
    for (int i = 0; i < 4; ++i) {
      const double bound = i < 2 ? kMaxRadial : kMaxTangential;
      const double v = (*distortion)[static_cast<std::size_t>(i)];
      if (!(std::abs(v) <= bound)) {
        return std::string("distortion ") + kNames[i] + " " + number(v) + " is not within +-" +
               number(bound);
      }
    }
  }
  return {};
}

std::string rateProblem(double rate_hz, double max_hz) {
  if (!(rate_hz >= kMinRate_hz && rate_hz <= max_hz)) {
    return "rate " + number(rate_hz) + " Hz is not in " + number(kMinRate_hz) + ".." +
           number(max_hz);
  }
  return {};
}

}  // namespace microsnap::net
