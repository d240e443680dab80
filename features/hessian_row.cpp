#include "hessian_row.h"

#include "cpu_dispatch.h"

namespace microsnap::features {

namespace {

// Floor division for a positive divisor.
int floorDiv(int a, int b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// Splits one table row into `step` planes: dst[q][k] = src[k * step + q].
// kStep > 0 lets the compiler turn the inner loop into shuffles.
template <int kStep>
void deinterleaveRow(const std::uint32_t* src, int cols, int step, std::uint32_t* dst,
                     std::ptrdiff_t planeSize) {
  const int s = kStep > 0 ? kStep : step;
  const int whole = cols / s;
  for (int k = 0; k < whole; ++k) {
    for (int q = 0; q < s; ++q) dst[q * planeSize + k] = src[k * s + q];
  }
  for (int x = whole * s; x < cols; ++x) dst[(x - whole * s) * planeSize + whole] = src[x];
}

}  // namespace

void SampledTable::assign(const IntegralImage& integral, int step) {
  step_ = step;
  const int rows = integral.rows() + 1;
  const int cols = integral.cols() + 1;
  if (step == 1) {
    base_ = integral.data();
    rowStride_ = integral.stride();
    planeSize_ = 0;
    return;
  }
  rowStride_ = (cols + step - 1) / step;
  planeSize_ = rowStride_ * rows;
  // Entries past the last column of a plane are never read: no need to clear.
  planes_.resize(static_cast<std::size_t>(planeSize_) * step);
  for (int y = 0; y < rows; ++y) {
    const std::uint32_t* src = integral.data() + y * integral.stride();
    std::uint32_t* dst = planes_.data() + y * rowStride_;
    switch (step) {
      case 2:
        deinterleaveRow<2>(src, cols, step, dst, planeSize_);
        break;
      case 4:
        deinterleaveRow<4>(src, cols, step, dst, planeSize_);
        break;
      default:
        deinterleaveRow<0>(src, cols, step, dst, planeSize_);
        break;
    }
  }
  base_ = planes_.data();
}

std::ptrdiff_t SampledTable::offset(int dx, int dy) const {
  const int a = floorDiv(dx, step_);
  const int q = dx - a * step_;
  return q * planeSize_ + dy * rowStride_ + a;
}

RowKernel RowKernel::of(const HessianFilter& f, const SampledTable& table) {
  RowKernel k{};
  const Box* boxes[8] = {&f.xxOuter, &f.xxInner, &f.yyOuter, &f.yyInner,
                         &f.xyA,     &f.xyD,     &f.xyB,     &f.xyC};
  for (int i = 0; i < 8; ++i) {
    const Box& b = *boxes[i];
    k.corner[4 * i + 0] = table.offset(b.x0, b.y0);
    k.corner[4 * i + 1] = table.offset(b.x1 + 1, b.y0);
    k.corner[4 * i + 2] = table.offset(b.x0, b.y1 + 1);
    k.corner[4 * i + 3] = table.offset(b.x1 + 1, b.y1 + 1);
  }
  k.normalisation = f.normalisation();
  return k;
}

// Written so that the compiler vectorises over j: the 32 offsets are loop
// invariants, each box sum is four contiguous loads, and the uint32
// arithmetic wraps exactly like the modular table.
MICROSNAP_CPU_CLONES
void hessianDeterminantRow(const std::uint32_t* __restrict centreRow, const RowKernel& k, int j0,
                           int j1, float* __restrict out) {
  std::ptrdiff_t c[32];
  for (int i = 0; i < 32; ++i) c[i] = k.corner[i];
  const float n = k.normalisation;
  const float w2 = kDxyWeight * kDxyWeight;
  for (int j = j0; j < j1; ++j) {
    const std::uint32_t* p = centreRow + j;
    auto box = [p, &c](int b) {
      return static_cast<float>(static_cast<std::int32_t>(p[c[4 * b + 3]] - p[c[4 * b + 1]] -
                                                          p[c[4 * b + 2]] + p[c[4 * b + 0]]));
    };
    const float dxx = (box(0) - 3.0f * box(1)) * n;
    const float dyy = (box(2) - 3.0f * box(3)) * n;
    const float dxy = (box(4) + box(5) - box(6) - box(7)) * n;
    out[j] = dxx * dyy - w2 * dxy * dxy;
  }
}

}  // namespace microsnap::features
