#include "test_images.h"

#include <cmath>
#include <random>

namespace microsnap::test {

cv::Mat randomImage(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> value(0, 255);
  cv::Mat m(rows, cols, CV_8UC1);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(value(rng));
  }
  return m;
}

cv::Mat gaussianBlob(int rows, int cols, double cx, double cy, double sigma, double background,
                     double amplitude) {
  cv::Mat m(rows, cols, CV_8UC1);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
      const double v = background + amplitude * std::exp(-r2 / (2.0 * sigma * sigma));
      m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(v);
    }
  }
  return m;
}

const app::PanoramaCamera& bundledPanorama() {
  static const app::PanoramaCamera pano = app::PanoramaCamera::load(
      MICROSNAP_TEST_PANORAMA, features::PinholeCamera::fromHorizontalFov(640, 480, 60.0));
  return pano;
}

}  // namespace microsnap::test
