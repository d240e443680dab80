#include "net/handoff_queue.h"

#include <algorithm>
#include <stdexcept>

namespace microsnap::net {

namespace {
bool isFrame(const StreamItem& item) {
  return std::holds_alternative<FrameItem>(item);
}
}  // namespace

HandoffQueue::HandoffQueue(std::size_t frameCapacity, Policy policy, std::size_t otherCapacity)
    : frameCapacity_(frameCapacity), otherCapacity_(otherCapacity), policy_(policy) {
  if (frameCapacity_ == 0 || otherCapacity_ == 0) {
    throw std::invalid_argument("HandoffQueue: capacities must be positive");
  }
}

bool HandoffQueue::push(StreamItem item) {
  std::unique_lock lock(mutex_);
  const bool frame = isFrame(item);
  if (frame) {
    if (policy_ == Policy::Block) {
      notFull_.wait(lock, [&] { return closed_ || frames_ < frameCapacity_; });
    } else if (frames_ >= frameCapacity_ && !closed_) {
      // Newest wins: the oldest queued frame goes, the gyro around it stays.
      const auto oldest = std::find_if(items_.begin(), items_.end(), isFrame);
      items_.erase(oldest);
      --frames_;
      ++droppedFrames_;
    }
  } else if (items_.size() - frames_ >= otherCapacity_ && !closed_) {
    if (policy_ == Policy::Block) {
      notFull_.wait(lock, [&] { return closed_ || items_.size() - frames_ < otherCapacity_; });
    } else {
      const auto oldest = std::find_if(items_.begin(), items_.end(),
                                       [](const StreamItem& i) { return !isFrame(i); });
      items_.erase(oldest);
      ++droppedOther_;
    }
  }
  if (closed_) return false;
  frames_ += frame ? 1 : 0;
  items_.push_back(std::move(item));
  notEmpty_.notify_one();
  return true;
}

std::optional<StreamItem> HandoffQueue::pop(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!notEmpty_.wait_for(lock, timeout, [&] { return closed_ || !items_.empty(); })) return {};
  if (items_.empty()) return {};
  StreamItem item = std::move(items_.front());
  items_.pop_front();
  frames_ -= isFrame(item) ? 1 : 0;
  notFull_.notify_all();
  return item;
}

void HandoffQueue::close() {
  std::lock_guard lock(mutex_);
  closed_ = true;
  notEmpty_.notify_all();
  notFull_.notify_all();
}

bool HandoffQueue::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

std::uint64_t HandoffQueue::droppedFrames() const {
  std::lock_guard lock(mutex_);
  return droppedFrames_;
}

std::uint64_t HandoffQueue::droppedOther() const {
  std::lock_guard lock(mutex_);
  return droppedOther_;
}

std::size_t HandoffQueue::size() const {
  std::lock_guard lock(mutex_);
  return items_.size();
}

}  // namespace microsnap::net
