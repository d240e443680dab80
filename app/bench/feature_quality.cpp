#include "app/bench/feature_quality.h"

#include <limits>
#include <opencv2/features2d.hpp>

namespace microsnap::app {

namespace {

cv::Point2d apply(const cv::Matx33d& h, const cv::Point2f& p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

bool inside(const cv::Point2d& p, const cv::Size& size) {
  return p.x >= 0.0 && p.y >= 0.0 && p.x <= size.width - 1.0 && p.y <= size.height - 1.0;
}

double distance(const cv::Point2d& a, const cv::Point2f& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

}  // namespace

PairQuality& PairQuality::operator+=(const PairQuality& o) {
  mappedInside += o.mappedInside;
  repeated += o.repeated;
  matches += o.matches;
  correctMatches += o.correctMatches;
  return *this;
}

double PairQuality::repeatability() const {
  return mappedInside > 0 ? static_cast<double>(repeated) / mappedInside : 0.0;
}

double PairQuality::precision() const {
  return matches > 0 ? static_cast<double>(correctMatches) / matches : 0.0;
}

PairQuality evaluatePair(const ViewFeatures& a, const ViewFeatures& b, const cv::Matx33d& aToB,
                         const cv::Size& imageSize, int normType, const QualityCriteria& criteria) {
  PairQuality q;
  for (const cv::KeyPoint& kp : a.keypoints) {
    const cv::Point2d mapped = apply(aToB, kp.pt);
    if (!inside(mapped, imageSize)) continue;
    ++q.mappedInside;
    double nearest = std::numeric_limits<double>::infinity();
    for (const cv::KeyPoint& other : b.keypoints)
      nearest = std::min(nearest, distance(mapped, other.pt));
    if (nearest <= criteria.repeatTolerance_px) ++q.repeated;
  }
  if (a.descriptors.rows < 1 || b.descriptors.rows < 2) return q;
  cv::BFMatcher matcher(normType);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(a.descriptors, b.descriptors, knn, 2);
  for (const auto& m : knn) {
    if (m.size() < 2 || !(m[0].distance < criteria.ratio * m[1].distance)) continue;
    ++q.matches;
    const cv::Point2d predicted = apply(aToB, a.keypoints[m[0].queryIdx].pt);
    if (distance(predicted, b.keypoints[m[0].trainIdx].pt) <= criteria.matchTolerance_px) {
      ++q.correctMatches;
    }
  }
  return q;
}

}  // namespace microsnap::app
