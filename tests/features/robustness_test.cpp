// Whatever the image and parameters, U-SURF's output keeps its invariants.
// Run under AddressSanitizer + UBSan by the test command, this is also the
// memory-safety check of every border case of the filters and the descriptor.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "features/detector.h"
#include "features/usurf.h"
#include "test_images.h"

namespace microsnap::features {
namespace {

cv::Mat randomScene(std::mt19937_64& rng, int rows, int cols) {
  switch (std::uniform_int_distribution(0, 3)(rng)) {
    case 0:
      return test::randomImage(rows, cols, rng());
    case 1:
      return cv::Mat(rows, cols, CV_8UC1, cv::Scalar(std::uniform_int_distribution(0, 255)(rng)));
    case 2: {
      cv::Mat m(rows, cols, CV_8UC1, cv::Scalar(128));
      for (int i = 0; i < 20; ++i) {
        const cv::Point c(std::uniform_int_distribution(0, cols - 1)(rng),
                          std::uniform_int_distribution(0, rows - 1)(rng));
        cv::circle(m, c, std::uniform_int_distribution(1, 30)(rng),
                   cv::Scalar(std::uniform_int_distribution(0, 255)(rng)), cv::FILLED);
      }
      return m;
    }
    default: {
      cv::Mat m = test::randomImage(rows, cols, rng());
      cv::GaussianBlur(m, m, cv::Size(0, 0), 2.0);
      return m;
    }
  }
}

TEST(Robustness, RandomImagesAndParametersKeepTheInvariants) {
  std::mt19937_64 rng(20261215);
  std::size_t total = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = std::uniform_int_distribution(1, 260)(rng);
    const int cols = std::uniform_int_distribution(1, 260)(rng);
    const cv::Mat img = randomScene(rng, rows, cols);
    UsurfParams p;
    p.hessianThreshold = std::uniform_real_distribution(0.0, 3000.0)(rng);
    p.nOctaves = std::uniform_int_distribution(1, 4)(rng);
    p.nOctaveLayers = std::uniform_int_distribution(1, 4)(rng);
    p.initSampleStep = std::uniform_int_distribution(1, 3)(rng);
    p.maxKeypoints =
        std::uniform_int_distribution(0, 1)(rng) ? 0 : std::uniform_int_distribution(1, 40)(rng);
    p.extended = std::uniform_int_distribution(0, 1)(rng) == 1;
    SCOPED_TRACE(::testing::Message()
                 << "trial " << trial << ": " << rows << "x" << cols << " " << p.toString());
    Usurf usurf(p);
    std::vector<cv::KeyPoint> kps;
    cv::Mat d;
    ASSERT_NO_THROW(usurf.detectAndCompute(img, cv::noArray(), kps, d));
    ASSERT_EQ(d.rows, static_cast<int>(kps.size()));
    if (p.maxKeypoints > 0) {
      EXPECT_LE(static_cast<int>(kps.size()), p.maxKeypoints);
    }
    for (std::size_t i = 0; i < kps.size(); ++i) {
      const cv::KeyPoint& k = kps[i];
      EXPECT_GE(k.pt.x, 0.0f);
      EXPECT_GE(k.pt.y, 0.0f);
      EXPECT_LE(k.pt.x, cols - 1.0f);
      EXPECT_LE(k.pt.y, rows - 1.0f);
      EXPECT_GE(k.size, static_cast<float>(filterSize(k.octave, 0)));
      EXPECT_LE(k.size, static_cast<float>(filterSize(k.octave, p.nOctaveLayers + 1)));
      EXPECT_TRUE(k.class_id == 1 || k.class_id == -1);
      if (i > 0) {
        EXPECT_GE(kps[i - 1].response, k.response);
      }
      const double norm = cv::norm(d.row(static_cast<int>(i)));
      EXPECT_TRUE(std::abs(norm - 1.0) < 1e-4 || norm == 0.0) << norm;
    }
    EXPECT_TRUE(d.empty() || cv::checkRange(d));
    total += kps.size();
  }
  std::printf("[ figure   ] %zu keypoints checked over 200 random images\n", total);
  EXPECT_GT(total, 1000u);  // the invariants were exercised, not vacuously true
}

}  // namespace
}  // namespace microsnap::features
