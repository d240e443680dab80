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

struct Haar {
  float dx, dy;
};

// dx, dy of the 2s-sided wavelet whose top-left pixel is (a, b), side h (even).
inline Haar haarAt(const std::uint32_t* t, std::ptrdiff_t stride, int a, int b, int h) {
  const int m = h / 2;
  const std::uint32_t* r0 = t + b * stride + a;
  const std::uint32_t* r1 = r0 + m * stride;
  const std::uint32_t* r2 = r0 + h * stride;
  auto s = [](std::uint32_t v) { return static_cast<float>(static_cast<std::int32_t>(v)); };
  const float left = s(r2[m] - r0[m] - r2[0] + r0[0]);
  const float right = s(r2[h] - r0[h] - r2[m] + r0[m]);
  const float top = s(r1[h] - r0[h] - r1[0] + r0[0]);
  const float bottom = s(r2[h] - r1[h] - r2[0] + r1[0]);
  return {right - left, bottom - top};
}

void describe(const IntegralImage& integral, const cv::KeyPoint& kp, bool extended, float* out) {
  const float s = scaleOfFilterSize(kp.size);
  const int h = std::max(2, 2 * static_cast<int>(std::lround(s)));
  const auto& g = gaussian1d();
  const int width = integral.cols();
  const int height = integral.rows();
  // Top-left pixel of the wavelet of sample (u, v).
  std::array<int, kSamples> xs{}, ys{};
  for (int u = 0; u < kSamples; ++u) {
    const float offset = (static_cast<float>(u) - 9.5f) * s - 0.5f * static_cast<float>(h - 1);
    xs[u] = static_cast<int>(std::lround(kp.pt.x + offset));
    ys[u] = static_cast<int>(std::lround(kp.pt.y + offset));
  }
  const bool inside = xs[0] >= 0 && ys[0] >= 0 && xs[kSamples - 1] + h <= width &&
                      ys[kSamples - 1] + h <= height;
  const int length = descriptorLength(extended);
  std::fill_n(out, length, 0.0f);
  for (int v = 0; v < kSamples; ++v) {
    const bool rowInside = ys[v] >= 0 && ys[v] + h <= height;
    for (int u = 0; u < kSamples; ++u) {
      if (!inside && !(rowInside && xs[u] >= 0 && xs[u] + h <= width)) continue;
      const Haar w = haarAt(integral.data(), integral.stride(), xs[u], ys[v], h);
      const float weight = g[u] * g[v];
      const float dx = w.dx * weight;
      const float dy = w.dy * weight;
      float* cell = out + ((v / 5) * 4 + (u / 5)) * (extended ? 8 : 4);
      if (!extended) {
        cell[0] += dx;
        cell[1] += dy;
        cell[2] += std::abs(dx);
        cell[3] += std::abs(dy);
      } else {
        float* xPart = cell + (dy >= 0.0f ? 0 : 2);
        xPart[0] += dx;
        xPart[1] += std::abs(dx);
        float* yPart = cell + 4 + (dx >= 0.0f ? 0 : 2);
        yPart[0] += dy;
        yPart[1] += std::abs(dy);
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
