#include "graph/vision_rotation.h"

#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/relative_pose/methods.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/relative_pose/RotationOnlySacProblem.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/features2d.hpp>

namespace microsnap::graph {

namespace {

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

VisionRotation fitRotation(const std::vector<Eigen::Vector3d>& previous,
                           const std::vector<Eigen::Vector3d>& current,
                           double inlierAngle_rad, int minInliers, int maxIterations) {
  VisionRotation out;
  out.matches = static_cast<int>(std::min(previous.size(), current.size()));
  if (out.matches < std::max(2, minInliers)) {
    out.why = std::to_string(out.matches) + " matches (" + std::to_string(minInliers) +
              " inliers needed)";
    return out;
  }
  opengv::bearingVectors_t b1(previous.begin(), previous.begin() + out.matches);
  opengv::bearingVectors_t b2(current.begin(), current.begin() + out.matches);
  opengv::relative_pose::CentralRelativeAdapter adapter(b1, b2);
  using Problem = opengv::sac_problems::relative_pose::RotationOnlySacProblem;
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = std::make_shared<Problem>(adapter, false);  // a fixed seed: repeatable
  // OpenGV scores a correspondence by 1 - cos(angle between b1 and R b2).
  ransac.threshold_ = 1.0 - std::cos(inlierAngle_rad);
  ransac.max_iterations_ = maxIterations;
  if (!ransac.computeModel() || static_cast<int>(ransac.inliers_.size()) < minInliers) {
    out.inliers = static_cast<int>(ransac.inliers_.size());
    out.why = std::to_string(out.inliers) + " inliers of " + std::to_string(out.matches) +
              " matches (" + std::to_string(minInliers) + " needed)";
    return out;
  }
  // Arun's least squares on the inliers, then the inliers of that.
  const opengv::rotation_t R = opengv::relative_pose::rotationOnly(adapter, ransac.inliers_);
  double squares = 0;
  int inliers = 0;
  for (int i = 0; i < out.matches; ++i) {
    const double a = angleBetween(b1[static_cast<std::size_t>(i)], R * b2[static_cast<std::size_t>(i)]);
    if (a > inlierAngle_rad) continue;
    squares += a * a;
    ++inliers;
  }
  out.inliers = inliers;
  if (inliers < minInliers) {
    out.why = std::to_string(inliers) + " inliers of " + std::to_string(out.matches) +
              " matches after the fit (" + std::to_string(minInliers) + " needed)";
    return out;
  }
  out.ok = true;
  out.previousFromCurrent = Eigen::Quaterniond(R).normalized();
  out.residual_deg = features::radToDeg(std::sqrt(squares / inliers));
  out.sigma_deg = out.residual_deg / std::sqrt(static_cast<double>(inliers));
  return out;
}

VisionRotationEstimator::VisionRotationEstimator(const features::PinholeCamera& camera,
                                                 VisionRotationParams params)
    : camera_(camera), params_(params) {}

void VisionRotationEstimator::reset() {
  previousBearings_.clear();
  previousDescriptors_ = cv::Mat();
}

VisionRotation VisionRotationEstimator::next(const std::vector<cv::KeyPoint>& keypoints,
                                             const cv::Mat& descriptors) {
  std::vector<Eigen::Vector3d> bearings;
  bearings.reserve(keypoints.size());
  for (const cv::KeyPoint& k : keypoints) {
    const cv::Vec3d r = camera_.ray(cv::Point2d(k.pt.x, k.pt.y));
    bearings.emplace_back(r[0], r[1], r[2]);
  }
  VisionRotation out;
  out.keypoints = static_cast<int>(keypoints.size());
  const bool usable = descriptors.type() == CV_32F && descriptors.rows == out.keypoints &&
                      descriptors.cols > 0;
  if (previousBearings_.empty() || previousDescriptors_.empty() || !usable ||
      descriptors.cols != previousDescriptors_.cols) {
    out.why = previousBearings_.empty() ? "first frame" : "no features to match";
  } else if (keypoints.empty()) {
    out.why = "no features in this frame";
  } else {
    // Each feature of this frame to its nearest of the previous one, kept
    // when clearly nearer than the second nearest.
    std::vector<std::vector<cv::DMatch>> knn;
    cv::BFMatcher(cv::NORM_L2).knnMatch(descriptors, previousDescriptors_, knn, 2);
    std::vector<Eigen::Vector3d> previous, current;
    for (const auto& m : knn) {
      if (m.empty() || m[0].distance > params_.matchDistance) continue;
      if (m.size() > 1 && m[0].distance > params_.matchRatio * m[1].distance) continue;
      previous.push_back(previousBearings_[static_cast<std::size_t>(m[0].trainIdx)]);
      current.push_back(bearings[static_cast<std::size_t>(m[0].queryIdx)]);
    }
    const double inlierAngle = params_.inlier_px / std::max(1.0, camera_.fx);
    const int keypointsSeen = out.keypoints;
    out = fitRotation(previous, current, inlierAngle, params_.minInliers, params_.maxIterations);
    out.keypoints = keypointsSeen;
  }
  // This frame is what the next is measured from; one with too few features
  // to measure anything (a blank or covered view) leaves the last one that
  // had them, so a short gap in the features is bridged when the view comes back.
  if (!usable) {
    reset();
  } else if (out.keypoints >= params_.minInliers) {
    previousBearings_ = std::move(bearings);
    previousDescriptors_ = descriptors.clone();
    out.reference = true;
  }
  return out;
}

}  // namespace microsnap::graph
