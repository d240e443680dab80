// The integral image and every box filter equal naive sums over the pixels.
#include <gtest/gtest.h>

#include <random>

#include "features/box_filters.h"
#include "features/detector.h"
#include "features/hessian_row.h"
#include "features/integral_image.h"
#include "test_images.h"

namespace microsnap::features {
namespace {

long naiveSum(const cv::Mat& img, int x0, int y0, int x1, int y1) {
  long s = 0;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) s += img.at<std::uint8_t>(y, x);
  }
  return s;
}

// The filter written out pixel by pixel from Bay et al.'s figure, without boxes.
HessianResponse naiveHessian(const cv::Mat& img, int cx, int cy, int size) {
  const int l = size / 3;
  const int half = (size - 1) / 2;
  double dxx = 0, dyy = 0, dxy = 0;
  for (int dy = -half; dy <= half; ++dy) {
    for (int dx = -half; dx <= half; ++dx) {
      const double v = img.at<std::uint8_t>(cy + dy, cx + dx);
      const int lobeHalf = (l - 1) / 2;
      if (std::abs(dy) <= l - 1) dxx += v * (std::abs(dx) <= lobeHalf ? -2 : 1);
      if (std::abs(dx) <= l - 1) dyy += v * (std::abs(dy) <= lobeHalf ? -2 : 1);
      if (dx != 0 && dy != 0 && std::abs(dx) <= l && std::abs(dy) <= l) {
        dxy += v * ((dx > 0) == (dy > 0) ? 1 : -1);
      }
    }
  }
  const double n = kOpenCvResponseScale / (static_cast<double>(size) * size);
  return {static_cast<float>(dxx * n), static_cast<float>(dyy * n), static_cast<float>(dxy * n)};
}

TEST(IntegralImage, EqualsNaiveSumsOnRandomImages) {
  for (const auto& [rows, cols] : {std::pair{1, 1}, {7, 13}, {64, 48}, {101, 3}}) {
    const cv::Mat img = test::randomImage(rows, cols, 17u + rows * 31u + cols);
    IntegralImage ii;
    ii.compute(img);
    ASSERT_EQ(ii.rows(), rows);
    ASSERT_EQ(ii.cols(), cols);
    for (int y = 0; y <= rows; ++y) {
      for (int x = 0; x <= cols; ++x) {
        const long expected = (x == 0 || y == 0) ? 0 : naiveSum(img, 0, 0, x - 1, y - 1);
        ASSERT_EQ(static_cast<long>(ii.at(y, x)), expected)
            << rows << "x" << cols << " at " << y << "," << x;
      }
    }
  }
}

TEST(IntegralImage, HandlesNonContiguousRoi) {
  const cv::Mat big = test::randomImage(40, 50, 5);
  const cv::Mat roi = big(cv::Rect(7, 3, 20, 30));
  ASSERT_FALSE(roi.isContinuous());
  IntegralImage ii;
  ii.compute(roi);
  EXPECT_EQ(static_cast<long>(ii.at(30, 20)), naiveSum(roi, 0, 0, 19, 29));
  EXPECT_EQ(boxSum(ii.data(), ii.stride(), 10, 10, Box{-3, -2, 4, 5}), naiveSum(roi, 7, 8, 14, 15));
}

TEST(BoxSum, EqualsNaiveSumForRandomBoxes) {
  const cv::Mat img = test::randomImage(60, 80, 99);
  IntegralImage ii;
  ii.compute(img);
  std::mt19937 rng(3);
  for (int i = 0; i < 500; ++i) {
    const int x0 = std::uniform_int_distribution(0, 79)(rng);
    const int x1 = std::uniform_int_distribution(x0, 79)(rng);
    const int y0 = std::uniform_int_distribution(0, 59)(rng);
    const int y1 = std::uniform_int_distribution(y0, 59)(rng);
    const int cx = std::uniform_int_distribution(0, 79)(rng);
    const int cy = std::uniform_int_distribution(0, 59)(rng);
    const Box b{x0 - cx, y0 - cy, x1 - cx, y1 - cy};
    ASSERT_EQ(boxSum(ii.data(), ii.stride(), cx, cy, b), naiveSum(img, x0, y0, x1, y1));
  }
}

TEST(HessianFilter, EveryFilterSizeEqualsThePixelByPixelFilter) {
  const cv::Mat img = test::randomImage(120, 130, 7);
  IntegralImage ii;
  ii.compute(img);
  for (int octave = 0; octave < 3; ++octave) {
    for (int layer = 0; layer < 5; ++layer) {
      const int size = filterSize(octave, layer);
      if (size > 119) continue;
      const HessianFilter f = HessianFilter::ofSize(size);
      for (const auto& [cx, cy] :
           {std::pair{f.half(), f.half()}, {64, 60}, {129 - f.half(), 119 - f.half()}}) {
        const HessianResponse got = hessianAt(ii.data(), ii.stride(), cx, cy, f);
        const HessianResponse want = naiveHessian(img, cx, cy, size);
        EXPECT_NEAR(got.dxx, want.dxx, 1e-3f * (1 + std::abs(want.dxx))) << "size " << size;
        EXPECT_NEAR(got.dyy, want.dyy, 1e-3f * (1 + std::abs(want.dyy))) << "size " << size;
        EXPECT_NEAR(got.dxy, want.dxy, 1e-3f * (1 + std::abs(want.dxy))) << "size " << size;
      }
    }
  }
}

TEST(HessianFilter, FollowsBaysLayout) {
  const HessianFilter f = HessianFilter::ofSize(9);
  EXPECT_EQ(f.xxOuter.area(), 9 * 5);  // three 3x5 lobes
  EXPECT_EQ(f.xxInner.area(), 3 * 5);
  EXPECT_EQ(f.xyA.area(), 9);  // 3x3 quadrants
  EXPECT_EQ(filterSize(0, 0), 9);
  EXPECT_EQ(filterSize(0, 3), 27);
  EXPECT_EQ(filterSize(1, 0), 15);
  EXPECT_EQ(filterSize(1, 3), 51);
  EXPECT_EQ(filterSize(2, 0), 27);
  EXPECT_EQ(filterSize(2, 3), 99);
  EXPECT_THROW(HessianFilter::ofSize(10), std::invalid_argument);
  EXPECT_THROW(HessianFilter::ofSize(6), std::invalid_argument);
}

TEST(HessianRow, VectorisedRowEqualsSinglePositions) {
  const cv::Mat img = test::randomImage(90, 201, 11);
  IntegralImage ii;
  ii.compute(img);
  SampledTable table;
  for (const int step : {1, 2, 3, 4, 8}) {
    table.assign(ii, step);
    for (const int size : {9, 15, 27, 51}) {
      const HessianFilter f = HessianFilter::ofSize(size);
      const RowKernel k = RowKernel::of(f, table);
      const int y = 44;
      const int j0 = (f.half() + step - 1) / step;
      const int j1 = (200 - f.half()) / step + 1;
      std::vector<float> row(j1, 0.0f);
      hessianDeterminantRow(table.at(y, 0), k, j0, j1, row.data());
      for (int j = j0; j < j1; ++j) {
        const float want = hessianAt(ii.data(), ii.stride(), j * step, y, f).determinant();
        ASSERT_NEAR(row[j], want, 1e-3f * (1 + std::abs(want)))
            << "size " << size << " step " << step;
      }
    }
  }
}

}  // namespace
}  // namespace microsnap::features
