// make_y4m IMAGE_DIR OUT.y4m FPS FRAMES: the first FRAMES images of a folder,
// in the order of their names as numbers (a recording's are its timestamps in
// ns: 9 s sorts before 10 s, which as text it would not), as a gray YUV4MPEG2 clip (4:2:0, chroma
// neutral): what chromium's fake camera plays (--use-file-for-fake-video-capture), for the browser
// test of the web sender.  Exit 1 naming what failed.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: make_y4m IMAGE_DIR OUT.y4m FPS FRAMES\n";
    return 1;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(argv[1])) files.push_back(e.path());
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    const std::string x = a.filename().string(), y = b.filename().string();
    return x.size() != y.size() ? x.size() < y.size() : x < y;
  });
  const std::size_t frames = std::stoul(argv[4]);
  if (files.size() < frames) {
    std::cerr << "make_y4m: " << argv[1] << " has " << files.size() << " images, not " << frames
              << "\n";
    return 1;
  }
  std::ofstream out(argv[2], std::ios::binary);
  cv::Size size;
  for (std::size_t i = 0; i < frames; ++i) {
    const cv::Mat gray = cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE);
    if (gray.empty() || gray.cols % 2 || gray.rows % 2 || (i > 0 && gray.size() != size)) {
      std::cerr << "make_y4m: cannot use " << files[i] << "\n";
      return 1;
    }
    if (i == 0) {
      size = gray.size();
      out << "YUV4MPEG2 W" << size.width << " H" << size.height << " F" << argv[3]
          << ":1 Ip A1:1 C420jpeg\n";
    }
    out << "FRAME\n";
    out.write(reinterpret_cast<const char*>(gray.data), static_cast<std::streamsize>(gray.total()));
    const std::string chroma(static_cast<std::size_t>(size.area() / 2), static_cast<char>(128));
    out.write(chroma.data(), static_cast<std::streamsize>(chroma.size()));
  }
  if (!out.flush()) {
    std::cerr << "make_y4m: cannot write " << argv[2] << "\n";
    return 1;
  }
  std::cout << "make_y4m: " << frames << " frames to " << argv[2] << "\n";
  return 0;
}
