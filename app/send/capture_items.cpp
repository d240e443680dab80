#include "app/send/capture_items.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "app/stream/stream_processor.h"
#include "features/camera_model.h"
#include "net/sender.h"

namespace microsnap::app {

namespace {

// The hello of a source without intrinsics: its size, a pinhole camera from
// the horizontal field of view, no gyroscope.
net::Hello fovHello(const cv::Size& size, double hfov_deg, double fps, std::int64_t origin_ns) {
  net::Hello h;
  copyIntrinsics(features::PinholeCamera::fromHorizontalFov(size.width, size.height, hfov_deg), h);
  h.frameRate_hz = fps;
  h.origin_ns = origin_ns;
  return h;
}

cv::Mat toGray8(const cv::Mat& image) {
  cv::Mat gray = image;
  if (gray.channels() == 3) {
    cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
  } else if (gray.channels() == 4) {
    cv::cvtColor(gray, gray, cv::COLOR_BGRA2GRAY);
  }
  if (gray.depth() == CV_16U) {
    gray.convertTo(gray, CV_8U, 1.0 / 257.0);
  } else if (gray.depth() != CV_8U) {
    cv::normalize(gray, gray, 0, 255, cv::NORM_MINMAX, CV_8U);
  }
  return gray;
}

}  // namespace

std::vector<std::uint8_t> streamJpeg(const cv::Mat& image, const cv::Size& out, int quality) {
  cv::Mat gray = toGray8(image);
  if (gray.size() != out) cv::resize(gray, gray, out, 0, 0, cv::INTER_AREA);
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", gray, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality});
  return jpeg;
}

CaptureItems::CaptureItems(const std::string& location, bool camera, const SendConfig& config)
    : location_(location), camera_(camera), config_(config) {
  open();
  const double fileFps = capture_.get(cv::CAP_PROP_FPS);
  fps_ = config.fps > 0 ? config.fps : (fileFps > 0 && fileFps < 1000 ? fileFps : 24.0);
  const double count = camera_ ? 0 : capture_.get(cv::CAP_PROP_FRAME_COUNT);
  frames_ = count > 0 && count < 1e9 ? static_cast<std::size_t>(count) : 0;
  size_ = first_.size();
  out_ = streamSize(size_, config_);
}

void CaptureItems::open() {
  const std::string what = camera_ ? "camera '" : "video '";
  const bool numeric = camera_ && !location_.empty() && location_.size() < 9 &&
                       std::all_of(location_.begin(), location_.end(), ::isdigit);
  const bool opened = numeric ? capture_.open(std::stoi(location_)) : capture_.open(location_);
  if (!opened || !capture_.isOpened())
    throw std::runtime_error("cannot open " + what + location_ + "'");
  // The first frame tells the source's size (the properties may not, before a read).
  if (!read(first_)) throw std::runtime_error(what + location_ + "' gives no frame");
}

bool CaptureItems::read(cv::Mat& image) {
  for (int tries = 0; tries < 3; ++tries) {
    if (capture_.read(image) && !image.empty()) return true;
    if (!camera_) return false;  // the end of the file
  }
  return false;
}

std::optional<net::StreamItem> CaptureItems::next() {
  if (!helloDone_) {
    helloDone_ = true;
    first_ns_ = camera_ ? net::Sender::now_ns() : 0;
    net::Hello h = fovHello(size_, config_.hfov_deg, fps_, first_ns_);
    return net::HelloItem{h, location_};
  }
  cv::Mat image;
  if (!first_.empty()) {
    image = std::move(first_);
    first_.release();
  } else if (endDone_ || !read(image)) {
    if (endDone_) return std::nullopt;
    endDone_ = true;
    if (camera_) problems_.push_back("the camera stopped delivering frames");
    return net::EndItem{camera_ ? "the camera stopped" : "end of video"};
  }
  net::FrameItem f;
  f.frameId = static_cast<std::uint32_t>(k_);
  f.capture_ns =
      camera_ ? net::Sender::now_ns()
              : static_cast<std::int64_t>(std::llround(static_cast<double>(k_) * 1e9 / fps_));
  ++k_;
  f.bytes = streamJpeg(image, out_, config_.quality > 0 ? config_.quality : 90);
  f.source = location_;
  return f;
}

void CaptureItems::rewind() {
  helloDone_ = endDone_ = false;
  k_ = 0;
  if (camera_) return;
  capture_.release();
  open();
}

double CaptureItems::secondsOf(std::int64_t capture_ns) const {
  return 1e-9 * static_cast<double>(capture_ns - first_ns_);
}

ImageFolderItems::ImageFolderItems(const std::string& dir, const SendConfig& config)
    : dir_(dir), config_(config) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw std::runtime_error("image folder '" + dir + "' is not a folder");
  }
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".pgm" ||
                                ext == ".bmp" || ext == ".tif" || ext == ".tiff")) {
      files_.push_back(e.path().string());
    }
  }
  std::sort(files_.begin(), files_.end());
  if (files_.empty()) throw std::runtime_error("image folder '" + dir + "' has no images");
  fps_ = config.fps > 0 ? config.fps : 24.0;
  // The folder's camera is the first readable image's (later ones of another
  // size are resized to the stream's size, said once).
  for (const std::string& f : files_) {
    const cv::Mat m = cv::imread(f, cv::IMREAD_UNCHANGED);
    if (!m.empty()) {
      size_ = m.size();
      break;
    }
  }
  if (size_.empty()) throw std::runtime_error("image folder '" + dir + "' has no readable image");
  out_ = streamSize(size_, config_);
}

std::optional<net::StreamItem> ImageFolderItems::next() {
  if (!helloDone_) {
    helloDone_ = true;
    return net::HelloItem{fovHello(size_, config_.hfov_deg, fps_, 0), dir_};
  }
  while (i_ < files_.size()) {
    const std::size_t i = i_++;
    const cv::Mat image = cv::imread(files_[i], cv::IMREAD_UNCHANGED);
    if (image.empty()) {
      problems_.push_back(files_[i] + ": not a readable image; skipped");
      ++skipped_;
      continue;
    }
    if (image.size() != size_ && !saidResized_) {
      saidResized_ = true;
      problems_.push_back(files_[i] + ": " + std::to_string(image.cols) + "x" +
                          std::to_string(image.rows) + ", not the folder's " +
                          std::to_string(size_.width) + "x" + std::to_string(size_.height) +
                          " (its first image's): such images are resized to it");
    }
    net::FrameItem f;
    f.frameId = static_cast<std::uint32_t>(i);
    f.capture_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(i) * 1e9 / fps_));
    f.bytes = streamJpeg(image, out_, config_.quality > 0 ? config_.quality : 90);
    f.source = files_[i];
    return f;
  }
  if (endDone_) return std::nullopt;
  endDone_ = true;
  return net::EndItem{"end of the image folder"};
}

void ImageFolderItems::rewind() {
  helloDone_ = endDone_ = saidResized_ = false;
  i_ = 0;
  skipped_ = 0;
  problems_.clear();
}

}  // namespace microsnap::app
