// The bounded hand-off between the thread that receives (or reads) a stream
// and the thread that processes it.  Frames are what is bounded: live, the
// newest frame wins and the oldest queued one is dropped and counted (late
// frames are worth less than current ones); replay, the producer waits, so
// nothing is ever dropped.  Gyro items are small and never dropped for a
// frame; they have their own, larger bound.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

#include "net/stream.h"

namespace microsnap::net {

class HandoffQueue {
 public:
  enum class Policy { NewestWins, Block };
  HandoffQueue(std::size_t frameCapacity, Policy policy, std::size_t otherCapacity = 8192);

  // Queues an item.  Under Block it waits while the queue is full; it returns
  // false (and drops the item) only once the queue is closed.
  bool push(StreamItem item);
  // The oldest item; nullopt after `timeout`, or when closed and empty.
  std::optional<StreamItem> pop(std::chrono::milliseconds timeout);
  // Wakes every waiter; pop still returns what is queued, push refuses.
  void close();

  [[nodiscard]] bool closed() const;
  [[nodiscard]] std::uint64_t droppedFrames() const;  // NewestWins only
  [[nodiscard]] std::uint64_t droppedOther() const;   // beyond otherCapacity
  [[nodiscard]] std::size_t size() const;

 private:
  std::size_t frameCapacity_, otherCapacity_;
  Policy policy_;
  mutable std::mutex mutex_;
  std::condition_variable notEmpty_, notFull_;
  std::deque<StreamItem> items_;
  std::size_t frames_ = 0;  // FrameItems in items_
  bool closed_ = false;
  std::uint64_t droppedFrames_ = 0, droppedOther_ = 0;
};

}  // namespace microsnap::net
