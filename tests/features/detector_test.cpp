// Fast-Hessian detection on images whose answer is known.
#include <gtest/gtest.h>

#include "features/box_filters.h"
#include "features/usurf.h"
#include "test_images.h"

namespace microsnap::features {
namespace {

UsurfParams detectorParams() {
  UsurfParams p;
  p.hessianThreshold = 1000;
  p.nOctaveLayers = 2;
  return p;
}

std::vector<cv::KeyPoint> detect(const cv::Mat& img, const UsurfParams& p = detectorParams()) {
  Usurf usurf(p);
  std::vector<cv::KeyPoint> kps;
  usurf.detect(img, kps);
  return kps;
}

TEST(Detector, ConstantImageHasNoKeypoints) {
  for (const int value : {0, 128, 255}) {
    UsurfParams p = detectorParams();
    p.hessianThreshold = 0;  // even the weakest maximum would count
    EXPECT_TRUE(detect(cv::Mat(240, 320, CV_8UC1, cv::Scalar(value)), p).empty()) << value;
  }
}

// Scale of a Gaussian blob.  The scale-normalised det(H) of a Gaussian blob of
// standard deviation sigma peaks where the filter's own scale matches sigma.
// With Bay's box geometry and s = 1.2 L / 9 that peak lies near s = 0.7 sigma
// (the boxes are wider than the 1.2 L / 9 Gaussian they stand for), so the
// expected scale is where the box filters themselves peak: every filter size
// L = 9, 15, 21, ... evaluated directly at the blob's centre, refined by a
// parabola.  The pyramid, NMS and interpolation must find that scale.
double peakScaleOfBoxFilters(const cv::Mat& img, int cx, int cy) {
  IntegralImage ii;
  ii.compute(img);
  std::vector<double> det;
  const int maxHalf = std::min({cx, cy, img.cols - 1 - cx, img.rows - 1 - cy});
  for (int size = 9; (size - 1) / 2 <= maxHalf; size += 6) {
    det.push_back(
        hessianAt(ii.data(), ii.stride(), cx, cy, HessianFilter::ofSize(size)).determinant());
  }
  const auto best = std::max_element(det.begin() + 1, det.end() - 1) - det.begin();
  const double a = det[best - 1], b = det[best], c = det[best + 1];
  const double offset = 0.5 * (a - c) / (a - 2 * b + c);
  return scaleOfFilterSize(static_cast<float>(9 + 6 * (best + offset)));
}

struct BlobCase {
  double sigma;
  double amplitude;  // > 0 bright blob, < 0 dark blob
};

class GaussianBlob : public ::testing::TestWithParam<BlobCase> {};

std::vector<cv::KeyPoint> blobKeypoints(const BlobCase& c, double cx, double cy,
                                        cv::Mat* image = nullptr) {
  const cv::Mat img =
      test::gaussianBlob(400, 400, cx, cy, c.sigma, c.amplitude > 0 ? 40 : 215, c.amplitude);
  if (image) *image = img;
  return detect(img);
}

TEST_P(GaussianBlob, FoundAtItsCentreScaleAndSign) {
  const BlobCase c = GetParam();
  const double cx = 200.3, cy = 199.6;
  cv::Mat img;
  const auto kps = blobKeypoints(c, cx, cy, &img);
  ASSERT_FALSE(kps.empty());
  const cv::KeyPoint& best = kps.front();  // strongest first
  EXPECT_LT(std::hypot(best.pt.x - cx, best.pt.y - cy), 1.0)
      << "at " << best.pt.x << "," << best.pt.y;
  const double scale = scaleOfFilterSize(best.size);
  const double expected = peakScaleOfBoxFilters(img, 200, 200);
  std::printf("[ figure   ] blob sigma %.1f: scale %.2f, box filters peak at %.2f (s/sigma %.2f)\n",
              c.sigma, scale, expected, scale / c.sigma);
  EXPECT_NEAR(scale, expected, 0.2 * expected) << "filter size " << best.size;
  EXPECT_EQ(best.class_id, c.amplitude > 0 ? -1 : 1);
}

INSTANTIATE_TEST_SUITE_P(BrightAndDark, GaussianBlob,
                         ::testing::Values(BlobCase{3.0, 150}, BlobCase{3.0, -150},
                                           BlobCase{4.5, 160}, BlobCase{4.5, -160},
                                           BlobCase{7.0, 170}, BlobCase{7.0, -170},
                                           BlobCase{10.0, 170}, BlobCase{10.0, -170}),
                         [](const auto& info) {
                           return (info.param.amplitude > 0 ? "bright_sigma_" : "dark_sigma_") +
                                  std::to_string(static_cast<int>(info.param.sigma * 10));
                         });

// Scale covariance: a blob twice as large is found at twice the scale.
TEST(Detector, ScaleGrowsInProportionToTheBlob) {
  std::vector<double> ratio;
  for (const double sigma : {3.0, 4.5, 7.0, 10.0}) {
    const auto kps = blobKeypoints({sigma, 160}, 200.0, 200.0);
    ASSERT_FALSE(kps.empty()) << sigma;
    ratio.push_back(scaleOfFilterSize(kps.front().size) / sigma);
  }
  const auto [lo, hi] = std::minmax_element(ratio.begin(), ratio.end());
  EXPECT_LT(*hi / *lo, 1.15) << "s/sigma from " << *lo << " to " << *hi;
}

TEST(Detector, CapKeepsTheStrongestInOrder) {
  const cv::Mat view = test::panoramaView(0, 0);
  const auto all = detect(view);
  ASSERT_GT(all.size(), 100u);
  for (std::size_t i = 1; i < all.size(); ++i) ASSERT_GE(all[i - 1].response, all[i].response);
  UsurfParams p = detectorParams();
  p.maxKeypoints = 50;
  const auto capped = detect(view, p);
  ASSERT_EQ(capped.size(), 50u);
  for (std::size_t i = 0; i < capped.size(); ++i) {
    EXPECT_EQ(capped[i].pt, all[i].pt);
    EXPECT_EQ(capped[i].response, all[i].response);
  }
}

TEST(Detector, MaskKeepsOnlyKeypointsOnNonZeroPixels) {
  const cv::Mat view = test::panoramaView(30, -5);
  cv::Mat mask(view.size(), CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 320, 480)).setTo(255);
  Usurf usurf(detectorParams());
  std::vector<cv::KeyPoint> kps;
  usurf.detect(view, kps, mask);
  const auto all = detect(view);
  ASSERT_FALSE(kps.empty());
  for (const auto& kp : kps) EXPECT_LT(kp.pt.x, 320.5f);
  const auto left = std::count_if(all.begin(), all.end(),
                                  [](const cv::KeyPoint& k) { return std::lround(k.pt.x) < 320; });
  EXPECT_EQ(static_cast<long>(kps.size()), static_cast<long>(left));
}

TEST(Detector, IsDeterministic) {
  const cv::Mat view = test::panoramaView(100, 0);
  Usurf usurf(detectorParams());
  std::vector<cv::KeyPoint> a, b;
  cv::Mat da, db;
  usurf.detectAndCompute(view, cv::noArray(), a, da);
  usurf.detectAndCompute(view, cv::noArray(), b, db);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(cv::norm(da, db, cv::NORM_INF), 0.0);
}

TEST(Detector, ThresholdSelectsFewerKeypoints) {
  const cv::Mat view = test::panoramaView(0, 0);
  UsurfParams low = detectorParams(), high = detectorParams();
  low.hessianThreshold = 500;
  high.hessianThreshold = 4000;
  const auto many = detect(view, low);
  const auto few = detect(view, high);
  EXPECT_GT(many.size(), few.size());
  for (const auto& kp : few) EXPECT_GT(kp.response, 4000.0f * 0.5f);  // interpolated value
}

}  // namespace
}  // namespace microsnap::features
