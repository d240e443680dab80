// The Graph panel's geometry on its azimuth/elevation canvas, without ImGui so
// it is unit-tested.  Azimuths wrap at +-180, but the canvas is a strip of
// "canvas azimuths" that may show more than 360 deg (zoomed out), so a
// bearing appears at every copy az + 360 k inside it, and a segment between
// two bearings is the short way round: its far end is unwrapped next to its
// near end (170 to -170 is 20 deg across the seam, not 340 back), then drawn
// at every copy that reaches into the canvas.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace microsnap::ui {

struct AzEl {
  float az_deg = 0, el_deg = 0;
};

// The canvas azimuths the Graph panel shows, left edge to right edge.
struct AzSpan {
  float lo_deg = -180, hi_deg = 180;
  [[nodiscard]] float centre_deg() const { return 0.5f * (lo_deg + hi_deg); }
};

// The copy of `az_deg` (az + 360 k) nearest `ref_deg`.
inline float unwrapNear(float az_deg, float ref_deg) {
  return az_deg + 360.0f * std::round((ref_deg - az_deg) / 360.0f);
}

// Calls f(offset_deg) for every 360 k that moves [lo_deg, hi_deg] (canvas
// azimuths) to where it intersects `span`.
template <typename F>
void forEachCopy(float lo_deg, float hi_deg, const AzSpan& span, F&& f) {
  const int first = static_cast<int>(std::ceil((span.lo_deg - hi_deg) / 360.0f));
  const int last = static_cast<int>(std::floor((span.hi_deg - lo_deg) / 360.0f));
  for (int k = first; k <= last; ++k) f(360.0f * static_cast<float>(k));
}

// The segment from a to b the short way round, at every copy in `span`:
// f(a', b') with canvas azimuths, |a'.az - b'.az| <= 180.
template <typename F>
void forEachSegmentCopy(AzEl a, AzEl b, const AzSpan& span, F&& f) {
  a.az_deg = unwrapNear(a.az_deg, span.centre_deg());
  b.az_deg = unwrapNear(b.az_deg, a.az_deg);
  forEachCopy(std::min(a.az_deg, b.az_deg), std::max(a.az_deg, b.az_deg), span, [&](float k) {
    f(AzEl{a.az_deg + k, a.el_deg}, AzEl{b.az_deg + k, b.el_deg});
  });
}

// A closed outline (the view's footprint) made continuous across the seam:
// each vertex next to the one before it, the first nearest the span's centre.
inline std::vector<AzEl> unwrapOutline(const std::vector<AzEl>& outline, const AzSpan& span) {
  std::vector<AzEl> out;
  out.reserve(outline.size());
  float previous = span.centre_deg();
  for (const AzEl& p : outline) {
    out.push_back({unwrapNear(p.az_deg, previous), p.el_deg});
    previous = out.back().az_deg;
  }
  return out;
}

// The outline at every copy that reaches into `span`: f(vertices) per copy.
template <typename F>
void forEachOutlineCopy(const std::vector<AzEl>& outline, const AzSpan& span, F&& f) {
  if (outline.empty()) return;
  const std::vector<AzEl> base = unwrapOutline(outline, span);
  float lo = base.front().az_deg, hi = lo;
  for (const AzEl& p : base) {
    lo = std::min(lo, p.az_deg);
    hi = std::max(hi, p.az_deg);
  }
  forEachCopy(lo, hi, span, [&](float k) {
    std::vector<AzEl> copy = base;
    for (AzEl& p : copy) p.az_deg += k;
    f(copy);
  });
}

// The label of the grid line at canvas azimuth `az_deg` (a whole number of
// degrees): the bearing it stands for, in (-180, 180), and the seam by the
// side it is on: "-180" at -180 (and -540 ...), "180" at 180 (and 540 ...),
// so the left edge of the central copy reads -180 and the right edge 180.
// ASCII '-': ImGui's default font has no U+2212.
inline std::string azimuthLabel(int az_deg) {
  int wrapped = ((az_deg % 360) + 360) % 360;  // [0, 360)
  if (wrapped > 180) wrapped -= 360;           // (-180, 180]
  if (wrapped == 180 && az_deg < 0) wrapped = -180;
  char text[16];
  std::snprintf(text, sizeof text, "%d", wrapped);
  return text;
}

}  // namespace microsnap::ui
