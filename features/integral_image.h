// Summed-area table of an 8-bit image (Viola and Jones 2001), the basis of
// every box filter and Haar wavelet in U-SURF.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

namespace microsnap::features {

// at(y, x) = sum of img[0..y)[0..x): one leading row and column of zeros, so
// the table is (rows + 1) x (cols + 1).  Entries are kept modulo 2^32, which
// keeps box sums exact (see boxSum) for images of any size.  The storage is
// reused when compute() is called again with an image of the same size.
class IntegralImage {
 public:
  // `gray` must be CV_8UC1 (any stride); an empty image gives an empty table.
  void compute(const cv::Mat& gray);

  [[nodiscard]] const std::uint32_t* data() const { return table_.data(); }
  [[nodiscard]] std::ptrdiff_t stride() const { return cols_ + 1; }
  [[nodiscard]] int rows() const { return rows_; }  // of the image, not the table
  [[nodiscard]] int cols() const { return cols_; }
  [[nodiscard]] std::uint32_t at(int y, int x) const { return table_[y * stride() + x]; }

 private:
  std::vector<std::uint32_t> table_;
  int rows_ = 0;
  int cols_ = 0;
};

}  // namespace microsnap::features
