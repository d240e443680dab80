#include "net/link_relay.h"

namespace microsnap::net {

LinkRelay::LinkRelay(const LinkSpec& spec, Deliver deliver)
    : model_(spec),
      deliver_(std::move(deliver)),
      immediate_(spec.delay_ms == 0 && spec.jitter_ms == 0 &&
                 (spec.reorder == 0 || spec.reorderDelay_ms == 0)) {
  if (!immediate_) thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

LinkRelay::~LinkRelay() {
  if (thread_.joinable()) {
    flush();
    thread_.request_stop();
    thread_.join();
  }
}

void LinkRelay::send(Bytes datagram) {
  std::unique_lock lock(mutex_);
  const std::vector<double> delays = model_.next();
  if (immediate_) {
    for (std::size_t i = 0; i < delays.size(); ++i) {
      bytesDelivered_ += datagram.size();
      deliver_(datagram);  // under the lock: deliveries keep the senders' order
    }
    return;
  }
  const auto now = Clock::now();
  for (const double d : delays) {
    const auto at = now + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double, std::milli>(d));
    due_.push({at, order_++, datagram});
    ++inFlight_;
  }
  changed_.notify_all();
}

void LinkRelay::flush() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return inFlight_ == 0; });
}

LinkModel::Counts LinkRelay::counts() const {
  std::lock_guard lock(mutex_);
  return model_.counts();
}

std::uint64_t LinkRelay::bytesDelivered() const {
  std::lock_guard lock(mutex_);
  return bytesDelivered_;
}

void LinkRelay::run(std::stop_token stop) {
  std::unique_lock lock(mutex_);
  while (!stop.stop_requested()) {
    if (due_.empty()) {
      changed_.wait(lock, stop, [&] { return !due_.empty(); });
      continue;
    }
    const Clock::time_point at = due_.top().at;
    if (Clock::now() < at) {
      changed_.wait_until(lock, stop, at, [&] { return !due_.empty() && due_.top().at < at; });
      continue;
    }
    Due d = due_.top();
    due_.pop();
    bytesDelivered_ += d.bytes.size();
    lock.unlock();
    deliver_(d.bytes);
    lock.lock();
    --inFlight_;
    changed_.notify_all();
  }
}

}  // namespace microsnap::net
