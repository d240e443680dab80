// make_video IMAGE_DIR OUT.avi FPS: the images of a folder, in name order, as a
// Motion-JPEG AVI (OpenCV's own writer), for the tests of microsnap-send
// --video.  Exit 1 naming what failed.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: make_video IMAGE_DIR OUT.avi FPS\n";
    return 1;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(argv[1])) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  cv::VideoWriter out;
  int written = 0;
  for (const auto& f : files) {
    const cv::Mat image = cv::imread(f.string(), cv::IMREAD_COLOR);
    if (image.empty()) continue;
    if (!out.isOpened() &&
        !out.open(argv[2], cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                  std::stod(argv[3]), image.size())) {
      std::cerr << "make_video: cannot write " << argv[2] << "\n";
      return 1;
    }
    out.write(image);
    ++written;
  }
  if (written == 0) {
    std::cerr << "make_video: no image in " << argv[1] << "\n";
    return 1;
  }
  std::cout << "make_video: " << written << " frames to " << argv[2] << "\n";
  return 0;
}
