// png_check FILE WIDTH HEIGHT: exit 0 when FILE is a WIDTH x HEIGHT image
// that is not blank (its grey levels vary), else 1 with what is wrong.  Used
// by the window test to check the screenshot independently of the app.
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: png_check FILE WIDTH HEIGHT\n";
    return 2;
  }
  const cv::Mat image = cv::imread(argv[1], cv::IMREAD_GRAYSCALE);
  if (image.empty()) {
    std::cerr << argv[1] << ": not a readable image\n";
    return 1;
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  std::cout << argv[1] << ": " << image.cols << "x" << image.rows << ", grey mean " << mean[0]
            << ", stddev " << stddev[0] << "\n";
  if (image.cols != std::stoi(argv[2]) || image.rows != std::stoi(argv[3])) {
    std::cerr << "wrong size\n";
    return 1;
  }
  if (stddev[0] < 10.0) {  // a blank or near-uniform window
    std::cerr << "blank\n";
    return 1;
  }
  return 0;
}
