// The hot loop of U-SURF detection: determinant of the Hessian for one row of
// sampled positions of one filter size.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "box_filters.h"

namespace microsnap::features {

// A filter's 32 box corners as offsets into the summed-area table relative to
// the centre pixel, so that a row is evaluated with one pointer per position.
struct RowKernel {
  // Order per box: top-left, top-right, bottom-left, bottom-right; boxes in the
  // order xxOuter, xxInner, yyOuter, yyInner, xyA, xyD, xyB, xyC.
  std::array<std::ptrdiff_t, 32> corner;
  float normalisation;

  static RowKernel of(const HessianFilter& f, std::ptrdiff_t stride);
};

// out[j] = det(H) at centre (x0 + j*step, y) for j in [j0, j1), where
// `centreRow` points at table(y, x0).  The caller guarantees that every filter
// position lies inside the image.  Picks an AVX-512/AVX2 clone at run time
// where the CPU has one (x86-64 with GCC), plain code otherwise.
void hessianDeterminantRow(const std::uint32_t* centreRow, const RowKernel& k, int j0, int j1,
                           int step, float* out);

}  // namespace microsnap::features
