// Keyed streams against replays (issue 11, item 10): a captured hello, or a
// whole captured session, must not pass for a sender.  A keyed hello carries
// the sender's real-time clock under the HMAC and is refused outside a window
// of the receiver's own; every keyed datagram's sequence number goes through a
// per-session anti-replay window; a session that started later takes over at
// once.  What remains (a replay within the window to a receiver that never saw
// the session) is stated here as it is.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "net/protocol.h"
#include "net/receiver_core.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;
using test::kSecond_ns;
constexpr std::int64_t kWall_ns = 1'800'000'000 * kSecond_ns;  // the receiver's clock, 2027

const Key& key() {
  static const Key k{Bytes(32, 0x6B)};
  return k;
}

Hello hello(std::int64_t wall_ns, std::int64_t started_ns) {
  Hello h = test::cameraHello("keyed");
  h.wall_ns = wall_ns;
  h.sessionStartWall_ns = started_ns;
  return h;
}

// A keyed receiver core; `wall_ns` is its real-time clock, which the test sets.
struct KeyedReceiver {
  KeyedReceiver() {
    ReceiverCoreConfig c;
    c.key = key();
    core.emplace(c, [this](StreamItem item) { items.push_back(std::move(item)); });
  }
  void deliver(const Bytes& d) {
    mono_ns += 1'000'000;
    wall_ns += 1'000'000;
    core->onDatagram(d, from, {mono_ns, wall_ns});
  }
  int frames() const {
    int n = 0;
    for (const auto& i : items) n += std::holds_alternative<FrameItem>(i) ? 1 : 0;
    return n;
  }
  std::optional<ReceiverCore> core;
  std::vector<StreamItem> items;
  std::int64_t mono_ns = 100 * kSecond_ns, wall_ns = kWall_ns;
  PeerAddress from = *parseIpAddress("10.1.1.1");
};

// A keyed session's datagrams, kept as captured: what an eavesdropper has.
struct Captured {
  std::vector<Bytes> datagrams;
};

// Hello, `frames` one-fragment frames, optionally a bye; the hello stamped at `wall_ns`.
Captured keyedSession(std::uint32_t session, std::int64_t wall_ns, std::int64_t started_ns,
                      int frames, bool bye) {
  Captured c;
  Header h;
  h.session = session;
  auto add = [&](const Payload& p) {
    c.datagrams.push_back(encode(h, p, key()));
    ++h.sequence;
  };
  add(hello(wall_ns, started_ns));
  const Bytes jpeg(500, 0x42);
  for (int i = 0; i < frames; ++i) add(fragment(jpeg, static_cast<std::uint32_t>(i), i + 1)[0]);
  if (bye) add(Bye{static_cast<std::uint32_t>(frames), 0});
  return c;
}

void deliverAll(KeyedReceiver& r, const Captured& c) {
  for (const Bytes& d : c.datagrams) r.deliver(d);
}

TEST(KeyedHellos, AHelloOutsideTheReceiversClockWindowIsRefused) {
  for (const std::int64_t skew_s : {-3600, -61, 61, 3600}) {
    KeyedReceiver r;
    const std::int64_t wall = kWall_ns + skew_s * kSecond_ns;
    r.deliver(keyedSession(1, wall, wall - 600 * kSecond_ns, 0, false).datagrams[0]);
    EXPECT_EQ(r.core->stats().staleHellos, 1u) << skew_s << " s";
    EXPECT_EQ(r.core->stats().hellos, 0u) << skew_s << " s";
  }
  for (const std::int64_t skew_s : {-59, 0, 59}) {
    KeyedReceiver r;
    const std::int64_t wall = kWall_ns + skew_s * kSecond_ns;
    deliverAll(r, keyedSession(1, wall, wall - 600 * kSecond_ns, 3, false));
    EXPECT_EQ(r.core->stats().staleHellos, 0u) << skew_s << " s";
    EXPECT_EQ(r.frames(), 3) << skew_s << " s";
  }
}

TEST(KeyedHellos, ACapturedHelloReplayedAfterItsSessionEndedLocksNoOneOut) {
  KeyedReceiver r;
  const Captured old = keyedSession(1, kWall_ns, kWall_ns, 5, true);
  deliverAll(r, old);
  EXPECT_EQ(r.frames(), 5);
  r.deliver(old.datagrams[0]);  // the eavesdropper's replay, before the fresh sender
  EXPECT_EQ(r.core->stats().replayed, 1u) << r.core->stats().json();
  EXPECT_EQ(r.core->stats().session, 1u);
  deliverAll(r, keyedSession(2, r.wall_ns, r.wall_ns, 5, false));
  EXPECT_EQ(r.core->stats().session, 2u);
  EXPECT_EQ(r.frames(), 10);
}

TEST(KeyedHellos, ARestartedSenderTakesOverAtOnceFromItsReplayedOldSession) {
  KeyedReceiver r;
  const Captured old = keyedSession(1, kWall_ns, kWall_ns - 60 * kSecond_ns, 5, false);
  deliverAll(r, old);  // then the sender crashed: no bye
  // The eavesdropper replays the old session's datagrams: all seen already.
  deliverAll(r, old);
  EXPECT_EQ(r.core->stats().replayed, old.datagrams.size());
  // The restarted sender's session started later: it needs no silence to take over.
  deliverAll(r, keyedSession(2, r.wall_ns, r.wall_ns, 5, false));
  EXPECT_EQ(r.core->stats().session, 2u);
  EXPECT_EQ(r.core->stats().sessionsFollowed, 1u);
  EXPECT_EQ(r.frames(), 10);
  // An older session's fresh hello does not take it back while it streams.
  r.deliver(keyedSession(3, r.wall_ns, kWall_ns - 3600 * kSecond_ns, 0, false).datagrams[0]);
  EXPECT_EQ(r.core->stats().session, 2u);
  EXPECT_EQ(r.core->stats().otherSession, 1u);
}

TEST(KeyedHellos, ReplayedDatagramsOfTheSessionAreRefusedByTheWindow) {
  KeyedReceiver r;
  const Captured s = keyedSession(1, kWall_ns, kWall_ns, 300, false);
  deliverAll(r, s);
  EXPECT_EQ(r.frames(), 300);
  r.deliver(s.datagrams[299]);  // recent: its bit in the window is set
  r.deliver(s.datagrams[10]);   // long past: older than the window
  r.deliver(s.datagrams[0]);    // the hello
  EXPECT_EQ(r.core->stats().replayed, 3u);
  EXPECT_EQ(r.frames(), 300);
  EXPECT_EQ(r.core->stats().staleFragments, 0u) << "refused before reassembly";
}

// What the key cannot stop without an answer from the receiver (the next
// protocol version's nonce): a whole session captured and replayed, within
// the clock window, to a receiver that never saw it.  Outside the window it is
// refused.
TEST(KeyedHellos, AReplayToAReceiverThatNeverSawTheSessionPassesOnlyWithinTheWindow) {
  const Captured s = keyedSession(1, kWall_ns, kWall_ns, 5, true);
  KeyedReceiver soon;
  soon.wall_ns = kWall_ns + 30 * kSecond_ns;
  deliverAll(soon, s);
  EXPECT_EQ(soon.frames(), 5) << "the documented remaining window";
  KeyedReceiver later;
  later.wall_ns = kWall_ns + 90 * kSecond_ns;
  deliverAll(later, s);
  EXPECT_EQ(later.frames(), 0);
  EXPECT_EQ(later.core->stats().staleHellos, 1u);
}

}  // namespace
}  // namespace microsnap::net
