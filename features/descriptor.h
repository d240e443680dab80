// The upright SURF descriptor (Bay et al. 2008, section 4.2, U-SURF).
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <vector>

#include "integral_image.h"

namespace microsnap::features {

// Descriptor length: 64, or 128 when `extended`.
inline int descriptorLength(bool extended) {
  return extended ? 128 : 64;
}

// One row of `descriptors` (CV_32F, keypoints.size() x descriptorLength) per
// keypoint.  For scale s = 1.2 * size / 9: a 20s x 20s window, axis-aligned,
// centred on the keypoint, split into 4 x 4 sub-regions of 5 x 5 samples
// spaced s apart; at each sample Haar wavelets of side 2s give dx and dy,
// weighted by a Gaussian of sigma 3.3s centred on the keypoint; each
// sub-region contributes sum(dx), sum(dy), sum|dx|, sum|dy| (extended: the dx
// sums split by the sign of dy and the dy sums by the sign of dx).  The vector
// has unit length (all zeros only for a featureless patch).  A sample whose
// wavelet would reach outside the image contributes nothing.
void computeUprightDescriptors(const IntegralImage& integral,
                               const std::vector<cv::KeyPoint>& keypoints, bool extended,
                               cv::Mat& descriptors);

}  // namespace microsnap::features
