// Box sums over a summed-area table and the box-filter approximations of the
// second-order Gaussian derivatives used by SURF (Bay et al. 2008, fig. 1).
#pragma once

#include <cstddef>
#include <cstdint>

namespace microsnap::features {

// A rectangle of pixels given by inclusive offsets from a filter's centre pixel.
struct Box {
  int x0, y0, x1, y1;
  [[nodiscard]] int area() const { return (x1 - x0 + 1) * (y1 - y0 + 1); }
};

// Sum of the pixels of `b` around centre (cx, cy) in a summed-area table with
// one leading row and column of zeros (see IntegralImage): table(y, x) holds the
// sum of img[0..y)[0..x).  `stride` is the table's row length in elements.
// The table is modular (uint32): the difference is exact for any box of fewer
// than 2^31 / 255 pixels, whatever the size of the image.
inline std::int32_t boxSum(const std::uint32_t* table, std::ptrdiff_t stride, int cx, int cy,
                           const Box& b) {
  const std::uint32_t* top = table + static_cast<std::ptrdiff_t>(cy + b.y0) * stride;
  const std::uint32_t* bottom = table + static_cast<std::ptrdiff_t>(cy + b.y1 + 1) * stride;
  const int left = cx + b.x0;
  const int right = cx + b.x1 + 1;
  return static_cast<std::int32_t>(bottom[right] - bottom[left] - top[right] + top[left]);
}

// Scale of our responses.  OpenCV's SURF divides each box of a filter by that
// box's own area (15 pixels for a Dxx lobe of the 9x9 filter), Bay et al.
// divide the whole filter by its area (81); the two differ by a factor that
// drifts with the filter size, so OpenCV's responses do not compare exactly
// across scales.  We keep Bay's normalisation and multiply by 81/15, which
// makes det(H) -- and so hessianThreshold -- equal to OpenCV's at the first
// filter size: a threshold of 1000 means here what it means in OpenCV.
inline constexpr float kOpenCvResponseScale = 81.0f / 15.0f;

// The three box filters of one scale, L x L pixels with L = 9, 15, 21, ...
// (odd and divisible by 3).  With lobe l = L/3:
//   Dxx = sum(xxOuter) - 3 sum(xxInner): lobes +1, -2, +1 side by side in x,
//         each l wide and 2l-1 tall;
//   Dyy = the same turned by 90 degrees;
//   Dxy = sum(xyA) + sum(xyD) - sum(xyB) - sum(xyC): four l x l quadrants
//         separated by a one-pixel cross through the centre.
struct HessianFilter {
  int size;  // L
  Box xxOuter, xxInner, yyOuter, yyInner;
  Box xyA, xyB, xyC, xyD;  // top-left, top-right, bottom-left, bottom-right

  [[nodiscard]] int half() const { return (size - 1) / 2; }
  // Factor applied to the raw box sums: 1 / area, as Bay et al. normalise, so
  // that responses compare across filter sizes; times kOpenCvResponseScale.
  [[nodiscard]] float normalisation() const {
    return kOpenCvResponseScale / (static_cast<float>(size) * static_cast<float>(size));
  }

  // Throws std::invalid_argument unless size is odd, a multiple of 3 and >= 9.
  static HessianFilter ofSize(int size);
};

// Weight of Dxy in the determinant: det = Dxx*Dyy - (0.9*Dxy)^2.
inline constexpr float kDxyWeight = 0.9f;

// Filter responses at one position, each normalised by the filter area.
struct HessianResponse {
  float dxx, dyy, dxy;
  [[nodiscard]] float determinant() const {
    return dxx * dyy - (kDxyWeight * dxy) * (kDxyWeight * dxy);
  }
  [[nodiscard]] float trace() const { return dxx + dyy; }
};

// Responses of `f` centred at pixel (cx, cy); the filter must lie inside the image.
HessianResponse hessianAt(const std::uint32_t* table, std::ptrdiff_t stride, int cx, int cy,
                          const HessianFilter& f);

}  // namespace microsnap::features
