// Keyed sessions bound to the receiver: the receiver answers a hello with its
// nonce, the sender tags the rest of the session with the key bound to it, so
// a captured session replayed to another receiver (or to this one restarted)
// is refused whole.
#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <thread>

#include "net/protocol.h"
#include "net/receiver_core.h"
#include "net/sender.h"
#include "net_stream_test_support.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using stream_test_support::Bytes;
using stream_test_support::peer;

const Key kKey{std::vector<std::uint8_t>(32, 0x5C)};

Bytes jpegLike(std::uint32_t seed) {
  std::mt19937 rng(seed);
  return test::randomBytes(rng, 9'000);
}

// A keyed receiver core on a virtual clock; its answers go to `answerTo`
// (when set) at once.
struct KeyedReceiver {
  explicit KeyedReceiver(bool allowUnbound = false) {
    ReceiverCoreConfig c;
    c.key = kKey;
    c.allowUnbound = allowUnbound;
    core.emplace(
        c,
        [this](StreamItem item) {
          if (std::holds_alternative<FrameItem>(item)) ++frames;
        },
        [this](Bytes d, const PeerAddress&) {
          if (answerTo) answerTo->answer(d);
        });
  }
  void deliver(const Bytes& d, std::uint16_t port = 40000) {
    now_ns += 100'000;
    const auto wall = std::chrono::system_clock::now().time_since_epoch();
    core->onDatagram(d, peer("127.0.0.1", port),
                     {now_ns, std::chrono::duration_cast<std::chrono::nanoseconds>(wall).count()});
  }
  std::optional<ReceiverCore> core;
  Sender* answerTo = nullptr;
  int frames = 0;
  std::int64_t now_ns = 1'000'000'000;
};

// A keyed sender whose datagrams go to `to` (and into `log`).
struct KeyedSender {
  KeyedSender(KeyedReceiver& to, std::uint16_t port = 40000) : sender("127.0.0.1", 9, kKey) {
    sender.setTap([this, &to, port](Bytes d) {
      log.push_back(d);
      to.deliver(d, port);
    });
  }
  void stream(int frames) {
    sender.hello(test::cameraHello("keyed"));
    for (int i = 0; i < frames; ++i) {
      sender.frame(jpegLike(static_cast<std::uint32_t>(i)), 1'000 + i * 33'000'000);
    }
  }
  Sender sender;
  std::vector<Bytes> log;
};

TEST(KeyedBinding, AnAnsweringSenderIsBoundAndStreams) {
  KeyedReceiver r;
  KeyedSender s(r);
  r.answerTo = &s.sender;
  s.stream(5);
  EXPECT_EQ(s.sender.stats().acks, 1u) << "the first hello was answered";
  EXPECT_TRUE(s.sender.waitBound(std::chrono::milliseconds(0)));
  EXPECT_EQ(r.frames, 5);
  EXPECT_EQ(r.core->stats().acksSent, 1u);
  EXPECT_EQ(r.core->stats().unbound, 0u);
}

TEST(KeyedBinding, ACapturedSessionReplayedToANewReceiverIsRefusedWhole) {
  KeyedReceiver first;
  KeyedSender s(first);
  first.answerTo = &s.sender;
  s.stream(5);
  ASSERT_EQ(first.frames, 5);
  // Every datagram the sender sent, replayed at once to a receiver that never
  // saw them, with the key: hellos fresh by the clock, tags right for the
  // first receiver's nonce.
  KeyedReceiver second;
  for (const Bytes& d : s.log) second.deliver(d);
  EXPECT_EQ(second.frames, 0);
  const ReceiverStats st = second.core->stats();
  EXPECT_EQ(st.framesComplete, 0u);
  EXPECT_GT(st.rejected[static_cast<std::size_t>(Reject::BadTag)], 0u)
      << "bound to another receiver's nonce";
  // And to the first receiver again: its anti-replay window has them all.
  const std::uint64_t replayedBefore = first.core->stats().replayed;
  for (const Bytes& d : s.log) first.deliver(d);
  EXPECT_EQ(first.frames, 5);
  EXPECT_GT(first.core->stats().replayed, replayedBefore);
}

TEST(KeyedBinding, ASenderThatCannotReceiveIsRefusedUnlessAllowed) {
  for (const bool allowed : {false, true}) {
    KeyedReceiver r(allowed);
    KeyedSender s(r);  // its answers go nowhere: it cannot receive
    s.stream(4);
    EXPECT_EQ(r.frames, allowed ? 4 : 0) << "allowed " << allowed;
    EXPECT_EQ(r.core->stats().unbound, allowed ? 0u : s.log.size() - 1) << "all but the hello";
  }
}

TEST(KeyedBinding, ARestartedSenderBindsItsNewSessionAndTakesOver) {
  KeyedReceiver r;
  KeyedSender a(r, 40000);
  r.answerTo = &a.sender;
  a.stream(2);
  ASSERT_EQ(r.frames, 2);
  std::this_thread::sleep_for(std::chrono::milliseconds(2));  // a later session start
  KeyedSender b(r, 40001);
  r.answerTo = &b.sender;
  b.stream(3);
  EXPECT_EQ(b.sender.stats().acks, 1u);
  EXPECT_EQ(r.frames, 5);
  EXPECT_EQ(r.core->stats().sessionsFollowed, 1u);
  EXPECT_EQ(r.core->stats().unbound, 0u);
}

}  // namespace
}  // namespace microsnap::net

namespace microsnap::net {
namespace {

// What the live window's Source panel says of the receiver is its counts.
TEST(ReceiverStatsLines, SayTheCountsIncludingTheAnswers) {
  ReceiverStats s;
  EXPECT_EQ(s.lines().front(), "waiting for a sender");
  s.sender = "10.0.0.7:5000";
  s.senderName = "tablet";
  s.framesComplete = 120;
  s.framesUnseen = 2;
  s.framesQueueDropped = 1;
  s.framesDropped[static_cast<std::size_t>(FrameDrop::Timeout)] = 3;
  s.datagrams = 7996;
  s.rejected[static_cast<std::size_t>(Reject::BadTag)] = 4;
  s.otherSession = 5;
  s.hasGyro = true;
  s.gyroReadings = 988;
  s.gyroLost = 6;
  s.nacksSent = 17;
  s.fragmentsAsked = 40;
  s.framesAsked = 1;
  const std::vector<std::string> unkeyed = s.lines();
  ASSERT_EQ(unkeyed.size(), 5u);
  EXPECT_EQ(unkeyed[0], "sender tablet at 10.0.0.7:5000 (UDP)");
  EXPECT_EQ(unkeyed[1], "120 frames complete, 3 dropped, 2 unseen, 1 dropped by the queue");
  EXPECT_EQ(unkeyed[2], "7996 datagrams, 4 refused, 5 other session");
  EXPECT_EQ(unkeyed[3], "gyro: 988 readings, 6 lost");
  EXPECT_EQ(unkeyed[4], "answers: 17 nacks for 40 fragments and 1 whole frame");
  s.acksSent = 1;
  s.unbound = 9;
  const std::vector<std::string> keyed = s.lines();
  ASSERT_EQ(keyed.size(), 6u);
  EXPECT_EQ(keyed[5], "keyed: 1 hello acknowledged, 9 unbound datagrams refused");
  // Parity and the link as the last report measured it: the numbers as they are, in words.
  s.parityShards = 410;
  s.parityUnneeded = 90;
  s.fragmentsRebuilt = 1;
  s.reportsSent = 12;
  s.linkLoss = 0.1874;
  s.linkDelay_ms = 3.06;
  s.linkFrameRate_hz = 14.96;
  s.linkFrameBytes = 34'510;
  const std::vector<std::string> lossy = s.lines();
  ASSERT_EQ(lossy.size(), 8u);
  EXPECT_EQ(lossy[5], "parity: 500 shards, 1 fragment rebuilt");
  EXPECT_EQ(lossy[6], "link: 18.7% lost, 3.1 ms queueing; 15.0 frames/s, 34.5 kB each");
  s.nominalFrameRate_hz = 30;
  EXPECT_EQ(s.lines()[6], "link: 18.7% lost, 3.1 ms queueing; 15.0 of 30 frames/s, 34.5 kB each");
  EXPECT_EQ(lossy[7], "keyed: 1 hello acknowledged, 9 unbound datagrams refused");
}

}  // namespace
}  // namespace microsnap::net
