// The two clocks of the network code, in nanoseconds: steady (monotonic) for
// timeouts, real time (UTC since 1970) for what a peer compares with its own.
#pragma once

#include <chrono>
#include <cstdint>

namespace microsnap::net {

inline std::int64_t steadyNow_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

inline std::int64_t wallNow_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace microsnap::net
