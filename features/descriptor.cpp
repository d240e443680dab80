#include "descriptor.h"

#include <array>
#include <cmath>

#include "cpu_dispatch.h"
#include "detector.h"

namespace microsnap::features {

namespace {

constexpr int kSamples = 20;    // per side of the window: 4 sub-regions x 5 samples
constexpr float kSigma = 3.3f;  // Gaussian weight, in units of s

// Gaussian weights of the 20 x 20 samples, separable: w(u, v) = g(u) * g(v).
const std::array<float, kSamples>& gaussian1d() {
  static const std::array<float, kSamples> g = [] {
    std::array<float, kSamples> t{};
    for (int u = 0; u < kSamples; ++u) {
      const float d = static_cast<float>(u) - 9.5f;
      t[u] = std::exp(-d * d / (2.0f * kSigma * kSigma));
    }
    return t;
  }();
  return g;
}

// Weighted Haar responses of one row of 20 samples.  xs[u] is the left column
// of sample u's wavelet, r0 the table row at its top; h is the (even) side.
// With kChecked, a wavelet that would leave the image (inside[u] == 0) gives
// zero.  The table is modular like boxSum's.
template <bool kChecked>
void haarRow(const std::uint32_t* r0, std::ptrdiff_t stride, const int* __restrict xs,
             const std::uint8_t* __restrict inside, int h, const float* __restrict weight,
             float* __restrict dx, float* __restrict dy) {
  const int m = h / 2;
  const std::uint32_t* r1 = r0 + m * stride;
  const std::uint32_t* r2 = r0 + h * stride;
  for (int u = 0; u < kSamples; ++u) {
    if (kChecked && !inside[u]) {
      dx[u] = dy[u] = 0.0f;
      continue;
    }
    const int a = xs[u];
    const std::uint32_t t00 = r0[a], t0m = r0[a + m], t0h = r0[a + h];
    const std::uint32_t t10 = r1[a], t1h = r1[a + h];
    const std::uint32_t t20 = r2[a], t2m = r2[a + m], t2h = r2[a + h];
    // dx = right half - left half; dy = bottom half - top half.
    const auto x = static_cast<std::int32_t>(t2h - t0h - 2u * (t2m - t0m) + t20 - t00);
    const auto y = static_cast<std::int32_t>(t2h - 2u * t1h + t0h - t20 + 2u * t10 - t00);
    dx[u] = static_cast<float>(x) * weight[u];
    dy[u] = static_cast<float>(y) * weight[u];
  }
}

// Per-sample running sums over the five rows of one row of sub-regions: the
// four sums of the 64-d descriptor, or the eight of the 128-d one (sums of dx
// split by the sign of dy, sums of dy by the sign of dx).
struct ColumnSums {
  static constexpr int kMax = 8;
  alignas(64) float sum[kMax][kSamples];
};

MICROSNAP_CPU_CLONES
void accumulateRow(const float* __restrict dx, const float* __restrict dy, bool extended,
                   ColumnSums& c) {
  if (!extended) {
    for (int u = 0; u < kSamples; ++u) {
      c.sum[0][u] += dx[u];
      c.sum[1][u] += dy[u];
      c.sum[2][u] += std::abs(dx[u]);
      c.sum[3][u] += std::abs(dy[u]);
    }
    return;
  }
  for (int u = 0; u < kSamples; ++u) {
    const bool dyPos = dy[u] >= 0.0f, dxPos = dx[u] >= 0.0f;
    c.sum[0][u] += dyPos ? dx[u] : 0.0f;
    c.sum[1][u] += dyPos ? std::abs(dx[u]) : 0.0f;
    c.sum[2][u] += dyPos ? 0.0f : dx[u];
    c.sum[3][u] += dyPos ? 0.0f : std::abs(dx[u]);
    c.sum[4][u] += dxPos ? dy[u] : 0.0f;
    c.sum[5][u] += dxPos ? std::abs(dy[u]) : 0.0f;
    c.sum[6][u] += dxPos ? 0.0f : dy[u];
    c.sum[7][u] += dxPos ? 0.0f : std::abs(dy[u]);
  }
}

void describe(const IntegralImage& integral, const cv::KeyPoint& kp, bool extended, float* out) {
  const float s = scaleOfFilterSize(kp.size);
  const int h = std::max(2, 2 * static_cast<int>(std::lround(s)));
  const auto& g = gaussian1d();
  const int width = integral.cols();
  const int height = integral.rows();
  // Left column / top row of the wavelet of sample u (v).
  std::array<int, kSamples> xs{}, ys{};
  std::array<std::uint8_t, kSamples> colInside{};
  bool allColumnsInside = true;
  for (int u = 0; u < kSamples; ++u) {
    const float offset = (static_cast<float>(u) - 9.5f) * s - 0.5f * static_cast<float>(h - 1);
    xs[u] = static_cast<int>(std::floor(kp.pt.x + offset + 0.5f));
    ys[u] = static_cast<int>(std::floor(kp.pt.y + offset + 0.5f));
    colInside[u] = xs[u] >= 0 && xs[u] + h <= width;
    allColumnsInside = allColumnsInside && colInside[u];
  }
  const int values = extended ? 8 : 4;
  std::fill_n(out, descriptorLength(extended), 0.0f);
  ColumnSums sums{};
  std::array<float, kSamples> weight{}, dx{}, dy{};
  for (int v = 0; v < kSamples; ++v) {
    if (ys[v] >= 0 && ys[v] + h <= height) {  // otherwise the whole row lies outside
      for (int u = 0; u < kSamples; ++u) weight[u] = g[u] * g[v];
      const std::uint32_t* r0 = integral.data() + ys[v] * integral.stride();
      if (allColumnsInside) {
        haarRow<false>(r0, integral.stride(), xs.data(), nullptr, h, weight.data(), dx.data(),
                       dy.data());
      } else {
        haarRow<true>(r0, integral.stride(), xs.data(), colInside.data(), h, weight.data(),
                      dx.data(), dy.data());
      }
      accumulateRow(dx.data(), dy.data(), extended, sums);
    }
    if (v % 5 != 4) continue;
    // A row of four sub-regions is complete: fold each group of five columns.
    float* cells = out + (v / 5) * 4 * values;
    for (int cell = 0; cell < 4; ++cell) {
      for (int k = 0; k < values; ++k) {
        const float* col = sums.sum[k] + 5 * cell;
        cells[cell * values + k] = col[0] + col[1] + col[2] + col[3] + col[4];
      }
    }
    sums = ColumnSums{};
  }
  double norm2 = 0.0;
  const int length = descriptorLength(extended);
  for (int i = 0; i < length; ++i) norm2 += static_cast<double>(out[i]) * out[i];
  if (norm2 > 0.0) {
    const float inv = static_cast<float>(1.0 / std::sqrt(norm2));
    for (int i = 0; i < length; ++i) out[i] *= inv;
  }
}

}  // namespace

void computeUprightDescriptors(const IntegralImage& integral,
                               const std::vector<cv::KeyPoint>& keypoints, bool extended,
                               cv::Mat& descriptors) {
  descriptors.create(static_cast<int>(keypoints.size()), descriptorLength(extended), CV_32F);
  for (int i = 0; i < descriptors.rows; ++i) {
    describe(integral, keypoints[i], extended, descriptors.ptr<float>(i));
  }
}

}  // namespace microsnap::features
