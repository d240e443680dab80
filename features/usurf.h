// U-SURF: upright Speeded-Up Robust Features (Bay, Ess, Tuytelaars, Van Gool,
// "SURF: Speeded Up Robust Features", CVIU 110(3), 2008), as an OpenCV
// Feature2D.  Debian's OpenCV has no xfeatures2d, so this is our own.
#pragma once

#include <opencv2/features2d.hpp>
#include <string>
#include <vector>

#include "detector.h"
#include "integral_image.h"

namespace microsnap::features {

// Parameters keep OpenCV's SURF names and defaults where OpenCV has them;
// nOctaves is 3, as in the microsnapshot thesis (less scale invariance on
// purpose).  nOctaveLayers = 2 gives Bay's four filter sizes per octave.
struct UsurfParams {
  double hessianThreshold = 100.0;  // minimum det(H) of a keypoint (pixel values 0..255)
  int nOctaves = 3;                 // 1..kMaxOctaves
  int nOctaveLayers = 3;            // 1..kMaxOctaveLayers; filter sizes per octave = layers + 2
  bool extended = false;            // 128-d instead of 64-d descriptors
  int maxKeypoints = 0;             // keep only the strongest N by response; 0 keeps all
  int initSampleStep = 1;           // sampling step of the first octave: 1..kMaxSampleStep

  // The ranges validate() holds the integers to (each from 1).
  static constexpr int kMaxOctaves = 6;
  static constexpr int kMaxOctaveLayers = 8;
  static constexpr int kMaxSampleStep = 8;

  // Throws std::invalid_argument naming the first parameter out of range.
  void validate() const;
  // One line, "hessianThreshold=1000 nOctaves=3 ...", for logs and reports.
  [[nodiscard]] std::string toString() const;
};

// Upright SURF detector and descriptor.  Keypoints come sorted by response,
// strongest first; class_id holds the sign of the Laplacian (+1 dark blob,
// -1 bright blob), size the filter size L (scale s = 1.2 L / 9), angle -1.
// Descriptors are CV_32F rows of unit length, compared with NORM_L2.
//
// Input: CV_8UC1 images; an optional CV_8UC1 mask of the same size keeps only
// keypoints on non-zero mask pixels.  Other types throw std::invalid_argument;
// an empty image, or one smaller than the smallest filter, gives no keypoints.
// An object reuses its buffers between calls, so use one object per thread.
class Usurf : public cv::Feature2D {
 public:
  explicit Usurf(const UsurfParams& params = {});
  static cv::Ptr<Usurf> create(const UsurfParams& params = {});

  void detectAndCompute(cv::InputArray image, cv::InputArray mask,
                        std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
                        bool useProvidedKeypoints = false) override;

  [[nodiscard]] int descriptorSize() const override;
  [[nodiscard]] int descriptorType() const override { return CV_32F; }
  [[nodiscard]] int defaultNorm() const override { return cv::NORM_L2; }
  [[nodiscard]] cv::String getDefaultName() const override { return "microsnap.USURF"; }
  [[nodiscard]] bool empty() const override { return false; }

  [[nodiscard]] const UsurfParams& params() const { return params_; }
  void setParams(const UsurfParams& params);  // validates

 private:
  UsurfParams params_;
  IntegralImage integral_;
  FastHessianDetector detector_;
};

}  // namespace microsnap::features
