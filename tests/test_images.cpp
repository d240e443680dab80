#include "test_images.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <stdexcept>
#include <string>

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

std::vector<std::uint8_t> noiseJpeg(int width, int height, int seed) {
  cv::Mat m(height, width, CV_8UC1);
  cv::setRNGSeed(seed);
  cv::randu(m, 0, 255);
  std::vector<std::uint8_t> out;
  cv::imencode(".jpg", m, out);
  return out;
}

cv::Mat panoramaView(double azimuth_deg, double elevation_deg) {
  static const cv::Mat pano = [] {
    cv::Mat m = cv::imread(MICROSNAP_TEST_PANORAMA, cv::IMREAD_GRAYSCALE);
    if (m.empty()) throw std::runtime_error("cannot read " + std::string(MICROSNAP_TEST_PANORAMA));
    // Wide enough on both sides for any centre to cut a whole view.
    cv::copyMakeBorder(m, m, 0, 0, 320, 320, cv::BORDER_WRAP);
    return m;
  }();
  const int width = pano.cols - 640;
  const double u = std::fmod(azimuth_deg / 360.0 + 0.5 + 1.0, 1.0);
  const int cx = 320 + static_cast<int>(std::lround(u * width)) % width;
  const int cy =
      std::clamp(static_cast<int>(std::lround((0.5 - elevation_deg / 180.0) * pano.rows)), 240,
                 pano.rows - 240);
  return pano(cv::Rect(cx - 320, cy - 240, 640, 480)).clone();
}

}  // namespace microsnap::test
