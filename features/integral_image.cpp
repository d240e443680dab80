#include "integral_image.h"

#include <stdexcept>

namespace microsnap::features {

void IntegralImage::compute(const cv::Mat& gray) {
  if (!gray.empty() && gray.type() != CV_8UC1) {
    throw std::invalid_argument("IntegralImage: expected an 8-bit single-channel image");
  }
  rows_ = gray.rows;
  cols_ = gray.cols;
  if (gray.empty()) {
    rows_ = cols_ = 0;
    table_.clear();
    return;
  }
  const std::ptrdiff_t s = stride();
  table_.resize(static_cast<std::size_t>(rows_ + 1) * s);
  std::fill_n(table_.begin(), s, 0u);
  for (int y = 0; y < rows_; ++y) {
    const std::uint8_t* src = gray.ptr<std::uint8_t>(y);
    const std::uint32_t* above = table_.data() + y * s;
    std::uint32_t* row = table_.data() + (y + 1) * s;
    row[0] = 0;
    std::uint32_t running = 0;
    for (int x = 0; x < cols_; ++x) {
      running += src[x];
      row[x + 1] = above[x + 1] + running;
    }
  }
}

}  // namespace microsnap::features
