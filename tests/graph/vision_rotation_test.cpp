// Rotation from bearing pairs: the robust fit recovers a known rotation
// through noise and outliers, says when it cannot, and its direction is the
// one the orientation needs (previous = R * current).
#include <gtest/gtest.h>

#include <random>

#include "graph/vision_rotation.h"

namespace microsnap::graph {
namespace {

double angleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return features::radToDeg(a.angularDistance(b));
}

// `n` bearings in the camera's 60-degree cone seen from `current`, their
// directions in the previous frame, `noise_deg` on each, `outliers` of them random.
struct Pairs {
  std::vector<Eigen::Vector3d> previous, current;
};
Pairs makePairs(const Eigen::Quaterniond& previousFromCurrent, int n, double noise_deg,
                double outliers, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> cone(-0.55, 0.55), unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, features::degToRad(noise_deg));
  Pairs p;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d c = Eigen::Vector3d(cone(rng), cone(rng), 1.0).normalized();
    Eigen::Vector3d prev = previousFromCurrent * c;
    if (unit(rng) < outliers) {
      prev = Eigen::Vector3d(cone(rng), cone(rng), 1.0).normalized();
    } else {
      prev = (prev + Eigen::Vector3d(noise(rng), noise(rng), noise(rng))).normalized();
    }
    p.previous.push_back(prev);
    p.current.push_back(c);
  }
  return p;
}

TEST(FitRotation, RecoversARotationThroughNoiseAndAThirdOfOutliers) {
  const Eigen::Quaterniond truth(Eigen::AngleAxisd(features::degToRad(4.0),
                                                   Eigen::Vector3d(0.2, 1.0, 0.1).normalized()));
  const Pairs p = makePairs(truth, 200, 0.05, 0.33, 7);
  const VisionRotation r = fitRotation(p.previous, p.current, features::degToRad(0.3), 12, 300);
  ASSERT_TRUE(r.ok) << r.why;
  EXPECT_LT(angleDeg(r.previousFromCurrent, truth), 0.02);
  EXPECT_GT(r.inliers, 110);
  EXPECT_LT(r.inliers, 150) << "the outliers are not taken";
  EXPECT_NEAR(r.residual_deg, 0.05 * std::sqrt(2.0), 0.03) << "noise on two axes of the angle";
  EXPECT_NEAR(r.sigma_deg, r.residual_deg / std::sqrt(r.inliers), 1e-12);
  // The same pairs give the same answer (a fixed seed).
  const VisionRotation again = fitRotation(p.previous, p.current, features::degToRad(0.3), 12, 300);
  EXPECT_EQ(again.inliers, r.inliers);
  EXPECT_EQ(again.previousFromCurrent.coeffs(), r.previousFromCurrent.coeffs());
}

TEST(FitRotation, SaysWhyWhenItCannot) {
  const Eigen::Quaterniond truth(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()));
  const Pairs few = makePairs(truth, 8, 0.0, 0.0, 1);
  const VisionRotation r = fitRotation(few.previous, few.current, 0.005, 12, 300);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.why, "8 matches (12 inliers needed)");
  const Pairs noise = makePairs(truth, 60, 0.0, 1.0, 2);  // nothing but outliers
  const VisionRotation n = fitRotation(noise.previous, noise.current, 0.001, 12, 300);
  EXPECT_FALSE(n.ok);
  EXPECT_NE(n.why.find("inliers of 60 matches"), std::string::npos) << n.why;
  EXPECT_FALSE(fitRotation({}, {}, 0.001, 12, 300).ok);
}

// Keypoints seen by a camera that turned: the estimator matches them by
// descriptor and gives the turn.
TEST(VisionRotationEstimator, MatchesByDescriptorAndGivesTheTurn) {
  const features::PinholeCamera camera = features::PinholeCamera::fromHorizontalFov(640, 480, 60);
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(features::degToRad(2.0), Eigen::Vector3d::UnitY()));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> px(40, 600), py(40, 440);
  std::normal_distribution<float> d(0.0f, 1.0f);
  std::vector<cv::KeyPoint> before, after;
  cv::Mat descBefore(0, 64, CV_32F), descAfter(0, 64, CV_32F);
  for (int i = 0; i < 150; ++i) {
    const cv::Point2d p(px(rng), py(rng));
    const cv::Vec3d ray = camera.ray(p);
    // Seen in the previous frame at previous = turn * current.
    const Eigen::Vector3d prev = turn * Eigen::Vector3d(ray[0], ray[1], ray[2]);
    const auto q = camera.project(cv::Vec3d(prev.x(), prev.y(), prev.z()));
    if (!q || !camera.contains(*q)) continue;
    cv::Mat row(1, 64, CV_32F);
    for (int k = 0; k < 64; ++k) row.at<float>(0, k) = d(rng);
    cv::normalize(row, row);
    before.emplace_back(cv::Point2f(static_cast<float>(q->x), static_cast<float>(q->y)), 10.f);
    after.emplace_back(cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y)), 10.f);
    descBefore.push_back(row);
    descAfter.push_back(row);
  }
  VisionRotationEstimator e(camera);
  const VisionRotation first = e.next(before, descBefore);
  EXPECT_FALSE(first.ok);
  EXPECT_EQ(first.why, "first frame");
  const VisionRotation r = e.next(after, descAfter);
  ASSERT_TRUE(r.ok) << r.why;
  EXPECT_EQ(r.matches, static_cast<int>(after.size()));
  EXPECT_LT(angleDeg(r.previousFromCurrent, turn), 0.01);
  // Descriptors of another size or type: refused, and the next frame starts afresh.
  const VisionRotation bad = e.next(after, cv::Mat(static_cast<int>(after.size()), 64, CV_8U));
  EXPECT_FALSE(bad.ok);
  EXPECT_FALSE(e.next(after, descAfter).ok) << "nothing to match against after a bad frame";
}

}  // namespace
}  // namespace microsnap::graph
