// The receiver and sender over real UDP sockets.  Loopback may drop datagrams
// on a busy machine, so these tests assert only what holds under loss: what is
// handed on is exactly what was sent, in order, and the counts account for
// every frame; exact counts are the in-process tests' (net_stream_*_test.cpp).
// Also: IPv6 and IPv4 senders on the default dual-stack socket, a receiver
// held up past the reassembly timeout, and stop() at any moment.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "net/handoff_queue.h"
#include "net/protocol.h"
#include "net/receiver.h"
#include "net/sender.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;
using namespace std::chrono_literals;

constexpr auto kHangGuard = 30s;  // how long to wait before calling it a hang

template <typename Done>
bool waitUntil(Done done) {
  const auto deadline = std::chrono::steady_clock::now() + kHangGuard;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

using test::randomBytes;

bool hasIpv6Loopback() {
  const int fd = socket(AF_INET6, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_in6 a{};
  a.sin6_family = AF_INET6;
  a.sin6_addr = in6addr_loopback;
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(fd);
  return ok;
}

// A receiver on a free port of the default (dual-stack) socket unless told.
struct Endpoint {
  explicit Endpoint(ReceiverConfig config = anyPort())
      : queue(4096, HandoffQueue::Policy::NewestWins, 1 << 16), receiver(std::move(config), queue) {
    receiver.start();
  }
  static ReceiverConfig anyPort() {
    ReceiverConfig c;
    c.port = 0;
    return c;
  }
  HandoffQueue queue;
  Receiver receiver;
};

// Frames and gyro the receiver handed on, until `until` says enough or the guard.
struct Taken {
  std::vector<FrameItem> frames;
  std::vector<GyroReading> gyro;
  std::vector<std::string> senders;  // of each hello item
};

void take(HandoffQueue& q, Taken& r) {
  while (auto item = q.pop(0ms)) {
    if (auto* f = std::get_if<FrameItem>(&*item)) r.frames.push_back(std::move(*f));
    if (auto* g = std::get_if<GyroItem>(&*item)) {
      r.gyro.insert(r.gyro.end(), g->readings.begin(), g->readings.end());
    }
    if (auto* h = std::get_if<HelloItem>(&*item)) r.senders.push_back(h->sender);
  }
}

// Sends hello and a one-fragment frame from `sender` until the receiver hands
// a frame on (a datagram loopback drops is sent again).
Taken untilAFrameArrives(Endpoint& e, Sender& sender) {
  Taken r;
  const Bytes jpeg(100, 0x5A);
  waitUntil([&] {
    sender.hello(test::cameraHello("retry"));
    sender.frame(jpeg, Sender::now_ns());
    std::this_thread::sleep_for(5ms);
    take(e.queue, r);
    return !r.frames.empty();
  });
  return r;
}

TEST(NetLoopback, WhatArrivesIsWhatWasSentAndEveryFrameIsAccountedFor) {
  Endpoint e;
  Sender sender("127.0.0.1", e.receiver.port(), {});
  std::mt19937 rng(1);
  std::vector<Bytes> frames;
  std::vector<GyroReading> gyro;
  sender.hello(test::cameraHello("loopback"));
  for (std::uint32_t i = 0; i < 30; ++i) {
    frames.push_back(randomBytes(rng, 20'000 + 1000 * i));
    const GyroReading r{std::int64_t{i} * 33'000'000, {0.1, 0.2, 0.3}};
    gyro.push_back(r);
    sender.gyro(std::span(&r, 1));
    sender.frame(frames.back(), std::int64_t{i} * 33'000'000 + 1);
    std::this_thread::sleep_for(2ms);
  }
  // The bye may be lost too: sent until it is in.
  ASSERT_TRUE(waitUntil([&] {
    sender.bye();
    std::this_thread::sleep_for(5ms);
    return e.receiver.stats().bye;
  }));
  e.receiver.stop();
  Taken got;
  take(e.queue, got);
  const ReceiverStats s = e.receiver.stats();
  std::uint32_t previous = 0;
  for (std::size_t k = 0; k < got.frames.size(); ++k) {
    const FrameItem& f = got.frames[k];
    ASSERT_LT(f.frameId, frames.size());
    EXPECT_TRUE(f.bytes == frames[f.frameId]) << "frame " << f.frameId << " differs";
    EXPECT_EQ(f.capture_ns, std::int64_t{f.frameId} * 33'000'000 + 1);
    if (k > 0) {
      EXPECT_GT(f.frameId, previous) << "out of order";
    }
    previous = f.frameId;
  }
  for (const GyroReading& r : got.gyro) {
    EXPECT_NE(std::find(gyro.begin(), gyro.end(), r), gyro.end());
  }
  EXPECT_EQ(s.framesComplete, got.frames.size());
  EXPECT_EQ(s.framesComplete + s.framesDroppedTotal() + s.framesUnseen, frames.size()) << s.json();
  EXPECT_EQ(s.rejectedTotal(), 0u) << "loopback loses datagrams, it does not corrupt them";
  EXPECT_LE(s.datagrams, sender.stats().datagrams);
  EXPECT_EQ(s.byeFramesSent, frames.size());
  std::cout << "[ figure   ] loopback: " << s.framesComplete << " of " << frames.size()
            << " frames, " << s.datagrams << " of " << sender.stats().datagrams << " datagrams\n";
}

TEST(NetLoopback, IPv4AndIPv6SendersReachTheDefaultSocketAndShowAsThemselves) {
  {
    ReceiverConfig config = Endpoint::anyPort();
    config.acceptFrom = "127.0.0.1";  // matches an IPv4 sender seen as ::ffff:127.0.0.1
    Endpoint e(config);
    Sender sender("127.0.0.1", e.receiver.port(), {});
    const Taken got = untilAFrameArrives(e, sender);
    ASSERT_FALSE(got.frames.empty()) << e.receiver.stats().json();
    ASSERT_FALSE(got.senders.empty());
    EXPECT_EQ(got.senders[0].rfind("127.0.0.1:", 0), 0u) << got.senders[0];
    EXPECT_EQ(e.receiver.stats().foreignAddress, 0u);
  }
  if (!hasIpv6Loopback()) GTEST_SKIP() << "this host has no IPv6 loopback (::1)";
  Endpoint e;
  EXPECT_EQ(e.receiver.boundEndpoint().rfind("[::]:", 0), 0u) << e.receiver.boundEndpoint();
  Sender sender("::1", e.receiver.port(), {});
  const Taken got = untilAFrameArrives(e, sender);
  ASSERT_FALSE(got.frames.empty()) << e.receiver.stats().json();
  EXPECT_EQ(got.senders[0].rfind("[::1]:", 0), 0u) << got.senders[0];
}

TEST(NetLoopback, AddressesThatAreNoneAreNamed) {
  HandoffQueue queue(1, HandoffQueue::Policy::NewestWins);
  ReceiverConfig bad = Endpoint::anyPort();
  bad.acceptFrom = "not-an-address";
  Receiver receiver(bad, queue);
  EXPECT_THROW(receiver.start(), std::runtime_error);
  ReceiverConfig badBind = Endpoint::anyPort();
  badBind.bindAddress = "300.1.1.1";
  Receiver other(badBind, queue);
  EXPECT_THROW(other.start(), std::runtime_error);
}

// A receiver held up for longer than the reassembly timeout (descheduled, or
// here: its Block queue full) must not give up a frame whose last fragments
// arrived in time and waited in its socket: the timeout runs by the kernel's
// arrival times, never counts the receiver's own stall (where the kernel
// stamps late or not at all: net_arrival_test.cpp), and nothing expires while
// datagrams wait.  The order of the
// datagrams, not their timing, makes the receiver stall at the right moment:
// frame 1 completes (and blocks on the full queue) between frame 2's first
// fragment and its last two.
TEST(NetLoopback, AStalledReceiverKeepsFramesWhoseFragmentsWaitedInItsSocket) {
  HandoffQueue queue(1, HandoffQueue::Policy::Block);
  ReceiverConfig config;
  config.bindAddress = "127.0.0.1";
  config.port = 0;
  config.reassembly.timeout_ns = 1'000'000'000;
  Receiver receiver(config, queue);
  receiver.start();
  Sender sender("127.0.0.1", receiver.port(), {}, 4242);
  std::mt19937 rng(17);
  const Bytes small = randomBytes(rng, 500), large = randomBytes(rng, 3 * kMaxFragmentData);
  const auto frame0 = fragment(small, 0, 1'000), frame1 = fragment(small, 1, 2'000);
  const auto frame2 = fragment(large, 2, 3'000);
  ASSERT_EQ(frame2.size(), 3u);
  Header h;
  h.session = 4242;
  auto send = [&](const Payload& p) {
    sender.raw(encode(h, p, {}));
    ++h.sequence;
  };
  send(test::cameraHello("stalled"));
  send(frame0[0]);  // fills the queue's one frame place
  send(frame2[0]);
  send(frame1[0]);  // completes: the receiver waits in push() until frame 0 is taken
  send(frame2[1]);
  send(frame2[2]);
  std::this_thread::sleep_for(1200ms);  // the stall: longer than the timeout
  std::vector<std::uint32_t> frames;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (frames.size() < 3 && std::chrono::steady_clock::now() < deadline) {
    auto item = queue.pop(100ms);
    if (item && std::holds_alternative<FrameItem>(*item)) {
      frames.push_back(std::get<FrameItem>(*item).frameId);
    }
  }
  receiver.stop();
  if (receiver.stats().datagrams < 6) {  // what loopback lost cannot be asked of the receiver
    GTEST_SKIP() << "loopback lost a datagram: " << receiver.stats().json();
  }
  EXPECT_EQ(frames, (std::vector<std::uint32_t>{0, 1, 2})) << receiver.stats().json();
  EXPECT_EQ(receiver.stats().framesDropped[static_cast<std::size_t>(FrameDrop::Timeout)], 0u);
}

// stop() at any moment returns, also when the receiver's periodic tick (every
// 20 ms) comes due just as it stops: the times swept cover that moment.  A
// receiver whose stop() hangs is left running (leaked) so the test can fail.
TEST(NetLoopback, StopReturnsWheneverItIsCalled) {
  for (int delay_us = 15'000; delay_us <= 25'000; delay_us += 400) {
    auto* e = new Endpoint();
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
    auto stopped = std::make_shared<std::atomic<bool>>(false);
    std::thread([e, stopped] {
      e->receiver.stop();
      *stopped = true;
    }).detach();
    ASSERT_TRUE(waitUntil([&] { return stopped->load(); }))
        << "Receiver::stop() hung when called " << delay_us << " us after start";
    delete e;  // stop() has returned; the detached thread touches only `stopped`
  }
}

}  // namespace
}  // namespace microsnap::net
