// The y range of the window's plots, without ImGui so it is unit-tested: from
// 0 to a little above the largest value shown, so the scale written beside a
// plot ("0 deg" .. "120 deg") is the one its line is drawn on.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace microsnap::ui {

// 10% above the largest finite value (NaN marks "none"), and at least 1.1 x
// `floor`, so a flat or empty history still has a scale.
inline float plotTop(const std::vector<float>& values, float floor) {
  float m = floor;
  for (float x : values) {
    if (std::isfinite(x)) m = std::max(m, x);
  }
  return m * 1.1f;
}

}  // namespace microsnap::ui
