// A live camera's frames with a gyroscope's readings merged in time order:
// the hello says the gyro's nominal rate, and before each frame come the
// readings stamped up to the frame's time (those before the hello are left
// out).  Both are stamped with this machine's steady clock; the receiver
// estimates the offset between the two (graph/clock_offset.h).
#pragma once

#include <memory>
#include <optional>

#include "app/send/gyro_feed.h"
#include "app/stream/item_source.h"

namespace microsnap::app {

class GyroMergedItems : public ItemSource {
 public:
  GyroMergedItems(std::unique_ptr<ItemSource> camera, std::unique_ptr<GyroFeed> gyro,
                  double rate_hz);

  std::optional<net::StreamItem> next() override;
  void rewind() override;
  [[nodiscard]] bool canRewind() const override { return camera_->canRewind(); }
  [[nodiscard]] std::string name() const override { return camera_->name(); }
  [[nodiscard]] std::size_t frames() const override { return camera_->frames(); }
  [[nodiscard]] std::size_t position() const override { return camera_->position(); }
  [[nodiscard]] double secondsOf(std::int64_t capture_ns) const override {
    return camera_->secondsOf(capture_ns);
  }
  // The camera's lines, then the gyro's counts (GyroFeed::summary).
  [[nodiscard]] std::vector<std::string> status() const override;
  [[nodiscard]] int skipped() const override { return camera_->skipped(); }
  [[nodiscard]] bool live() const override { return camera_->live(); }

 private:
  std::unique_ptr<ItemSource> camera_;
  std::unique_ptr<GyroFeed> gyro_;
  double rate_hz_;
  std::optional<net::StreamItem> frame_;  // the frame whose readings went first
};

}  // namespace microsnap::app
