// What the receiver counted: every datagram it took, refused or used, by cause.
// `microsnap live` prints it as its summary's `receiver` object.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "net/protocol.h"
#include "net/reassembler.h"
#include "net/web_server.h"

namespace microsnap::net {

struct ReceiverStats {
  std::uint64_t datagrams = 0, bytes = 0, accepted = 0;
  std::array<std::uint64_t, static_cast<std::size_t>(Reject::kCount)> rejected{};
  std::string lastMalformed;         // the last malformed datagram: from where, which field
  std::uint64_t unverified = 0;      // tagged, but no key to check with
  std::uint64_t foreignAddress = 0;  // not from acceptFrom
  std::uint64_t otherSession = 0;    // from a second sender while one is streaming
  std::uint64_t beforeHello = 0;     // of a session whose hello has not arrived yet
  std::uint64_t hellos = 0;
  // Sessions taken over from one gone silent (no accepted datagram for the
  // session timeout): a sender that restarted, or a forged hello's session
  // giving way to the real sender.
  std::uint64_t sessionsFollowed = 0;
  bool bye = false;
  std::uint64_t framesComplete = 0, duplicateFragments = 0, staleFragments = 0;
  std::array<std::uint64_t, static_cast<std::size_t>(FrameDrop::kCount)> framesDropped{};
  std::uint64_t framesUnseen = 0;  // frame ids no fragment of arrived
  // Implausible jumps, refused (keyless streams can be forged): fragments whose
  // frame id is far ahead of the session's, gyro readings whose index or time
  // is; and the times a jump was taken as the stream's after a few consistent
  // items (a real stream after a pause, or a receiver that joined late).
  std::uint64_t fragmentsImplausible = 0, frameRebases = 0;
  std::uint64_t gyroImplausible = 0, gyroRebases = 0;
  std::uint64_t byeRefused = 0;
  // Keyed streams: hellos stamped outside the receiver's clock window (or not
  // newer than their session's last), and datagrams whose sequence number the
  // session's anti-replay window has seen or left behind.
  std::uint64_t staleHellos = 0,
                replayed = 0;            // a bye whose counts or sequence cannot be the sender's
  std::uint64_t framesQueueDropped = 0;  // complete, but replaced in the queue by newer ones
  // Answers: Nacks sent, and the fragments (or whole frames) they asked for.
  std::uint64_t nacksSent = 0, fragmentsAsked = 0, framesAsked = 0;
  // Keyed: hello acknowledgements sent, and datagrams refused for not being
  // bound to this receiver's nonce (a replayed capture, or a sender that cannot receive).
  std::uint64_t acksSent = 0, unbound = 0;
  // Forward error correction: parity shards taken, fragments rebuilt from
  // them, and shards that came for frames already complete (or given up).
  std::uint64_t parityShards = 0, fragmentsRebuilt = 0, parityUnneeded = 0;
  // Reports sent to the sender, and what the last ones measured over the
  // last second (five reports): the link's loss before repair (sequence gaps
  // of datagrams expected), the queueing delay (the last report's), and the
  // frames that came complete (their rate and mean size show how the sender
  // adapts its stream).
  std::uint64_t reportsSent = 0;
  double linkLoss = 0, linkDelay_ms = 0, linkFrameRate_hz = 0, linkFrameBytes = 0;
  double nominalFrameRate_hz = 0;  // the hello's (0: it gave none)
  std::uint64_t gyroReadings = 0, gyroLost = 0, gyroGaps = 0, gyroStale = 0;
  std::uint32_t session = 0;
  std::string sender;      // address:port of the current session
  std::string senderName;  // from its hello
  bool hasGyro = false;    // its hello announced a gyroscope
  // With the web page served (live --web): whether the session's sender is a
  // page (its datagrams come over a WebSocket), and the web server's counts.
  bool senderIsPage = false;
  std::optional<WebStats> web;
  std::uint32_t byeFramesSent = 0, byeGyroSent = 0;
  double seconds = 0;         // from the first datagram to the last
  double threadCpu_s = 0;     // CPU time of the receiver thread
  int socketBufferBytes = 0;  // what the kernel granted (Linux reports twice the request)
  [[nodiscard]] std::uint64_t rejectedTotal() const;
  [[nodiscard]] std::uint64_t framesDroppedTotal() const;
  // One JSON object.
  [[nodiscard]] std::string json() const;
  // The counts in words, a line each, for the live window's Source panel.
  [[nodiscard]] std::vector<std::string> lines() const;
};

}  // namespace microsnap::net
