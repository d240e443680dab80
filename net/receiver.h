// The receiver: a Boost.Asio UDP socket served by its own thread, feeding a
// ReceiverCore (decode, sessions, reassembly, gyro, counts) with each datagram
// and the kernel's time of its arrival, and the core's items into a
// HandoffQueue.  It never blocks on processing when the queue is NewestWins
// (the oldest frame is dropped instead); with a Block queue it waits, and the
// socket buffer holds what arrives meanwhile.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "net/handoff_queue.h"
#include "net/protocol.h"
#include "net/reassembler.h"
#include "net/receiver_core.h"
#include "net/receiver_stats.h"
#include "net/web_server.h"

namespace microsnap::net {

struct ReceiverConfig {
  // Empty: every address, IPv6 and IPv4 on one dual-stack socket ("::"), or
  // IPv4 alone ("0.0.0.0") when the host has no IPv6.
  std::string bindAddress;
  std::uint16_t port = 5600;  // 0: any free port (see Receiver::port)
  std::string acceptFrom;     // empty: any sender; else only this IP address (v4 or v6)
  Key key;                    // empty: no authentication required
  ReassemblyParams reassembly;
  AnswerParams answers;             // Nacks back to the sender (receiver_core.h)
  bool allowUnbound = false;        // keyed: take senders that cannot be bound (receiver_core.h)
  int socketBufferBytes = 4 << 20;  // asked of the kernel (it may grant less)
  // Also serve the web sender page (net/web_server.h): its WebSockets'
  // datagrams go into the same core as the socket's, and are answered over
  // the WebSocket they came by.
  std::optional<WebConfig> web;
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
  // when the socket cannot be bound, or an address is not one.
  void start();
  // Stops the thread; pushes an EndItem ("stopped") unless the stream already
  // ended (a bye).  The queues stay open: their owner closes them.  Idempotent.
  void stop();
  [[nodiscard]] std::uint16_t port() const;
  // What the socket is bound to, as "[::]:5600" or "0.0.0.0:5600".
  [[nodiscard]] std::string boundEndpoint() const;
  [[nodiscard]] ReceiverStats stats() const;
  // Seconds since the current session's last accepted datagram arrived; a
  // negative value before any session.
  [[nodiscard]] double silence_s() const;

  // With the web page served: the server (its URL, token and certificate;
  // read them after start()), and a text line for every page connected
  // (from any thread; while more than kMaxWebQueuedMessages wait for the
  // receiver's thread, the new one is dropped).
  [[nodiscard]] const WebServer* web() const;
  void toPages(std::string line);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace microsnap::net
