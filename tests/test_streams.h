// What the stream tests share: a plausible camera's hello, noise frames and
// random bytes, one second in nanoseconds.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "net/protocol.h"

namespace microsnap::test {

inline constexpr std::int64_t kSecond_ns = 1'000'000'000;

// A hello of a camera a device could have: square pixels of focal length f,
// the principal point at the image centre, at frameRate_hz, with a gyroscope
// at gyroRate_hz (0: none), its world frame at origin_ns.
inline net::Hello cameraHello(const std::string& name = "test", int width = 640, int height = 480,
                              double gyroRate_hz = 200, double f = 500, double frameRate_hz = 30,
                              std::int64_t origin_ns = 0) {
  net::Hello h;
  h.width = static_cast<std::uint16_t>(width);
  h.height = static_cast<std::uint16_t>(height);
  h.fx = h.fy = f;
  h.cx = width / 2.0;
  h.cy = height / 2.0;
  h.frameRate_hz = frameRate_hz;
  h.gyroRate_hz = gyroRate_hz;
  h.origin_ns = origin_ns;
  h.name = name;
  return h;
}


// n bytes of noise from `rng`.
inline std::vector<std::uint8_t> randomBytes(std::mt19937& rng, std::size_t n) {
  std::vector<std::uint8_t> b(n);
  std::uniform_int_distribution<int> byte(0, 255);
  for (auto& v : b) v = static_cast<std::uint8_t>(byte(rng));
  return b;
}

}  // namespace microsnap::test
