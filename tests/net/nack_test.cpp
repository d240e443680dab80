// Answers: the receiver's Nacks of missing fragments and the sender's
// retransmission, on a virtual clock through a seeded lossy link in both
// directions: every frame is accounted for, none is corrupted, and the
// delivery at fixed seeds is what the retransmission makes of the loss.
#include <gtest/gtest.h>

#include <deque>
#include <iostream>
#include <random>
#include <optional>

#include "net/link_model.h"
#include "net/link_relay.h"
#include "net/protocol.h"
#include "net/receiver_core.h"
#include "net/sender.h"
#include "net_stream_test_support.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using stream_test_support::Bytes;
using stream_test_support::makeStream;
using stream_test_support::peer;
using stream_test_support::Stream;

Bytes bytes(std::uint32_t seed, std::size_t n) {
  std::mt19937 rng(seed);
  return test::randomBytes(rng, n);
}

TEST(Nack, RoundTripsAndRefusesWhatNoReceiverSends) {
  Header h;
  h.type = MessageType::Nack;
  h.session = 77;
  const Nack n{12, {0, 3, 87}};
  const Decoded back = decode(encode(h, n, {}), {});
  ASSERT_TRUE(back.message);
  const auto* got = std::get_if<Nack>(&back.message->payload);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->frameId, 12u);
  EXPECT_EQ(got->missing, n.missing);
  EXPECT_THROW((void)encode(h, Nack{1, {3, 3}}, {}), std::invalid_argument);
  EXPECT_THROW((void)encode(h, Nack{1, std::vector<std::uint16_t>(kMaxNackIndices + 1)}, {}),
               std::invalid_argument);
  // Hand-made payloads a forger could send: indices out of order, a count the
  // bytes do not hold.  Each is resealed with a right CRC, so only the payload
  // is at fault.
  auto resealed = [](Bytes d) {
    for (int i = 0; i < 4; ++i) d[28 + i] = 0;
    const std::uint32_t c = crc32(d);
    for (int i = 0; i < 4; ++i) d[28 + i] = static_cast<std::uint8_t>(c >> (8 * i));
    return d;
  };
  Bytes unordered = encode(h, Nack{1, {5, 6}}, {});
  std::swap(unordered[kHeaderBytes + 8], unordered[kHeaderBytes + 10]);
  const Decoded u = decode(resealed(unordered), {});
  EXPECT_FALSE(u.message);
  EXPECT_EQ(u.reject, Reject::Malformed);
  EXPECT_NE(u.detail.find("not strictly increasing"), std::string::npos) << u.detail;
  Bytes overcounted = encode(h, Nack{1, {5, 6}}, {});
  overcounted[kHeaderBytes + 4] = 3;  // says three indices, holds two
  const Decoded o = decode(resealed(overcounted), {});
  EXPECT_FALSE(o.message);
  EXPECT_NE(o.detail.find("nack: not 8 bytes and 2 per index"), std::string::npos) << o.detail;
  EXPECT_TRUE(decode(resealed(encode(h, n, {})), {}).message) << "the resealing itself is right";
}

// The receiver core with its answers collected, on a virtual clock.
struct Answered {
  explicit Answered(ReceiverCoreConfig config = {})
      : core(
            std::move(config), [this](StreamItem item) { items.push_back(std::move(item)); },
            [this](Bytes d, const PeerAddress&) { answers.push_back(std::move(d)); }) {}
  void deliver(const Bytes& d) {
    now_ns += stream_test_support::kDatagramInterval_ns;
    core.onDatagram(d, peer("127.0.0.1"), {now_ns, Sender::now_ns()});
  }
  std::vector<Nack> nacks() const {
    std::vector<Nack> out;
    for (const Bytes& a : answers) {
      const Decoded d = decode(a, {});
      if (const Nack* n = d.message ? std::get_if<Nack>(&d.message->payload) : nullptr) {
        out.push_back(*n);
      }
    }
    return out;
  }
  ReceiverCore core;
  std::vector<StreamItem> items;
  std::vector<Bytes> answers;
  std::int64_t now_ns = 1'000'000'000;
};

// A sender whose datagrams are kept instead of sent.
struct Captured {
  Captured() : sender("127.0.0.1", 9, {}) {
    sender.setTap([this](Bytes d) { sent.push_back(std::move(d)); });
  }
  Sender sender;
  std::vector<Bytes> sent;
};

TEST(ReceiverCoreAnswers, AsksForAMissingFragmentOnceQuietThenOnceMoreThenNoMore) {
  Captured c;
  c.sender.hello(test::cameraHello("nack"));
  c.sender.frame(bytes(5, 20'000), 1'000);  // 16 fragments
  ReceiverCoreConfig config;
  config.answers.deadline_ns = 100'000'000;
  config.answers.rounds = 2;
  config.answers.retry_ns = 15'000'000;
  Answered a(config);
  for (std::size_t i = 0; i < c.sent.size(); ++i) {
    if (i != 4) a.deliver(c.sent[i]);  // fragment 3 (after the hello) is lost
  }
  const std::int64_t last = a.now_ns;
  a.core.poll(last + 1'000'000);
  EXPECT_TRUE(a.nacks().empty()) << "fragments may still be coming";
  a.core.poll(last + 2'000'000);
  ASSERT_EQ(a.nacks().size(), 1u);
  EXPECT_EQ(a.nacks()[0].frameId, 0u);
  EXPECT_EQ(a.nacks()[0].missing, std::vector<std::uint16_t>{3});
  EXPECT_EQ(a.core.nextPoll_ns(), last + 2'000'000 + 15'000'000) << "the retry is due then";
  a.core.poll(last + 10'000'000);
  EXPECT_EQ(a.nacks().size(), 1u);
  a.core.poll(last + 17'000'000);
  EXPECT_EQ(a.nacks().size(), 2u) << "asked again once";
  a.core.poll(last + 60'000'000);
  EXPECT_EQ(a.nacks().size(), 2u) << "two rounds, then the frame is left to its timeout";
  EXPECT_EQ(a.core.nextPoll_ns(), last + 1'000'000 + kReportInterval_ns)
      << "nothing more is due but the next report (the first went at the first poll)";
  EXPECT_EQ(a.core.stats().nacksSent, 2u);
  EXPECT_EQ(a.core.stats().fragmentsAsked, 2u);
  // The fragment arrives: the frame is whole.
  a.deliver(c.sent[4]);
  EXPECT_EQ(a.core.stats().framesComplete, 1u);
}

// A missing tail may be a sender still spreading its fragments: it is asked
// for only after the longer tail quiet, or at once quiet when a newer frame began.
TEST(ReceiverCoreAnswers, AMissingTailWaitsForTheTailQuietOrANewerFrame) {
  Captured c;
  c.sender.hello(test::cameraHello("nack"));
  c.sender.frame(bytes(11, 20'000), 1'000);  // 16 fragments: datagrams 1..16
  c.sender.frame(bytes(12, 20'000), 34'000'000);
  for (const bool newerBegun : {false, true}) {
    Answered a;
    for (std::size_t i = 0; i < 15; ++i) a.deliver(c.sent[i]);  // fragments 14 and 15 not yet
    const std::int64_t last = a.now_ns;
    if (newerBegun) a.deliver(c.sent[17]);  // the next frame's first fragment
    a.core.poll(last + 3'000'000);
    if (newerBegun) {
      ASSERT_EQ(a.nacks().size(), 1u);
      EXPECT_EQ(a.nacks()[0].missing, (std::vector<std::uint16_t>{14, 15}));
      continue;
    }
    EXPECT_TRUE(a.nacks().empty()) << "the tail may still be on its way";
    a.core.poll(last + 8'000'000);
    ASSERT_EQ(a.nacks().size(), 1u);
    EXPECT_EQ(a.nacks()[0].missing, (std::vector<std::uint16_t>{14, 15}));
  }
}

TEST(ReceiverCoreAnswers, NoNackPastTheDeadlineNorWithAnswersOff) {
  Captured c;
  c.sender.hello(test::cameraHello("nack"));
  c.sender.frame(bytes(6, 20'000), 1'000);
  for (const bool enabled : {true, false}) {
    ReceiverCoreConfig config;
    config.answers.enabled = enabled;
    config.answers.deadline_ns = 1'000'000;  // 1 ms: less than the quiet time
    Answered a(config);
    for (std::size_t i = 0; i + 1 < c.sent.size(); ++i) a.deliver(c.sent[i]);  // the tail is lost
    a.core.poll(a.now_ns + 5'000'000);
    EXPECT_TRUE(a.nacks().empty()) << "enabled " << enabled;
  }
}

TEST(ReceiverCoreAnswers, AFrameOfWhichNothingCameIsAskedForWhole) {
  Captured c;
  c.sender.hello(test::cameraHello("nack"));
  for (int i = 0; i < 3; ++i) c.sender.frame(bytes(7 + static_cast<std::uint32_t>(i), 5'000), 1'000 + i * 33'000'000);
  Answered a;
  // Frame 1 (datagrams 5..8) is lost whole; frame 2 comes.
  for (std::size_t i = 0; i < c.sent.size(); ++i) {
    if (i < 5 || i > 8) a.deliver(c.sent[i]);
  }
  ASSERT_EQ(c.sent.size(), 13u);
  a.core.poll(a.now_ns);
  // Frame 2 completed and frame 1 was given up behind it (frames go on in order).
  EXPECT_TRUE(a.nacks().empty());
  // Again, with frame 2 still incomplete when frame 1 is noticed missing.
  Answered b;
  for (std::size_t i = 0; i < 11; ++i) {
    if (i < 5 || i > 8) b.deliver(c.sent[i]);
  }
  b.core.poll(b.now_ns);
  ASSERT_EQ(b.nacks().size(), 1u);
  EXPECT_EQ(b.nacks()[0].frameId, 1u);
  EXPECT_TRUE(b.nacks()[0].missing.empty()) << "every fragment";
  EXPECT_EQ(b.core.stats().framesAsked, 1u);
}

TEST(SenderAnswers, ResendsWhatANackNamesAsSentAndNoMoreThanItsLimit) {
  Captured c;
  c.sender.hello(test::cameraHello("nack"));
  c.sender.frame(bytes(8, 20'000), 1'000);
  const std::vector<Bytes> first = c.sent;
  Header h;
  h.type = MessageType::Nack;
  h.session = c.sender.session();
  const Bytes nack = encode(h, Nack{0, {2, 9}}, {});
  const auto limit = static_cast<std::size_t>(Sender::kMaxResends);
  for (std::size_t round = 0; round <= limit; ++round) c.sender.answer(nack);
  ASSERT_EQ(c.sent.size(), first.size() + 2 * limit);
  EXPECT_EQ(c.sent[first.size()], first[1 + 2]);  // as first sent, after the hello
  EXPECT_EQ(c.sent[first.size() + 1], first[1 + 9]);
  EXPECT_EQ(c.sender.stats().resent, 2 * limit);
  EXPECT_EQ(c.sender.stats().nacks, limit + 1);
  // Another session's Nack, a frame not kept, and garbage are refused.
  h.session ^= 1;
  c.sender.answer(encode(h, Nack{0, {1}}, {}));
  h.session ^= 1;
  c.sender.answer(encode(h, Nack{5, {1}}, {}));
  c.sender.answer(bytes(9, 100));
  EXPECT_EQ(c.sender.stats().answersRefused, 3u);
  EXPECT_EQ(c.sent.size(), first.size() + 2 * limit);
}

TEST(SenderAnswers, AKeyedSenderTakesOnlyKeyedNacks) {
  Key key{std::vector<std::uint8_t>(32, 7)};
  Sender s("127.0.0.1", 9, key);
  std::vector<Bytes> sent;
  s.setTap([&](Bytes d) { sent.push_back(std::move(d)); });
  s.frame(bytes(10, 3'000), 1'000);
  Header h;
  h.type = MessageType::Nack;
  h.session = s.session();
  s.answer(encode(h, Nack{0, {0}}, {}));  // no tag
  EXPECT_EQ(s.stats().answersRefused, 1u);
  s.answer(encode(h, Nack{0, {0}}, key));
  EXPECT_EQ(s.stats().resent, 1u);
}

// ---- The stream through a lossy link, both ways --------------------------

struct Outcome {
  std::size_t sent = 0, delivered = 0, corrupted = 0;
  ReceiverStats stats;
  SenderStats sender;
};

// `frames` frames of ~115 kB at 30 frames/s; datagrams 10 us apart on the
// virtual clock; between frames the receiver polls every millisecond.  The
// link drops per `forward` (sender to receiver) and `back` (the answers).
Outcome runThroughLink(const LinkSpec& forward, const LinkSpec& back, std::size_t frames,
                       bool answers) {
  const Stream stream = makeStream(frames, 110'000, 120'000, 21);
  Sender sender("127.0.0.1", 9, {});
  ReceiverCoreConfig config;
  config.answers.enabled = answers;
  std::deque<Bytes> toReceiver, toSender;
  LinkRelay forwardLink(forward, [&](const Bytes& d) { toReceiver.push_back(d); });
  LinkRelay backLink(back, [&](const Bytes& d) { toSender.push_back(d); });
  std::vector<FrameItem> got;
  std::int64_t now = 1'000'000'000;
  ReceiverCore core(
      config,
      [&](StreamItem item) {
        if (auto* f = std::get_if<FrameItem>(&item)) got.push_back(std::move(*f));
      },
      [&](Bytes d, const PeerAddress&) { backLink.send(std::move(d)); });
  sender.setTap([&](Bytes d) { forwardLink.send(std::move(d)); });
  if (answers) sender.setRateControl(RateControl::Params{});  // parity from the reports
  auto pump = [&] {
    while (!toReceiver.empty() || !toSender.empty()) {
      while (!toReceiver.empty()) {
        now += 10'000;
        core.onDatagram(toReceiver.front(), peer("127.0.0.1"), {now, Sender::now_ns()});
        toReceiver.pop_front();
      }
      core.poll(now);
      while (!toSender.empty()) {
        sender.answer(toSender.front());
        toSender.pop_front();
      }
    }
  };
  sender.hello(test::cameraHello("link", 640, 480, 200, 500, 30));
  pump();
  for (std::size_t i = 0; i < frames; ++i) {
    sender.frame(stream.frames[i], stream.capture_ns[i]);
    pump();
    for (int ms = 0; ms < 33; ++ms) {  // the frame period, on the virtual clock
      now += 1'000'000;
      core.poll(now);
      pump();
    }
  }
  Outcome o;
  o.sent = frames;
  for (const FrameItem& f : got) {
    ++o.delivered;
    if (f.frameId >= frames || f.bytes != stream.frames[f.frameId]) ++o.corrupted;
  }
  core.stop();
  o.stats = core.stats();
  o.sender = sender.stats();
  return o;
}

void expectAccounted(const Outcome& o) {
  const ReceiverStats& s = o.stats;
  EXPECT_EQ(s.framesComplete + s.framesDroppedTotal() + s.framesUnseen, o.sent)
      << "complete " << s.framesComplete << " dropped " << s.framesDroppedTotal() << " unseen "
      << s.framesUnseen;
  EXPECT_EQ(o.delivered, s.framesComplete);
  EXPECT_EQ(o.corrupted, 0u);
}

TEST(StreamWithAnswers, FivePercentLossDeliversNearlyEveryFrame) {
  const Outcome one = runThroughLink(LinkSpec::parse("loss=5%,seed=4"), LinkSpec{}, 60, false);
  const Outcome two = runThroughLink(LinkSpec::parse("loss=5%,seed=4"),
                                     LinkSpec::parse("loss=5%,seed=5"), 60, true);
  expectAccounted(one);
  expectAccounted(two);
  std::cout << "[ figure   ] 5% loss both ways, 60 frames: one-way " << one.delivered
            << ", with Nacks " << two.delivered << " delivered; " << two.stats.nacksSent
            << " Nacks, " << two.sender.resent << " fragments sent again\n";
  EXPECT_LE(one.delivered, 6u) << "one way, a lost fragment loses the frame";
  EXPECT_GE(two.delivered, 59u) << "with answers, at most one frame of 60 is lost";
}

// 20% loss both ways: the reports raise the parity (to about 45% of each
// block's fragments), which rebuilds most losses at once; the Nacks fetch the rest.
TEST(StreamWithAnswers, TwentyPercentLossIsRebuiltFromParity) {
  const Outcome o = runThroughLink(LinkSpec::parse("loss=20%,seed=8"),
                                   LinkSpec::parse("loss=20%,seed=9"), 90, true);
  expectAccounted(o);
  std::cout << "[ figure   ] 20% loss both ways, 90 frames: " << o.delivered << " delivered; "
            << o.sender.parity << " parity shards sent, " << o.stats.fragmentsRebuilt
            << " fragments rebuilt, " << o.stats.nacksSent << " Nacks, " << o.sender.resent
            << " fragments sent again, " << o.stats.reportsSent << " reports\n";
  EXPECT_GT(o.stats.fragmentsRebuilt, 0u);
  EXPECT_GE(o.delivered, 81u) << "at least 90%";
}

TEST(StreamWithAnswers, BurstyLossIsAnsweredToo) {
  const Outcome o = runThroughLink(LinkSpec::parse("loss=2%,burst=5,seed=6"),
                                   LinkSpec::parse("loss=2%,burst=5,seed=7"), 60, true);
  expectAccounted(o);
  EXPECT_GE(o.delivered, 59u);
}

TEST(StreamWithAnswers, WithoutLossNothingIsAskedOrSentAgain) {
  const Outcome o = runThroughLink(LinkSpec{}, LinkSpec{}, 20, true);
  expectAccounted(o);
  EXPECT_EQ(o.delivered, 20u);
  EXPECT_EQ(o.stats.nacksSent, 0u);
  EXPECT_EQ(o.sender.resent, 0u);
}

}  // namespace
}  // namespace microsnap::net
