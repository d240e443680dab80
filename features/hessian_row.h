// The hot loop of U-SURF detection: determinant of the Hessian for one row of
// sampled positions of one filter size.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "box_filters.h"
#include "integral_image.h"

namespace microsnap::features {

// The summed-area table as the row kernel reads it.  An octave sampled every
// `step` pixels reads columns j*step + dx; to keep those reads contiguous in j
// the table is split into `step` planes, plane q holding columns q, q + step,
// q + 2 step, ... of every row.  For step 1 the layout is the table itself.
class SampledTable {
 public:
  // Lays out `integral` for sampling step `step` (>= 1), reusing storage.
  void assign(const IntegralImage& integral, int step);

  // Element (row y, grid column j) of plane 0, i.e. table(y, j * step).
  [[nodiscard]] const std::uint32_t* at(int y, int j) const {
    return base_ + static_cast<std::ptrdiff_t>(y) * rowStride_ + j;
  }
  // Offset from at(y, j) to table(y + dy, j * step + dx).
  [[nodiscard]] std::ptrdiff_t offset(int dx, int dy) const;

 private:
  const std::uint32_t* base_ = nullptr;
  std::ptrdiff_t rowStride_ = 0;
  std::ptrdiff_t planeSize_ = 0;
  int step_ = 1;
  std::vector<std::uint32_t> planes_;
};

// A filter's 32 box corners as offsets from the centre in a SampledTable, so
// that a row is evaluated with one pointer per position.
struct RowKernel {
  // Order per box: top-left, top-right, bottom-left, bottom-right; boxes in the
  // order xxOuter, xxInner, yyOuter, yyInner, xyA, xyD, xyB, xyC.
  std::array<std::ptrdiff_t, 32> corner;
  float normalisation;

  static RowKernel of(const HessianFilter& f, const SampledTable& table);
};

// out[j] = det(H) at grid positions j in [j0, j1) of the row starting at
// `centreRow` = table.at(y, 0).  The caller guarantees that every filter
// position lies inside the image.  Picks an AVX-512/AVX2 clone at run time
// where the CPU has one (x86-64 with GCC), plain code otherwise.
void hessianDeterminantRow(const std::uint32_t* centreRow, const RowKernel& k, int j0, int j1,
                           float* out);

}  // namespace microsnap::features
