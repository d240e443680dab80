#include "app/send/gyro_items.h"

namespace microsnap::app {

GyroMergedItems::GyroMergedItems(std::unique_ptr<ItemSource> camera, std::unique_ptr<GyroFeed> gyro,
                                 double rate_hz)
    : camera_(std::move(camera)), gyro_(std::move(gyro)), rate_hz_(rate_hz) {}

std::optional<net::StreamItem> GyroMergedItems::next() {
  if (frame_) {
    std::optional<net::StreamItem> f = std::move(frame_);
    frame_.reset();
    return f;
  }
  std::optional<net::StreamItem> item = camera_->next();
  problems_ = camera_->problems();
  if (!item) return item;
  if (auto* h = std::get_if<net::HelloItem>(&*item)) {
    h->hello.gyroRate_hz = rate_hz_;
    (void)gyro_->take(h->hello.origin_ns);  // before the stream began
  } else if (auto* f = std::get_if<net::FrameItem>(&*item)) {
    std::vector<net::GyroReading> readings = gyro_->take(f->capture_ns);
    if (!readings.empty()) {
      frame_ = std::move(item);
      return net::GyroItem{std::move(readings)};
    }
  }
  return item;
}

void GyroMergedItems::rewind() {
  frame_.reset();
  camera_->rewind();
}

std::vector<std::string> GyroMergedItems::status() const {
  std::vector<std::string> lines = camera_->status();
  lines.push_back(gyro_->summary());
  return lines;
}

}  // namespace microsnap::app
