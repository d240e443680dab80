#include "app/stream/queue_items.h"

namespace microsnap::app {

std::optional<net::StreamItem> QueueItems::next() {
  if (ended_) return std::nullopt;
  std::optional<net::StreamItem> item = queue_.pop(wait_);
  if (!item && queue_.closed()) {
    item = queue_.pop(std::chrono::milliseconds(0));  // pushed just before it was closed
    ended_ = !item;
  }
  if (!item) return std::nullopt;
  if (const auto* h = std::get_if<net::HelloItem>(&*item)) {
    rule_.onHello(*h, position_ > 0);
  } else if (std::holds_alternative<net::FrameItem>(*item)) {
    ++position_;
  } else if (std::holds_alternative<net::EndItem>(*item)) {
    ended_ = true;
  }
  return item;
}

double QueueItems::secondsOf(std::int64_t capture_ns) const {
  const double origin_ns = rule_.hello() ? static_cast<double>(rule_.hello()->origin_ns) : 0.0;
  return 1e-9 * (static_cast<double>(capture_ns) - origin_ns);
}

}  // namespace microsnap::app
