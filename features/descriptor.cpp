#include "descriptor.h"

#include <array>
#include <cmath>

#include "detector.h"

namespace microsnap::features {

namespace {

constexpr int kSamples = 20;  // per side of the window: 4 sub-regions x 5 samples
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

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(MICROSNAP_NO_CLONES)
#define MICROSNAP_CPU_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define MICROSNAP_CPU_CLONES
#endif

// Weighted Haar responses of one row of 20 samples.  xs[u] is the left column
// of sample u's wavelet, r0 the table row at its top; h is the (even) side.
// A wavelet that would leave the image (inside[u] == 0) gives zero.  The
// loop over u vectorises with gathers; the table is modular like boxSum's.
MICROSNAP_CPU_CLONES
void haarRow(const std::uint32_t* r0, std::ptrdiff_t stride, const int* __restrict xs,
             const std::uint8_t* __restrict inside, int h, const float* __restrict weight,
             float* __restrict dx, float* __restrict dy) {
  const int m = h / 2;
  const std::uint32_t* r1 = r0 + m * stride;
  const std::uint32_t* r2 = r0 + h * stride;
  for (int u = 0; u < kSamples; ++u) {
    const int a = inside[u] ? xs[u] : 0;  // a harmless address when outside
    const std::uint32_t t00 = r0[a], t0m = r0[a + m], t0h = r0[a + h];
    const std::uint32_t t10 = r1[a], t1h = r1[a + h];
    const std::uint32_t t20 = r2[a], t2m = r2[a + m], t2h = r2[a + h];
    // dx = right half - left half; dy = bottom half - top half.
    const auto x = static_cast<std::int32_t>(t2h - t0h - 2u * (t2m - t0m) + t20 - t00);
    const auto y = static_cast<std::int32_t>(t2h - 2u * t1h + t0h - t20 + 2u * t10 - t00);
    const float w = inside[u] ? weight[u] : 0.0f;
    dx[u] = static_cast<float>(x) * w;
    dy[u] = static_cast<float>(y) * w;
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
  for (int u = 0; u < kSamples; ++u) {
    const float offset = (static_cast<float>(u) - 9.5f) * s - 0.5f * static_cast<float>(h - 1);
    xs[u] = static_cast<int>(std::lround(kp.pt.x + offset));
    ys[u] = static_cast<int>(std::lround(kp.pt.y + offset));
    colInside[u] = xs[u] >= 0 && xs[u] + h <= width;
  }
  const int length = descriptorLength(extended);
  std::fill_n(out, length, 0.0f);
  const int cellWidth = extended ? 8 : 4;
  std::array<float, kSamples> weight{}, dx{}, dy{};
  for (int v = 0; v < kSamples; ++v) {
    if (ys[v] < 0 || ys[v] + h > height) continue;  // the whole row lies outside
    for (int u = 0; u < kSamples; ++u) weight[u] = g[u] * g[v];
    haarRow(integral.data() + ys[v] * integral.stride(), integral.stride(), xs.data(),
            colInside.data(), h, weight.data(), dx.data(), dy.data());
    float* cells = out + (v / 5) * 4 * cellWidth;
    for (int u = 0; u < kSamples; ++u) {
      float* cell = cells + (u / 5) * cellWidth;
      if (!extended) {
        cell[0] += dx[u];
        cell[1] += dy[u];
        cell[2] += std::abs(dx[u]);
        cell[3] += std::abs(dy[u]);
      } else {
        float* xPart = cell + (dy[u] >= 0.0f ? 0 : 2);
        xPart[0] += dx[u];
        xPart[1] += std::abs(dx[u]);
        float* yPart = cell + 4 + (dx[u] >= 0.0f ? 0 : 2);
        yPart[0] += dy[u];
        yPart[1] += std::abs(dy[u]);
      }
    }
  }
  double norm2 = 0.0;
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
