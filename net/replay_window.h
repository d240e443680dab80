// The anti-replay window of a keyed session (as IPsec's and DTLS's): the
// highest sequence number seen and a bitmap of the kBits below it.  A datagram
// passes once; a repeat, or one older than the window, is a replay.  The HMAC
// makes the sequence number the sender's own, so only a captured datagram can
// come again, and it cannot move the window.
#pragma once

#include <bitset>
#include <cstdint>

namespace microsnap::net {

class ReplayWindow {
 public:
  // 256 datagrams: a few frames' fragments may come reordered without loss.
  static constexpr std::uint32_t kBits = 256;

  // True the first time `sequence` comes (and it is marked seen); false for a
  // repeat or a number older than the window.  Sequence numbers grow by one
  // per datagram and a session ends before they would wrap (2^32 datagrams,
  // 18 days at the design point).
  bool accept(std::uint32_t sequence);

 private:
  bool any_ = false;
  std::uint32_t top_ = 0;
  std::bitset<kBits> seen_;  // bit i: top_ - i was seen
};

}  // namespace microsnap::net
