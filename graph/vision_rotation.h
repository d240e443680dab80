// Frame-to-frame rotation from vision: U-SURF features of two consecutive
// frames matched by descriptor, turned into unit bearings through the camera
// model, and the rotation between the two views fitted robustly (OpenGV:
// RANSAC over two-bearing samples, then Arun's least squares on the inliers).
// It drives the orientation of a stream without a gyroscope.  No threads;
// deterministic (the RANSAC's generator has a fixed seed per frame).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "features/camera_model.h"

namespace microsnap::graph {

struct VisionRotationParams {
  double matchRatio = 0.8;     // the best descriptor match must beat the second by this
  double matchDistance = 0.4;  // L2 between U-SURF descriptors, at most
  double inlier_px = 1.5;      // RANSAC: an inlier's angle from the model, in pixels at fx
  int minInliers = 12;         // fewer: no rotation (the orientation is held)
  int maxIterations = 300;
};

struct VisionRotation {
  bool ok = false;
  // The rotation from the current camera frame to the previous one: a
  // direction b in the current frame is previousFromCurrent * b in the
  // previous; the current camera-to-world is the previous times it.
  Eigen::Quaterniond previousFromCurrent = Eigen::Quaterniond::Identity();
  int keypoints = 0, matches = 0, inliers = 0;
  double residual_deg = 0;  // root mean square angle of the inliers from the fit
  // Standard deviation of the rotation's angle, estimated from the residuals:
  // residual / sqrt(inliers) (what a least-squares fit of that many does).
  double sigma_deg = 0;
  std::string why;  // when not ok: the first frame, too few matches or inliers
  // Whether this frame is now the one the next is measured from (it had
  // minInliers features or more; otherwise the last that had them stays).
  bool reference = false;
};

class VisionRotationEstimator {
 public:
  explicit VisionRotationEstimator(const features::PinholeCamera& camera,
                                   VisionRotationParams params = {});

  // The rotation from the frame given before to this one (its keypoints and
  // their 64-d CV_32F descriptors, one row each); this frame is then the one
  // the next is measured from, unless it has fewer than minInliers features
  // (the last frame that had them stays).
  VisionRotation next(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors);
  // Forget the previous frame (the next gives "first frame").
  void reset();
  [[nodiscard]] const VisionRotationParams& params() const { return params_; }

 private:
  features::PinholeCamera camera_;
  VisionRotationParams params_;
  std::vector<Eigen::Vector3d> previousBearings_;
  cv::Mat previousDescriptors_;
};

// The rotation fitted to bearing pairs (previous[i] = R * current[i] for the
// inliers), robustly: what VisionRotationEstimator does after matching.
VisionRotation fitRotation(const std::vector<Eigen::Vector3d>& previous,
                           const std::vector<Eigen::Vector3d>& current,
                           double inlierAngle_rad, int minInliers, int maxIterations);

}  // namespace microsnap::graph
