// The sending side of the protocol: packs hello, frames, gyro readings and
// bye into datagrams and sends them over UDP (Boost.Asio, blocking sends).
// Pacing is the caller's: the sender sends what it is given, when.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "net/protocol.h"
#include "net/rate_control.h"

namespace microsnap::net {

struct SenderStats {
  std::uint64_t datagrams = 0, bytes = 0, frames = 0, gyroReadings = 0, hellos = 0;
  // Answers: Nacks taken, fragments sent again, and answers refused (not a
  // Nack of this session, a frame no longer kept, or a fragment already sent
  // again kMaxResends times).
  std::uint64_t nacks = 0, resent = 0, answersRefused = 0;
  std::uint64_t acks = 0;  // keyed: hello acknowledgements taken (the session bound to a receiver)
  std::uint64_t reports = 0, parity = 0;  // the receiver's reports taken; parity shards sent
  std::uint64_t gyroCopies = 0;           // gyro readings sent a second time (parity on)
};

class Sender {
 public:
  // Resolves host:port (throws std::runtime_error naming them when it cannot).
  // `session` 0 picks a random one.
  Sender(const std::string& host, std::uint16_t port, Key key, std::uint32_t session = 0);
  ~Sender();
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;

  // Sends `h` stamped with the real-time clock now and at the session's start.
  void hello(const Hello& h);
  // Sends a frame's fragments, then its parity (as rateControl says: none,
  // adaptive from the receiver's reports, or fixed); returns its frame id
  // (0, 1, 2, ... per session).
  // With a spread, the fragments are paced evenly over that time instead of
  // leaving in one burst (a burst can overrun the receiver's socket buffer or
  // a WLAN access point's queue).
  std::uint32_t frame(std::span<const std::uint8_t> jpeg, std::int64_t capture_ns,
                      std::chrono::nanoseconds spread = std::chrono::nanoseconds(0));
  // Sends readings in batches of at most kMaxGyroPerBatch.  While parity is
  // on (the link loses), each batch goes once more in the middle of the next
  // frame's fragments (or before the bye): gyro has no parity of its own, and
  // a copy arrives before the frame it leads up to can be complete.
  void gyro(std::span<const GyroReading> readings);
  // The last word (three copies while parity is on: the link loses).
  void bye();

  // A receiver's answer (a datagram): a Nack of this session has the named
  // fragments of a recent frame sent again, each at most kMaxResends times; a
  // Report goes to the rate control; a keyed session's HelloAck binds every
  // datagram after it to the receiver's nonce (boundKey); anything else is
  // refused and counted.  Thread-safe with
  // the sending calls.
  void answer(std::span<const std::uint8_t> datagram);
  // The parity and rate policy (none until set: adaptive parity needs the
  // receiver's reports, so a sender that reads no answers keeps it off or
  // fixed), and where it stands: the parity sent, and the JPEG quality step and
  // frame rate divisor the caller should follow.
  void setRateControl(RateControl::Params p);
  [[nodiscard]] RateState rate() const;
  // Whether a receiver has answered this session (a report, a Nack or an
  // acknowledgement): its hello came.  Until then a sender that reads the
  // answers sends its hello with every frame.
  [[nodiscard]] bool heard() const;
  // Keyed: whether a receiver has bound the session, waiting up to `timeout` for it.
  bool waitBound(std::chrono::milliseconds timeout);
  // Reads the receiver's answers from the socket on a thread of its own
  // (until the sender is destroyed), datagrams from the target's address
  // only, and takes them (answer); with `handler`, hands them to it instead
  // (a relay passing them on).
  void listenForAnswers(std::function<void(std::span<const std::uint8_t>)> handler = {});
  static constexpr std::size_t kKeptFrames = 16;  // frames whose datagrams are kept for answers
  static constexpr int kMaxResends = 3;

  // Sends raw bytes as one datagram (tests: garbage, replays of datagrams).
  void raw(std::span<const std::uint8_t> datagram);
  // Every datagram the sender builds passes through here instead of the socket
  // when set (tests: a fault injector in the same process).
  void setTap(std::function<void(std::vector<std::uint8_t>)> tap);

  [[nodiscard]] std::uint32_t session() const;
  [[nodiscard]] const SenderStats& stats() const;
  // The sender's monotonic clock, ns (steady_clock).
  static std::int64_t now_ns();

 private:
  std::vector<std::uint8_t> send(const Payload& payload);
  void sendGyroCopies();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace microsnap::net
