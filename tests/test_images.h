// Images the tests share: random noise, Gaussian blobs, the bundled panorama.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>

#include "app/simulation/panorama_camera.h"

namespace microsnap::test {

// Uniform random 8-bit image, reproducible from `seed`.
cv::Mat randomImage(int rows, int cols, std::uint64_t seed);

// A Gaussian blob of standard deviation sigma centred at (cx, cy) on a flat
// background: background + amplitude * exp(-r^2 / (2 sigma^2)).
cv::Mat gaussianBlob(int rows, int cols, double cx, double cy, double sigma, double background,
                     double amplitude);

// The bundled panorama seen by the default 640x480, 60-degree camera.
const app::PanoramaCamera& bundledPanorama();

}  // namespace microsnap::test
