// The sender's own sources as stream items: a camera (index or URL) or a
// video file through cv::VideoCapture, and a folder of image files in name
// order.  Their frames are made stream-ready here (gray JPEG of the stream
// size), the hello gives the source's own size and a camera model from the
// horizontal field of view; the sender scales it to the stream.
#pragma once

#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "app/send/send.h"
#include "app/stream/item_source.h"

namespace microsnap::app {

// A camera (`camera` true: frames stamped as they are taken) or a video file
// (frames at k / fps).  Throws std::runtime_error naming it when it cannot be
// opened or gives no frame.
class CaptureItems : public ItemSource {
 public:
  CaptureItems(const std::string& location, bool camera, const SendConfig& config);

  std::optional<net::StreamItem> next() override;
  void rewind() override;  // a video from its start; a camera has no past and goes on
  [[nodiscard]] std::string name() const override { return location_; }
  [[nodiscard]] std::size_t frames() const override { return frames_; }
  [[nodiscard]] std::size_t position() const override { return static_cast<std::size_t>(k_); }
  [[nodiscard]] double secondsOf(std::int64_t capture_ns) const override;
  [[nodiscard]] std::vector<std::string> status() const override { return {}; }
  [[nodiscard]] bool live() const override { return camera_; }

 private:
  void open();
  bool read(cv::Mat& image);

  std::string location_;
  bool camera_;
  SendConfig config_;
  cv::VideoCapture capture_;
  double fps_ = 24;
  std::size_t frames_ = 0;  // a video's, as its container says; 0 for a camera
  cv::Mat first_;           // read when opened, yielded first
  cv::Size size_, out_;     // the source's, the stream's
  std::int64_t k_ = 0, first_ns_ = 0;
  bool helloDone_ = false, endDone_ = false;
};

// The image files of a folder in name order, at k / fps.  Throws
// std::runtime_error naming the folder when it holds no readable image.
class ImageFolderItems : public ItemSource {
 public:
  ImageFolderItems(const std::string& dir, const SendConfig& config);

  std::optional<net::StreamItem> next() override;
  void rewind() override;
  [[nodiscard]] std::string name() const override { return dir_; }
  [[nodiscard]] std::size_t frames() const override { return files_.size(); }
  [[nodiscard]] std::size_t position() const override { return i_; }
  [[nodiscard]] double secondsOf(std::int64_t capture_ns) const override {
    return 1e-9 * static_cast<double>(capture_ns);
  }
  [[nodiscard]] std::vector<std::string> status() const override { return {}; }
  [[nodiscard]] int skipped() const override { return skipped_; }

 private:
  std::string dir_;
  SendConfig config_;
  std::vector<std::string> files_;
  std::size_t i_ = 0;
  double fps_ = 24;
  cv::Size size_, out_;  // the first readable image's, the stream's
  int skipped_ = 0;
  bool helloDone_ = false, endDone_ = false, saidResized_ = false;
};

// A frame of any depth and channels as the stream carries it: 8-bit gray,
// resized to `out`, JPEG at `quality`.
std::vector<std::uint8_t> streamJpeg(const cv::Mat& image, const cv::Size& out, int quality);

}  // namespace microsnap::app
