#include "hessian_row.h"

namespace microsnap::features {

RowKernel RowKernel::of(const HessianFilter& f, std::ptrdiff_t stride) {
  RowKernel k{};
  const Box* boxes[8] = {&f.xxOuter, &f.xxInner, &f.yyOuter, &f.yyInner,
                         &f.xyA,     &f.xyD,     &f.xyB,     &f.xyC};
  for (int i = 0; i < 8; ++i) {
    const Box& b = *boxes[i];
    const std::ptrdiff_t top = b.y0 * stride;
    const std::ptrdiff_t bottom = (b.y1 + 1) * stride;
    k.corner[4 * i + 0] = top + b.x0;
    k.corner[4 * i + 1] = top + b.x1 + 1;
    k.corner[4 * i + 2] = bottom + b.x0;
    k.corner[4 * i + 3] = bottom + b.x1 + 1;
  }
  k.normalisation = f.normalisation();
  return k;
}

namespace {

// Written so that the compiler vectorises over j: the 32 offsets are loop
// invariants, each box sum is four loads from one pointer, and the uint32
// arithmetic wraps exactly like the modular table.  kStep = 0 means "use
// `step`" (a strided gather); 1 and 2 give the compiler a known stride.
template <int kStep>
[[gnu::always_inline]] inline void rowLoop(const std::uint32_t* __restrict centreRow,
                                           const RowKernel& k, int j0, int j1, int step,
                                           float* __restrict out) {
  std::ptrdiff_t c[32];
  for (int i = 0; i < 32; ++i) c[i] = k.corner[i];
  const float inv = k.normalisation;
  const float w2 = kDxyWeight * kDxyWeight;
  const int s = kStep != 0 ? kStep : step;
  for (int j = j0; j < j1; ++j) {
    const std::uint32_t* p = centreRow + static_cast<std::ptrdiff_t>(j) * s;
    auto box = [p, &c](int b) {
      return static_cast<float>(
          static_cast<std::int32_t>(p[c[4 * b + 3]] - p[c[4 * b + 1]] - p[c[4 * b + 2]] +
                                    p[c[4 * b + 0]]));
    };
    const float dxx = (box(0) - 3.0f * box(1)) * inv;
    const float dyy = (box(2) - 3.0f * box(3)) * inv;
    const float dxy = (box(4) + box(5) - box(6) - box(7)) * inv;
    out[j] = dxx * dyy - w2 * dxy * dxy;
  }
}

}  // namespace

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(MICROSNAP_NO_CLONES)
#define MICROSNAP_CPU_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define MICROSNAP_CPU_CLONES
#endif

MICROSNAP_CPU_CLONES
void hessianDeterminantRow(const std::uint32_t* centreRow, const RowKernel& k, int j0, int j1,
                           int step, float* out) {
  switch (step) {
    case 1:
      rowLoop<1>(centreRow, k, j0, j1, step, out);
      break;
    case 2:
      rowLoop<2>(centreRow, k, j0, j1, step, out);
      break;
    default:
      rowLoop<0>(centreRow, k, j0, j1, step, out);
      break;
  }
}

}  // namespace microsnap::features
