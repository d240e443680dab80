// Images the tests share: random noise, Gaussian blobs, views cut from the
// bundled panorama (OpenCV only: the features tests link nothing else).
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

namespace microsnap::test {

// Uniform random 8-bit image, reproducible from `seed`.
cv::Mat randomImage(int rows, int cols, std::uint64_t seed);

// A Gaussian blob of standard deviation sigma centred at (cx, cy) on a flat
// background: background + amplitude * exp(-r^2 / (2 sigma^2)).
cv::Mat gaussianBlob(int rows, int cols, double cx, double cy, double sigma, double background,
                     double amplitude);

// A gray JPEG of uniform noise, reproducible from `seed`.
std::vector<std::uint8_t> noiseJpeg(int width, int height, int seed);

// A 640x480 gray view cut from the bundled equirectangular panorama, centred
// on azimuth and elevation (degrees; the panorama's columns wrap around).
cv::Mat panoramaView(double azimuth_deg, double elevation_deg);

}  // namespace microsnap::test
