// A live stream as an ItemSource: the items a net::Receiver hands on through
// its HandoffQueue.  next() waits a little for one (nothing yet: nullopt, and
// waiting() holds); the sender's bye, or the queue closed, ends it.  Its
// frames are stamped by the sender as they are taken: they are neither paced
// nor rewound.
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "app/stream/item_source.h"
#include "app/stream/session_rule.h"
#include "net/handoff_queue.h"

namespace microsnap::app {

class QueueItems : public ItemSource {
 public:
  using Lines = std::function<std::vector<std::string>()>;
  // `name` for the Source panel ("live [::]:5600"); `lines` (may be empty):
  // the receiver's counts there.  `wait`: how long next() waits for an item.
  QueueItems(net::HandoffQueue& queue, std::string name, Lines lines = {},
             std::chrono::milliseconds wait = std::chrono::milliseconds(20))
      : queue_(queue), name_(std::move(name)), lines_(std::move(lines)), wait_(wait) {}

  std::optional<net::StreamItem> next() override;
  [[nodiscard]] bool waiting() const override { return !ended_; }
  void rewind() override {}  // nothing to go back to: canRewind() is false
  [[nodiscard]] bool canRewind() const override { return false; }
  [[nodiscard]] std::string name() const override { return name_; }
  [[nodiscard]] std::size_t frames() const override { return 0; }
  [[nodiscard]] std::size_t position() const override { return position_; }
  // Seconds after the origin (the world frame's time) of the hello in force,
  // by the processing's session rule.
  [[nodiscard]] double secondsOf(std::int64_t capture_ns) const override;
  [[nodiscard]] std::vector<std::string> status() const override {
    return lines_ ? lines_() : std::vector<std::string>{};
  }
  [[nodiscard]] bool live() const override { return true; }

 private:
  net::HandoffQueue& queue_;
  std::string name_;
  Lines lines_;
  std::chrono::milliseconds wait_;
  SessionRule rule_;
  std::size_t position_ = 0;
  bool ended_ = false;
};

}  // namespace microsnap::app
