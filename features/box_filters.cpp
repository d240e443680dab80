#include "box_filters.h"

#include <stdexcept>
#include <string>

namespace microsnap::features {

HessianFilter HessianFilter::ofSize(int size) {
  if (size < 9 || size % 2 == 0 || size % 3 != 0) {
    throw std::invalid_argument("HessianFilter: size " + std::to_string(size) +
                                " is not an odd multiple of 3 of at least 9");
  }
  const int l = size / 3;  // odd, since size is odd
  const int half = (size - 1) / 2;
  const int lobeHalf = (l - 1) / 2;
  HessianFilter f{};
  f.size = size;
  f.xxOuter = {-half, -(l - 1), half, l - 1};
  f.xxInner = {-lobeHalf, -(l - 1), lobeHalf, l - 1};
  f.yyOuter = {-(l - 1), -half, l - 1, half};
  f.yyInner = {-(l - 1), -lobeHalf, l - 1, lobeHalf};
  f.xyA = {-l, -l, -1, -1};
  f.xyB = {1, -l, l, -1};
  f.xyC = {-l, 1, -1, l};
  f.xyD = {1, 1, l, l};
  return f;
}

HessianResponse hessianAt(const std::uint32_t* table, std::ptrdiff_t stride, int cx, int cy,
                          const HessianFilter& f) {
  auto sum = [&](const Box& b) { return static_cast<float>(boxSum(table, stride, cx, cy, b)); };
  const float inv = f.normalisation();
  const float dxx = (sum(f.xxOuter) - 3.0f * sum(f.xxInner)) * inv;
  const float dyy = (sum(f.yyOuter) - 3.0f * sum(f.yyInner)) * inv;
  const float dxy = (sum(f.xyA) + sum(f.xyD) - sum(f.xyB) - sum(f.xyC)) * inv;
  return {dxx, dyy, dxy};
}

}  // namespace microsnap::features
