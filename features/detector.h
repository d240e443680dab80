// Fast-Hessian interest point detection (Bay et al. 2008, section 3): box
// filters over a scale space of octaves, 3x3x3 non-maximum suppression and
// quadratic interpolation of each maximum in position and scale.
#pragma once

#include <cstdint>
#include <opencv2/core/types.hpp>
#include <vector>

#include "hessian_row.h"
#include "integral_image.h"

namespace microsnap::features {

struct DetectorSettings {
  float hessianThreshold = 100.0f;
  int nOctaves = 3;
  int nOctaveLayers = 3;   // layers per octave = nOctaveLayers + 2
  int initSampleStep = 1;  // sampling step of the first octave, doubled per octave
};

// Filter size of `layer` in `octave`: the first octave is 9, 15, 21, 27, ...;
// each octave starts at the second size of the one before (9, 15, 27, 51, ...)
// and doubles the size step (6, 12, 24, 48, ...).
int filterSize(int octave, int layer);

// SURF scale of a keypoint of filter size L: s = 1.2 L / 9.
inline float scaleOfFilterSize(float size) {
  return 1.2f * size / 9.0f;
}

// Finds the interest points of an image given by its integral image.  Each
// cv::KeyPoint carries: pt (sub-pixel), size = interpolated filter size L,
// response = interpolated det(H), octave, class_id = sign of the Laplacian
// (+1 for a dark blob on a bright ground, -1 for a bright blob), angle = -1.
// Scratch rows live in the object and are reused from call to call.
class FastHessianDetector {
 public:
  void detect(const IntegralImage& integral, const DetectorSettings& settings,
              std::vector<cv::KeyPoint>& keypoints);

 private:
  void detectOctave(const IntegralImage& integral, const DetectorSettings& settings, int octave,
                    std::vector<cv::KeyPoint>& keypoints);

  SampledTable table_;
  std::vector<float> rows_;  // three rolling rows per layer
  std::vector<std::uint8_t> candidates_;
};

}  // namespace microsnap::features
