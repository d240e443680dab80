// When each datagram arrived, as the receiver thread can best tell.
//
// The kernel stamps a datagram as it reaches the socket (SO_TIMESTAMPNS, real
// time), so a datagram that waited while the receiver was busy keeps its true
// arrival.  That stamp is not always there or not always true: the kernel may
// enable timestamping only some time after the socket asks for it, and then
// stamps a datagram when it is read.  So a second rule bounds the first: time
// the receiver spent blocked handing an item on (a full queue under the Block
// policy) is not held against the datagrams that waited in the socket meanwhile.
// Those datagrams arrived after the socket was last seen empty, perhaps long
// before the receiver read them; they are given the earliest time consistent
// with that, never a time after they were read.
//
// No socket, no thread: the receiver feeds it its clocks' readings, tests feed
// it chosen ones.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>

#include "net/receiver_core.h"

namespace microsnap::net {

class ArrivalClock {
 public:
  // The receiver was blocked for `ns` handing an item on.
  void blocked(std::int64_t ns) {
    if (ns > 0) blockedSinceEmpty_ns_ += ns;
  }
  // A read found the socket empty: every datagram from now on arrives after this.
  void socketEmpty() { blockedSinceEmpty_ns_ = 0; }

  // The arrival of a datagram that came another way than the socket (a web
  // page's, read whole from its WebSocket): when it was read, kept monotone
  // with the socket's arrivals; the time blocked since the socket was last
  // empty is the socket's datagrams' business, not its.
  Arrival readNow(std::int64_t mono_ns, std::int64_t wall_ns) {
    last_ns_ = std::max(last_ns_, mono_ns);
    return {last_ns_, wall_ns};
  }

  // The arrival of a datagram read at `mono_ns` / `wall_ns` (steady and real
  // clocks read together), with the kernel's real-time stamp when it gave one.
  // Monotone: never before the previous arrival.
  Arrival arrival(std::int64_t mono_ns, std::int64_t wall_ns,
                  std::optional<std::int64_t> kernelWall_ns) {
    // Latest possible: read time, less the time blocked since the socket was empty.
    const std::int64_t latest = std::max(last_ns_, mono_ns - blockedSinceEmpty_ns_);
    std::int64_t mono = latest, wall = wall_ns;
    if (kernelWall_ns) {
      // The stamp on the monotonic clock (the wall clock may step: clamped).
      mono = std::clamp(*kernelWall_ns - (wall_ns - mono_ns), last_ns_, latest);
      wall = *kernelWall_ns;
    }
    last_ns_ = mono;
    return {mono, wall};
  }

 private:
  std::int64_t last_ns_ = 0;
  std::int64_t blockedSinceEmpty_ns_ = 0;
};

}  // namespace microsnap::net
