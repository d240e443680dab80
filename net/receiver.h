// The receiver: a Boost.Asio UDP socket served by its own thread.  It checks
// every datagram (decode), reassembles frames, follows the gyro sequence, and
// pushes hello, frames, gyro and the end of the stream into a HandoffQueue.
// It never blocks on processing (a NewestWins queue drops instead) and it
// keeps counts of everything it refused, by cause.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "net/handoff_queue.h"
#include "net/protocol.h"
#include "net/reassembler.h"

namespace microsnap::net {

struct ReceiverConfig {
  std::string bindAddress = "0.0.0.0";
  std::uint16_t port = 5600;  // 0: any free port (see Receiver::port)
  std::string acceptFrom;     // empty: any sender; else only this IP address
  Key key;                    // empty: no authentication required
  ReassemblyParams reassembly;
  int socketBufferBytes = 4 << 20;  // asked of the kernel (it may grant less)
};

struct ReceiverStats {
  std::uint64_t datagrams = 0, bytes = 0, accepted = 0;
  std::array<std::uint64_t, static_cast<std::size_t>(Reject::kCount)> rejected{};
  std::uint64_t unverified = 0;      // tagged, but no key to check with
  std::uint64_t foreignAddress = 0;  // not from acceptFrom
  std::uint64_t otherSession = 0;    // from a second sender while one is streaming
  std::uint64_t beforeHello = 0;     // of a session whose hello has not arrived yet
  std::uint64_t hellos = 0;
  bool bye = false;
  std::uint64_t framesComplete = 0, duplicateFragments = 0, staleFragments = 0;
  std::array<std::uint64_t, static_cast<std::size_t>(FrameDrop::kCount)> framesDropped{};
  std::uint64_t framesUnseen = 0;        // frame ids no fragment of arrived
  std::uint64_t framesQueueDropped = 0;  // complete, but replaced in the queue by newer ones
  std::uint64_t gyroReadings = 0, gyroLost = 0, gyroGaps = 0, gyroStale = 0;
  std::uint32_t session = 0;
  std::string sender;      // address:port of the current session
  std::string senderName;  // from its hello
  bool hasGyro = false;    // its hello announced a gyroscope
  std::uint32_t byeFramesSent = 0, byeGyroSent = 0;
  double seconds = 0;         // from the first datagram to the last
  double threadCpu_s = 0;     // CPU time of the receiver thread
  int socketBufferBytes = 0;  // what the kernel granted (Linux reports twice the request)
  [[nodiscard]] std::uint64_t rejectedTotal() const;
  [[nodiscard]] std::uint64_t framesDroppedTotal() const;
  // One JSON object.
  [[nodiscard]] std::string json() const;
};

class Receiver {
 public:
  // Items go to `out`; when `copy` is set, every item goes there too (a
  // recorder: it sees every frame even when processing falls behind).
  Receiver(ReceiverConfig config, HandoffQueue& out, HandoffQueue* copy = nullptr);
  ~Receiver();
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;

  // Binds and starts the thread; std::runtime_error naming address and port
  // when the socket cannot be bound.
  void start();
  // Stops the thread; pushes an EndItem ("stopped") unless the stream already
  // ended (a bye).  The queues stay open: their owner closes them.  Idempotent.
  void stop();
  [[nodiscard]] std::uint16_t port() const;
  [[nodiscard]] ReceiverStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace microsnap::net
