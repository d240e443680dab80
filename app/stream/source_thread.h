// A source's items handed to a HandoffQueue from their own std::jthread,
// paced by their timestamps (or as fast as the consumer takes them): replay
// reads a recording this way, so its disk reads and decoding overlap the
// processing.  Stopping (the destructor, or stop()) closes the queue, so a
// push waiting for room returns at once; the consumer then sees the end.
#pragma once

#include <stop_token>
#include <thread>

#include "app/stream/item_source.h"
#include "app/stream/pacer.h"
#include "net/handoff_queue.h"

namespace microsnap::app {

class SourceThread {
 public:
  // `speed`: times real time; 0 as fast as the queue takes them.
  SourceThread(ItemSource& items, double speed, net::HandoffQueue& queue)
      : items_(items), speed_(speed), queue_(queue) {
    thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
  }
  ~SourceThread() { stop(); }
  // Stops the thread (if the consumer stopped early) and waits for it; after
  // stop() the items' problems() are complete.
  void stop() {
    thread_.request_stop();
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run(std::stop_token stop) {
    const std::stop_callback unblock(stop, [this] { queue_.close(); });
    Pacer pacer(items_.live() ? 0.0 : speed_);
    while (auto item = items_.next()) {
      if (const auto* f = std::get_if<net::FrameItem>(&*item)) {
        pacer.waitFor(items_.secondsOf(f->capture_ns), [&] { return stop.stop_requested(); });
      }
      if (!queue_.push(std::move(*item))) return;
    }
    queue_.close();  // everything is in: the consumer ends after taking it
  }

  ItemSource& items_;
  double speed_;
  net::HandoffQueue& queue_;
  std::jthread thread_;
};

}  // namespace microsnap::app
