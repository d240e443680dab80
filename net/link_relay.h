// An in-process relay that passes datagrams through a LinkModel: each is
// lost, delayed, duplicated or reordered as the model says, then handed to
// `deliver` (a socket to the receiver, or a test's collector) from the
// relay's own std::jthread at its due time.  Deliveries go in the order of
// their due times (ties in the order sent), whatever the machine's load:
// only how late they go depends on it.  A link without delays delivers on
// the caller's thread at once.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <queue>
#include <thread>
#include <vector>

#include "net/link_model.h"

namespace microsnap::net {

class LinkRelay {
 public:
  using Bytes = std::vector<std::uint8_t>;
  using Deliver = std::function<void(const Bytes&)>;
  LinkRelay(const LinkSpec& spec, Deliver deliver);
  ~LinkRelay();  // delivers what is still due, then stops
  LinkRelay(const LinkRelay&) = delete;
  LinkRelay& operator=(const LinkRelay&) = delete;

  // One datagram from the sender (thread-safe).
  void send(Bytes datagram);
  // Waits until everything sent so far has been delivered.
  void flush();

  [[nodiscard]] LinkModel::Counts counts() const;
  [[nodiscard]] std::uint64_t bytesDelivered() const;

 private:
  using Clock = std::chrono::steady_clock;
  struct Due {
    Clock::time_point at;
    std::uint64_t order = 0;
    Bytes bytes;
    bool operator>(const Due& o) const { return at != o.at ? at > o.at : order > o.order; }
  };
  void run(std::stop_token stop);

  mutable std::mutex mutex_;
  std::condition_variable_any changed_;
  LinkModel model_;
  Deliver deliver_;
  bool immediate_;
  std::priority_queue<Due, std::vector<Due>, std::greater<>> due_;
  std::uint64_t order_ = 0, bytesDelivered_ = 0, inFlight_ = 0;
  std::jthread thread_;  // last: it uses everything above
};

}  // namespace microsnap::net
