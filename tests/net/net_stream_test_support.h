// What the receiver-core stream tests share: a sender's stream kept to compare, the
// core on a virtual clock that takes its datagrams, and what it handed on, sorted out.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "net/address.h"
#include "net/protocol.h"
#include "net/receiver_core.h"
#include "net/sender.h"
#include "test_streams.h"

namespace microsnap::net::stream_test_support {

using Bytes = std::vector<std::uint8_t>;

inline constexpr std::size_t kGyroPerFrame = 7;  // 200 Hz beside 30 frames/s
// Virtual time between two datagrams at the receiver: 10k datagrams/s.
inline constexpr std::int64_t kDatagramInterval_ns = 100'000;

inline std::size_t rejected(const ReceiverStats& s, Reject r) {
  return s.rejected[static_cast<std::size_t>(r)];
}

using test::randomBytes;

// What a sender sends, kept to compare with what arrives.
struct Stream {
  std::vector<Bytes> frames;
  std::vector<std::int64_t> capture_ns;
  std::vector<GyroReading> gyro;  // kGyroPerFrame after each frame
};

inline Stream makeStream(std::size_t frames, std::size_t minBytes, std::size_t maxBytes,
                         std::uint32_t seed) {
  std::mt19937 rng(seed);
  Stream s;
  std::uniform_real_distribution<double> rate(-2.0, 2.0);
  for (std::size_t i = 0; i < frames; ++i) {
    s.frames.push_back(
        randomBytes(rng, std::uniform_int_distribution<std::size_t>(minBytes, maxBytes)(rng)));
    s.capture_ns.push_back(static_cast<std::int64_t>(i) * 33'333'333 + 1'000);
    for (std::size_t k = 0; k < kGyroPerFrame; ++k) {
      const auto t = static_cast<std::int64_t>(i * kGyroPerFrame + k) * 5'000'000;
      s.gyro.push_back({t, {rate(rng), rate(rng), rate(rng)}});
    }
  }
  return s;
}

inline PeerAddress peer(const std::string& address, std::uint16_t port = 40000) {
  PeerAddress p = *parseIpAddress(address);
  p.port = port;
  return p;
}

// A receiver core on a virtual clock, and everything it hands on.
struct Link {
  explicit Link(ReceiverCoreConfig config = {})
      : core(std::move(config), [this](StreamItem item) { items.push_back(std::move(item)); }) {}
  // The real-time clock is the machine's: the senders stamp their hellos with it.
  void deliver(const Bytes& d, const PeerAddress& from = peer("127.0.0.1")) {
    now_ns += kDatagramInterval_ns;
    const auto wall = std::chrono::system_clock::now().time_since_epoch();
    core.onDatagram(d, from,
                    {now_ns, std::chrono::duration_cast<std::chrono::nanoseconds>(wall).count()});
  }
  ReceiverCore core;
  std::vector<StreamItem> items;
  std::int64_t now_ns = 1'000'000'000;
};

inline void sendFrame(Sender& s, const Stream& stream, std::size_t i) {
  s.frame(stream.frames[i], stream.capture_ns[i]);
  s.gyro(std::span(stream.gyro).subspan(i * kGyroPerFrame, kGyroPerFrame));
}

// Hello, each frame and its gyro, bye.
inline void sendStream(Sender& s, const Stream& stream, const std::string& name = "stream") {
  s.hello(test::cameraHello(name));
  for (std::size_t i = 0; i < stream.frames.size(); ++i) sendFrame(s, stream, i);
  s.bye();
}

struct Received {
  std::vector<FrameItem> frames;
  std::vector<GyroReading> gyro;
  std::vector<Hello> hellos;
  std::vector<std::string> ends;
};

// Stops the core and sorts out everything it handed on.
inline Received stopAndDrain(Link& link) {
  link.core.stop();
  Received r;
  for (StreamItem& item : link.items) {
    if (auto* f = std::get_if<FrameItem>(&item)) r.frames.push_back(std::move(*f));
    if (auto* g = std::get_if<GyroItem>(&item)) {
      r.gyro.insert(r.gyro.end(), g->readings.begin(), g->readings.end());
    }
    if (auto* h = std::get_if<HelloItem>(&item)) r.hellos.push_back(h->hello);
    if (auto* end = std::get_if<EndItem>(&item)) r.ends.push_back(end->reason);
  }
  link.items.clear();
  return r;
}

inline void expectWholeStream(const Stream& sent, const Received& got) {
  ASSERT_EQ(got.frames.size(), sent.frames.size());
  for (std::size_t i = 0; i < sent.frames.size(); ++i) {
    EXPECT_EQ(got.frames[i].frameId, i);
    EXPECT_EQ(got.frames[i].capture_ns, sent.capture_ns[i]);
    EXPECT_TRUE(got.frames[i].bytes == sent.frames[i]) << "frame " << i << " differs";
  }
  EXPECT_TRUE(std::equal(got.gyro.begin(), got.gyro.end(), sent.gyro.begin(), sent.gyro.end()))
      << got.gyro.size() << " of " << sent.gyro.size() << " gyro readings, or not the same";
}

}  // namespace microsnap::net::stream_test_support
