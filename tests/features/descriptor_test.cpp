// Properties of the upright SURF descriptor.
#include <gtest/gtest.h>

#include "features/usurf.h"
#include "test_images.h"

namespace microsnap::features {
namespace {

UsurfParams targetParams(bool extended = false) {
  UsurfParams p;
  p.hessianThreshold = 1000;
  p.nOctaveLayers = 2;
  p.extended = extended;
  return p;
}

double cosine(const cv::Mat& a, const cv::Mat& b) {
  return a.dot(b) / (cv::norm(a) * cv::norm(b));
}

TEST(Descriptor, UnitLengthAnd64Or128Wide) {
  const cv::Mat view = test::panoramaView(45, -10);
  for (const bool extended : {false, true}) {
    Usurf usurf(targetParams(extended));
    std::vector<cv::KeyPoint> kps;
    cv::Mat d;
    usurf.detectAndCompute(view, cv::noArray(), kps, d);
    ASSERT_FALSE(kps.empty());
    EXPECT_EQ(d.type(), CV_32F);
    EXPECT_EQ(d.cols, extended ? 128 : 64);
    EXPECT_EQ(usurf.descriptorSize(), d.cols);
    ASSERT_EQ(d.rows, static_cast<int>(kps.size()));
    for (int i = 0; i < d.rows; ++i) ASSERT_NEAR(cv::norm(d.row(i)), 1.0, 1e-4) << i;
  }
}

TEST(Descriptor, UnchangedUnderAffineBrightnessChange) {
  const cv::Mat view = test::panoramaView(200, -5);
  cv::Mat changed;
  view.convertTo(changed, CV_8U, 0.7, 30.0);  // no value saturates: 0.7 * 255 + 30 < 255
  Usurf usurf(targetParams());
  std::vector<cv::KeyPoint> kps;
  cv::Mat original, altered;
  usurf.detectAndCompute(view, cv::noArray(), kps, original);
  ASSERT_GT(kps.size(), 50u);
  usurf.detectAndCompute(changed, cv::noArray(), kps, altered, /*useProvidedKeypoints=*/true);
  double worst = 1.0;
  for (int i = 0; i < original.rows; ++i)
    worst = std::min(worst, cosine(original.row(i), altered.row(i)));
  std::printf(
      "[ figure   ] worst descriptor cosine under I' = 0.7 I + 30: %.4f over %zu keypoints\n",
      worst, kps.size());
  EXPECT_GE(worst, 0.99);
}

TEST(Descriptor, DistinguishesDifferentPlaces) {
  // The same place seen again is far closer than other places: nearest
  // neighbours in a 9-degree-turned view are mostly right (see repeatability
  // test); here, descriptors of one view are not all alike.
  const cv::Mat view = test::panoramaView(0, -10);
  Usurf usurf(targetParams());
  std::vector<cv::KeyPoint> kps;
  cv::Mat d;
  usurf.detectAndCompute(view, cv::noArray(), kps, d);
  ASSERT_GT(d.rows, 20);
  double meanCos = 0;
  int n = 0;
  for (int i = 0; i < 20; ++i) {
    for (int j = i + 1; j < 20; ++j, ++n) meanCos += cosine(d.row(i), d.row(j));
  }
  EXPECT_LT(meanCos / n, 0.8);
}

TEST(Descriptor, ComputeOnGivenKeypointsMatchesDetectAndCompute) {
  const cv::Mat view = test::panoramaView(300, 0);
  Usurf usurf(targetParams());
  std::vector<cv::KeyPoint> kps;
  cv::Mat a, b;
  usurf.detectAndCompute(view, cv::noArray(), kps, a);
  const auto given = kps;
  usurf.compute(view, kps, b);
  ASSERT_EQ(kps.size(), given.size());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(Descriptor, KeypointsAtTheBorderGetFiniteDescriptors) {
  const cv::Mat img = test::randomImage(100, 100, 23);
  Usurf usurf(targetParams());
  std::vector<cv::KeyPoint> kps = {cv::KeyPoint(0.f, 0.f, 27.f), cv::KeyPoint(99.f, 50.f, 51.f),
                                   cv::KeyPoint(50.f, 50.f, 500.f),
                                   cv::KeyPoint(-30.f, 200.f, 9.f)};
  cv::Mat d;
  usurf.compute(img, kps, d);
  ASSERT_EQ(d.rows, 4);
  EXPECT_TRUE(cv::checkRange(d));
  EXPECT_NEAR(cv::norm(d.row(0)), 1.0, 1e-4);
  EXPECT_EQ(cv::norm(d.row(3)), 0.0);  // entirely outside: nothing to describe
}

}  // namespace
}  // namespace microsnap::features
