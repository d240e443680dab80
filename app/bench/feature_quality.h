// How well a detector's features survive a known rotation of the camera:
// repeatability of the keypoints and precision of descriptor matches, with the
// exact homography H = K R K^-1 between two views as ground truth.
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <vector>

namespace microsnap::app {

struct ViewFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

struct QualityCriteria {
  double repeatTolerance_px = 2.5;  // a mapped keypoint is repeated within this distance
  double ratio = 0.7;               // Lowe's ratio test for nearest-neighbour matches
  double matchTolerance_px = 5.0;   // a match is correct within this distance of H*p
};

// Counts for one ordered pair of views (a -> b); they add up over pairs.
struct PairQuality {
  int mappedInside = 0;    // keypoints of a whose H-image falls inside b
  int repeated = 0;        // ... of which land near a keypoint of b
  int matches = 0;         // ratio-test matches a -> b
  int correctMatches = 0;  // ... of which land near H * p

  PairQuality& operator+=(const PairQuality& o);
  [[nodiscard]] double repeatability() const;  // repeated / mappedInside (0 if none)
  [[nodiscard]] double precision() const;      // correctMatches / matches (0 if none)
};

// `normType` is cv::NORM_L2 for float descriptors, cv::NORM_HAMMING for binary ones.
PairQuality evaluatePair(const ViewFeatures& a, const ViewFeatures& b, const cv::Matx33d& aToB,
                         const cv::Size& imageSize, int normType,
                         const QualityCriteria& criteria = {});

}  // namespace microsnap::app
