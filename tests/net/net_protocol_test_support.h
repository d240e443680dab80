// What the datagram-format tests share: two keys and a sample message of each type.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "net/protocol.h"
#include "test_streams.h"

namespace microsnap::net::protocol_test_support {

using Bytes = std::vector<std::uint8_t>;

inline Key keyOf(const std::string& text) {
  return Key{Bytes(text.begin(), text.end())};
}

inline const Key kNoKey{};
inline const Key kKey = keyOf("correct horse battery staple");

inline Header sampleHeader() {
  Header h;
  h.session = 0xA1B2C3D4;
  h.sequence = 77;
  h.sent_ns = 1'234'567'890'123;
  return h;
}

inline Hello sampleHello() {
  Hello h;
  h.width = 640;
  h.height = 480;
  h.fx = 525.5;
  h.fy = 526.25;
  h.cx = 319.5;
  h.cy = 239.5;
  h.radtan = true;
  h.distortion = {-0.28, 0.07, 1e-4, -2e-4};
  h.frameRate_hz = 30;
  h.gyroRate_hz = 200;
  h.origin_ns = 987'654'321;
  const double half = 0.3;  // a rotation of 0.6 rad about (1, 2, 2) / 3
  h.start = {std::cos(half), std::sin(half) / 3, 2 * std::sin(half) / 3, 2 * std::sin(half) / 3};
  h.name = "handheld \xC3\xA9";
  h.wall_ns = 1'765'000'000'123'456'789;
  h.sessionStartWall_ns = h.wall_ns - 42'000'000'000;
  return h;
}

inline GyroBatch sampleGyro(std::size_t readings) {
  GyroBatch g;
  g.firstIndex = 4000;
  for (std::size_t i = 0; i < readings; ++i) {
    const double x = static_cast<double>(i);
    g.readings.push_back({static_cast<std::int64_t>(1'000'000 + 5'000'000 * i),
                          {0.01 * x, -0.5 + 0.001 * x, std::sqrt(x + 2.0)}});
  }
  return g;
}

// A fragment whose data lives in `storage`.
inline Fragment sampleFragment(const Bytes& storage) {
  Fragment f;
  f.frameId = 12;
  f.index = 1;
  f.count = 3;
  f.totalBytes = static_cast<std::uint32_t>(2 * kMaxFragmentData + 10);
  f.frameCrc = 0xDEADBEEF;
  f.offset = static_cast<std::uint32_t>(kMaxFragmentData);
  f.capture_ns = 42'000'000;
  f.data = storage;
  return f;
}

using test::randomBytes;

// One message of each type; the fragment's data lives in the returned storage.
struct Samples {
  Bytes fragmentData;
  std::vector<Payload> payloads;
};
inline Samples samples() {
  Samples s;
  std::mt19937 rng(7);
  s.fragmentData = randomBytes(rng, 300);
  s.payloads = {sampleHello(), sampleFragment(s.fragmentData), sampleGyro(5), Bye{61, 1234}};
  return s;
}

}  // namespace microsnap::net::protocol_test_support
