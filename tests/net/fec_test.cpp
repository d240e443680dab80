// Forward error correction: Reed-Solomon parity per block of a frame's
// fragments rebuilds any lost fragments up to the block's parity count, the
// reassembler uses it without a round trip and asks only for what it cannot
// rebuild; the parity datagram and the receiver's report refuse what no peer
// sends; and the rate control follows the reports.
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <iostream>
#include <numeric>
#include <random>

#include "net/fec.h"
#include "net/link_model.h"
#include "net/link_relay.h"
#include "net/protocol.h"
#include "net/rate_control.h"
#include "net/reassembler.h"
#include "net/receiver_core.h"
#include "net/sender.h"
#include "net_stream_test_support.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using stream_test_support::Bytes;
using stream_test_support::peer;

Bytes frameBytes(std::uint32_t seed, std::size_t n) {
  std::mt19937 rng(seed);
  return test::randomBytes(rng, n);
}

// The block's data shards as the receiver holds them: `lost` ones empty, the
// others padded to the shard length.
std::vector<Bytes> shardsOf(const std::vector<Fragment>& fragments, std::size_t first,
                            std::size_t k, std::size_t length, const std::vector<std::size_t>& lost) {
  std::vector<Bytes> data(k);
  for (std::size_t i = 0; i < k; ++i) {
    if (std::find(lost.begin(), lost.end(), i) != lost.end()) continue;
    data[i].assign(length, 0);
    std::copy(fragments[first + i].data.begin(), fragments[first + i].data.end(), data[i].begin());
  }
  return data;
}

TEST(Fec, ParityCountsFollowTheRatio) {
  EXPECT_EQ(parityCountFor(32, 0), 0u);
  EXPECT_EQ(parityCountFor(32, 0.25), 8u);
  EXPECT_EQ(parityCountFor(32, 0.01), 1u) << "at least one";
  EXPECT_EQ(parityCountFor(3, 0.5), 2u) << "rounded up";
  EXPECT_EQ(parityCountFor(32, 7.0), 32u) << "at most one per fragment";
  EXPECT_EQ(parityCountFor(32, std::nan("")), 0u);
}

// Any m of a block's k + m shards may be lost; m + 1 may not.
TEST(Fec, AnyLossUpToTheParityCountIsRebuiltExactly) {
  const Bytes jpeg = frameBytes(1, 100'000);  // 77 fragments: blocks of 32, 32 and 13
  const std::vector<Fragment> fragments = fragment(jpeg, 3, 1'000);
  const std::vector<ParityShard> parity = makeParity(jpeg, 3, 1'000, 0.25, 32);
  ASSERT_EQ(parity.size(), 8u + 8u + 4u);
  std::mt19937 rng(2);
  for (std::size_t block = 0; block < 3; ++block) {
    const std::size_t first = block * 32, k = std::min<std::size_t>(32, fragments.size() - first);
    const std::size_t length = shardBytes(fragments[0].totalBytes, 32, block);
    std::vector<Bytes> shards;
    for (const ParityShard& s : parity) {
      if (s.fields.block == block) shards.push_back(s.bytes);
    }
    const std::size_t m = shards.size();
    for (int trial = 0; trial < 20; ++trial) {
      // Lose m of the k + m shards at random: some data, some parity.
      std::vector<std::size_t> order(k + m);
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), rng);
      std::vector<std::size_t> lostData;
      std::vector<Bytes> parityHeld = shards;
      for (std::size_t i = 0; i < m; ++i) {
        if (order[i] < k) {
          lostData.push_back(order[i]);
        } else {
          parityHeld[order[i] - k].clear();
        }
      }
      std::vector<Bytes> data = shardsOf(fragments, first, k, length, lostData);
      ASSERT_TRUE(rebuildBlock(data, parityHeld, length)) << "block " << block;
      for (std::size_t i = 0; i < k; ++i) {
        const auto& want = fragments[first + i].data;
        ASSERT_TRUE(std::equal(want.begin(), want.end(), data[i].begin())) << block << "/" << i;
      }
    }
    // One more than the parity: nothing can be done, and nothing is changed.
    std::vector<std::size_t> tooMany(m + 1);
    std::iota(tooMany.begin(), tooMany.end(), 0);
    std::vector<Bytes> data = shardsOf(fragments, first, k, length, tooMany);
    const std::vector<Bytes> before = data;
    EXPECT_FALSE(rebuildBlock(data, shards, length));
    EXPECT_EQ(data, before);
  }
}

TEST(Fec, AOneFragmentFrameHasShortShards) {
  const Bytes jpeg = frameBytes(3, 500);
  const std::vector<ParityShard> parity = makeParity(jpeg, 0, 1, 0.5);
  ASSERT_EQ(parity.size(), 1u);
  EXPECT_EQ(parity[0].bytes.size(), 500u);
  std::vector<Bytes> data(1);
  ASSERT_TRUE(rebuildBlock(data, {parity[0].bytes}, 500));
  EXPECT_EQ(data[0], jpeg) << "one data shard: its parity is a copy";
}

// ---- In the reassembler ---------------------------------------------------

TEST(ReassemblerParity, RebuildsLostFragmentsWithoutAskingAndAsksOnlyForTheRest) {
  const Bytes jpeg = frameBytes(4, 60'000);  // 46 fragments: blocks of 32 and 14
  const std::vector<Fragment> fragments = fragment(jpeg, 0, 5);
  const std::vector<ParityShard> parity = makeParity(jpeg, 0, 5, 0.1, 32);  // 4 + 2 shards
  ASSERT_EQ(parity.size(), 6u);
  // Block 0 loses 3 (parity 4: rebuilt); block 1 loses 4 (parity 2: 2 to ask for).
  const std::vector<std::uint16_t> lost = {1, 7, 30, 33, 34, 40, 45};
  Reassembler r;
  std::int64_t t = 0;
  for (const Fragment& f : fragments) {
    if (std::find(lost.begin(), lost.end(), f.index) == lost.end()) {
      EXPECT_TRUE(r.add(f, t += 10).empty());
    }
  }
  {
    const auto before = r.incomplete();
    ASSERT_EQ(before.size(), 1u);
    EXPECT_FALSE(before[0].parity);
    EXPECT_EQ(before[0].missing.size(), lost.size()) << "no parity yet: all are missing";
  }
  for (const ParityShard& s : parity) EXPECT_TRUE(r.add(s.view(), t += 10).empty());
  EXPECT_EQ(r.fragmentsRebuilt(), 3u) << "block 0, at once";
  const auto after = r.incomplete();
  ASSERT_EQ(after.size(), 1u);
  EXPECT_TRUE(after[0].parity);
  EXPECT_EQ(after[0].highestIndex, 45u) << "parity came: every fragment was sent";
  EXPECT_EQ(after[0].missing, (std::vector<std::uint16_t>{33, 34})) << "two of block 1's four";
  // The two asked for arrive: parity rebuilds the other two, the CRC agrees.
  EXPECT_TRUE(r.add(fragments[33], t += 10).empty());
  const auto ready = r.add(fragments[34], t += 10);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].bytes, jpeg);
  EXPECT_EQ(r.fragmentsRebuilt(), 5u);
  EXPECT_EQ(r.parityShards(), 6u);
  EXPECT_EQ(r.completed(), 1u);
}

TEST(ReassemblerParity, ShardsThatDisagreeDropTheFrameAndForgedParityCannotPass) {
  const Bytes jpeg = frameBytes(5, 20'000);  // 16 fragments
  const std::vector<Fragment> fragments = fragment(jpeg, 0, 5);
  {
    // Blocks of 8 and then of 16 for the same frame: inconsistent.
    Reassembler r;
    const auto a = makeParity(jpeg, 0, 5, 0.25, 8);
    const auto b = makeParity(jpeg, 0, 5, 0.25, 16);
    EXPECT_TRUE(r.add(a[0].view(), 1).empty());
    EXPECT_TRUE(r.add(b[0].view(), 2).empty());
    EXPECT_EQ(r.dropped(FrameDrop::Inconsistent), 1u);
  }
  {
    // Parity of other bytes under this frame's CRC: the rebuilt frame fails it.
    Reassembler r;
    Bytes other = jpeg;
    other[100] ^= 1;
    std::vector<ParityShard> forged = makeParity(other, 0, 5, 0.25, 16);
    for (ParityShard& s : forged) s.fields.frameCrc = fragments[0].frameCrc;
    for (std::size_t i = 1; i < fragments.size(); ++i) EXPECT_TRUE(r.add(fragments[i], 1).empty());
    for (const ParityShard& s : forged) EXPECT_TRUE(r.add(s.view(), 2).empty());
    EXPECT_EQ(r.dropped(FrameDrop::BadCrc), 1u);
    EXPECT_EQ(r.completed(), 0u);
  }
  {
    // A duplicate shard is counted as such, not used twice.
    Reassembler r;
    const auto p = makeParity(jpeg, 0, 5, 0.25, 16);
    EXPECT_TRUE(r.add(p[0].view(), 1).empty());
    EXPECT_TRUE(r.add(p[0].view(), 2).empty());
    EXPECT_EQ(r.duplicateFragments(), 1u);
    EXPECT_EQ(r.parityShards(), 1u);
  }
}

// ---- On the wire ----------------------------------------------------------

Bytes withCrc(Bytes d) {
  for (int i = 0; i < 4; ++i) d[28 + i] = 0;
  const std::uint32_t c = crc32(d);
  for (int i = 0; i < 4; ++i) d[28 + i] = static_cast<std::uint8_t>(c >> (8 * i));
  return d;
}

TEST(ParityDatagram, RoundTripsAndRefusesEveryFieldOutOfRange) {
  const Bytes jpeg = frameBytes(6, 50'000);  // 39 fragments: blocks of 16, 16, 7
  const std::vector<ParityShard> parity = makeParity(jpeg, 9, 77, 0.5, 16);
  Header h;
  h.type = MessageType::Parity;
  h.session = 5;
  const Parity& last = parity.back().fields;
  const Bytes good = encode(h, parity.back().view(), {});
  const Decoded back = decode(good, {});
  ASSERT_TRUE(back.message) << back.detail;
  const auto* p = std::get_if<Parity>(&back.message->payload);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->frameId, 9u);
  EXPECT_EQ(p->block, 2u);
  EXPECT_EQ(p->parityCount, 4u) << "half of the last block's 7, rounded up";
  EXPECT_EQ(p->index, last.index);
  EXPECT_TRUE(std::equal(p->data.begin(), p->data.end(), parity.back().bytes.begin()));
  // Each field bent in the bytes (offsets after the 32-byte header), resealed:
  // refused as malformed, naming what is wrong.
  struct Bend {
    std::size_t at;
    std::uint8_t value;
    const char* says;
  };
  const std::size_t b = kHeaderBytes;
  const Bend bends[] = {
      {b + 4, 38, "fragments of a 50000-byte frame"},  // count 38, not 39
      {b + 8, 1, "fragments of a 115536-byte frame"},  // totalBytes: 39 fragments no longer fit
      {b + 22, 3, "block 3"},                          // block past the last
      {b + 24, 0, "blocks of 1..64"},                  // blockSize 0
      {b + 24, 65, "blocks of 1..64"},                 // blockSize past kMaxFecBlock
      {b + 25, 4, "shard 4 of 4"},                     // index past parityCount
      {b + 26, 8, "shard 3 of 8"},                     // more parity than the block has fragments
      {b + 26, 0, "of 0"},                             // no parity
      {b + 27, 1, "reserved byte set"},                // the reserved byte
  };
  for (const Bend& bend : bends) {
    Bytes bad = good;
    bad[bend.at] = bend.value;
    const Decoded d = decode(withCrc(bad), {});
    EXPECT_FALSE(d.message) << bend.at;
    EXPECT_EQ(d.reject, Reject::Malformed) << bend.at;
    EXPECT_NE(d.detail.find(bend.says), std::string::npos) << bend.at << ": " << d.detail;
  }
  // Data of another length than the block's shards.
  Bytes shortened = good;
  shortened.pop_back();
  shortened[24] = static_cast<std::uint8_t>(shortened.size() - kHeaderBytes);
  shortened[25] = static_cast<std::uint8_t>((shortened.size() - kHeaderBytes) >> 8);
  const Decoded s = decode(withCrc(shortened), {});
  EXPECT_FALSE(s.message);
  EXPECT_NE(s.detail.find("bytes of a block whose shards have 1308"), std::string::npos) << s.detail;
  // The encoder makes none of it.
  Parity wrong = parity[0].view();
  wrong.index = wrong.parityCount;
  EXPECT_THROW((void)encode(h, wrong, {}), std::invalid_argument);
}

TEST(ReportDatagram, RoundTripsAndRefusesMoreGapsThanDatagrams) {
  Header h;
  h.type = MessageType::Report;
  const Report r{1000, 50, 28, 2, 12, 4'500};
  const Decoded back = decode(encode(h, r, {}), {});
  ASSERT_TRUE(back.message);
  const auto* got = std::get_if<Report>(&back.message->payload);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->expected, 1000u);
  EXPECT_EQ(got->gaps, 50u);
  EXPECT_EQ(got->framesComplete, 28u);
  EXPECT_EQ(got->framesLost, 2u);
  EXPECT_EQ(got->fragmentsRebuilt, 12u);
  EXPECT_EQ(got->delay_us, 4'500u);
  const Decoded gaps = decode(encode(h, Report{10, 11, 0, 0, 0, 0}, {}), {});
  EXPECT_FALSE(gaps.message);
  EXPECT_NE(gaps.detail.find("11 sequence gaps of 10 datagrams"), std::string::npos) << gaps.detail;
  Bytes longer = encode(h, r, {});
  longer.push_back(0);
  longer[24] = static_cast<std::uint8_t>(kReportBytes + 1);
  const Decoded l = decode(withCrc(longer), {});
  EXPECT_FALSE(l.message);
  EXPECT_NE(l.detail.find("report: not 24 bytes"), std::string::npos) << l.detail;
  // A receiver takes no report (they go to senders).
  ReceiverCore core({}, [](StreamItem) {});
  core.onDatagram(encode(h, r, {}), peer("127.0.0.1"), {1, 1});
  EXPECT_EQ(core.stats().rejected[static_cast<std::size_t>(Reject::BadType)], 1u);
}

// ---- Rate control ---------------------------------------------------------

// Reports every 200 ms of a link losing `loss` of 500 datagrams each, at a delay.
void feedReports(RateControl& rc, Report& r, std::int64_t& t_ns, double loss, std::uint32_t delay_us,
          int count) {
  for (int i = 0; i < count; ++i) {
    r.expected += 500;
    r.gaps += static_cast<std::uint32_t>(500 * loss);
    r.delay_us = delay_us;
    t_ns += 200'000'000;
    rc.onReport(r, t_ns);
  }
}

TEST(RateControl, ParityFollowsTheLossThenQualityThenRateAndBack) {
  RateControl rc;
  Report r;
  std::int64_t t = 0;
  feedReports(rc, r, t, 0.0, 1'000, 5);
  EXPECT_EQ(rc.state().parity, 0.0) << "no loss, no parity: the clean link's overhead stays";
  EXPECT_EQ(rc.state().qualityStep, 0);
  feedReports(rc, r, t, 0.05, 1'000, 10);
  EXPECT_NEAR(rc.state().loss, 0.05, 1e-3);
  EXPECT_NEAR(rc.state().parity, 0.15, 1e-3);
  EXPECT_EQ(rc.state().qualityStep, 0) << "5% is the parity's and the Nacks' to answer";
  // 20% for ten seconds: a quality step a second down to the last, not the rate.
  feedReports(rc, r, t, 0.20, 1'000, 50);
  EXPECT_NEAR(rc.state().parity, 0.45, 1e-3);
  EXPECT_EQ(rc.state().qualityStep, RateControl::kQualitySteps);
  EXPECT_EQ(rc.state().rateDivisor, 1);
  // A queue building up at the lowest quality: the frame rate goes down.
  feedReports(rc, r, t, 0.20, 250'000, 15);
  EXPECT_EQ(rc.state().rateDivisor, RateControl::kMaxRateDivisor);
  // The link recovers: a step back every three seconds, the rate first.
  feedReports(rc, r, t, 0.0, 1'000, 14);
  EXPECT_EQ(rc.state().rateDivisor, RateControl::kMaxRateDivisor) << "not within three seconds";
  feedReports(rc, r, t, 0.0, 1'000, 16 + 15 * 6);
  EXPECT_EQ(rc.state().rateDivisor, 1);
  EXPECT_EQ(rc.state().qualityStep, 0);
  EXPECT_EQ(rc.state().parity, 0.0);
}

TEST(RateControl, OddReportsMeasureNothing) {
  RateControl rc;
  Report r{100'000, 0, 0, 0, 0, 0};
  rc.onReport(r, 0);
  // Behind the last (another receiver, or reordered): the measure starts over.
  rc.onReport(Report{10, 9, 0, 0, 0, 0}, 1);
  rc.onReport(Report{15, 14, 0, 0, 0, 0}, 2);  // 5 datagrams: too few to measure
  EXPECT_EQ(rc.state().loss, 0.0);
  EXPECT_EQ(rc.state().reports, 3u);
  // Fixed parity and no adaptation: the reports change nothing.
  RateControl fixed({RateControl::Fec::Fixed, 0.3, false});
  Report lossy;
  std::int64_t t = 0;
  feedReports(fixed, lossy, t, 0.5, 900'000, 30);
  EXPECT_EQ(fixed.state().parity, 0.3);
  EXPECT_EQ(fixed.state().qualityStep, 0);
  RateControl off({RateControl::Fec::Off, 0, true});
  feedReports(off, lossy, t, 0.5, 0, 3);
  EXPECT_EQ(off.state().parity, 0.0);
  EXPECT_EQ(RateControl::qualityAt(95, 0), 95);
  EXPECT_EQ(RateControl::qualityAt(95, 4), 35);
  EXPECT_EQ(RateControl::qualityAt(40, 4), 20);
  EXPECT_EQ(RateControl::qualityAt(10, 2), 10) << "never above what was asked";
}

}  // namespace
}  // namespace microsnap::net

namespace microsnap::net {
namespace {

// With a hold (answers on), a complete frame waits for an older one being
// asked for again, and both go on in order; past the hold the older one goes.
TEST(ReassemblerHold, ACompleteFrameWaitsForAnOlderOneUpToTheHold) {
  const Bytes a = frameBytes(20, 5'000), b = frameBytes(21, 5'000);  // 4 fragments each
  const std::vector<Fragment> fa = fragment(a, 0, 1), fb = fragment(b, 1, 2);
  for (const bool late : {false, true}) {
    Reassembler r({.maxInFlight = 8, .timeout_ns = 250'000'000, .hold_ns = 50'000'000});
    for (std::size_t i = 1; i < fa.size(); ++i) EXPECT_TRUE(r.add(fa[i], 0).empty());
    for (const Fragment& f : fb) EXPECT_TRUE(r.add(f, 1'000).empty()) << "frame 1 waits";
    EXPECT_EQ(r.held(), 1u);
    EXPECT_EQ(r.completed(), 0u);
    if (!late) {
      const auto ready = r.add(fa[0], 30'000'000);  // sent again, within the hold
      ASSERT_EQ(ready.size(), 2u);
      EXPECT_EQ(ready[0].frameId, 0u);
      EXPECT_EQ(ready[0].bytes, a);
      EXPECT_EQ(ready[1].frameId, 1u);
      EXPECT_EQ(r.droppedTotal(), 0u);
    } else {
      r.expire(1'000 + 50'000'000 - 1);
      EXPECT_TRUE(r.takeReady().empty());
      r.expire(1'000 + 50'000'000);
      const auto ready = r.takeReady();
      ASSERT_EQ(ready.size(), 1u);
      EXPECT_EQ(ready[0].frameId, 1u);
      EXPECT_EQ(r.dropped(FrameDrop::Evicted), 1u);
      EXPECT_TRUE(r.add(fa[0], 60'000'000).empty()) << "too late: stale";
      EXPECT_EQ(r.staleFragments(), 1u);
    }
    EXPECT_EQ(r.held(), 0u);
  }
}

TEST(ReassemblerHold, AtMostMaxInFlightFramesWait) {
  Reassembler r({.maxInFlight = 3, .timeout_ns = 250'000'000, .hold_ns = 1'000'000'000});
  const Bytes first = frameBytes(30, 3'000);
  const std::vector<Fragment> f0 = fragment(first, 0, 1);
  EXPECT_TRUE(r.add(f0[0], 0).empty());  // frame 0 lacks its others
  std::size_t handed = 0;
  for (std::uint32_t id = 1; id <= 5; ++id) {
    const Bytes jpeg = frameBytes(30 + id, 1'000);
    handed += r.add(fragment(jpeg, id, id)[0], id).size();
    EXPECT_LE(r.held(), 3u);
  }
  EXPECT_EQ(r.dropped(FrameDrop::Evicted), 1u) << "frame 0 gave way";
  EXPECT_EQ(handed, 5u);
  EXPECT_EQ(r.completed(), 5u);
}

}  // namespace
}  // namespace microsnap::net

namespace microsnap::net {
namespace {

// The receiver's reports: a report at the session's start (the hello came),
// then every 200 ms the datagrams expected by sequence number, the gaps seen
// before any repair (a datagram sent again fills none), and the queueing delay.
TEST(ReceiverCoreReports, CountTheGapsBeforeRepairAndTheQueueingDelay) {
  std::vector<Report> reports;
  ReceiverCore core(
      {}, [](StreamItem) {},
      [&](Bytes d, const PeerAddress&) {
        const Decoded got = decode(d, {});
        ASSERT_TRUE(got.message);
        if (const auto* r = std::get_if<Report>(&got.message->payload)) reports.push_back(*r);
      });
  const PeerAddress from = peer("127.0.0.1");
  const std::int64_t origin = 5'000'000'000;  // the receiver's clock; the sender's starts at 0
  auto send = [&](std::uint32_t sequence, const Payload& p, std::int64_t sent, std::int64_t queue) {
    Header h;
    h.session = 0x5151;
    h.sequence = sequence;
    h.sent_ns = sent;
    core.onDatagram(encode(h, p, {}), from, {origin + sent + queue, 0});
  };
  send(0, test::cameraHello("reports", 640, 480, 0, 500, 30), 0, 0);
  core.poll(origin);
  ASSERT_EQ(reports.size(), 1u) << "at once: the sender learns its hello came";
  EXPECT_EQ(reports[0].expected, 1u);
  // 100 fragment datagrams, 1 ms apart, 7 lost; 2 ms in transit for the first
  // 50, 7 ms after (a queue has grown by 5 ms); one lost datagram sent again.
  const Bytes jpeg = frameBytes(40, 100 * kMaxFragmentData);
  const std::vector<Fragment> parts = fragment(jpeg, 0, 1);
  const std::vector<std::uint32_t> lost = {3, 4, 5, 40, 41, 70, 99};
  for (std::uint32_t i = 0; i < 100; ++i) {
    if (std::find(lost.begin(), lost.end(), i) != lost.end()) continue;
    send(1 + i, parts[i], 1'000'000LL * (i + 1), i < 50 ? 2'000'000 : 7'000'000);
  }
  send(1 + 4, parts[4], 1'000'000LL * 5, 150'000'000);  // as first sent, 150 ms late
  core.poll(origin + 150'000'000);
  ASSERT_EQ(reports.size(), 1u) << "the next is due 200 ms after the first";
  core.poll(origin + 200'000'000);
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(reports[1].expected, 100u) << "sequence numbers 0..99 (100 was lost)";
  EXPECT_EQ(reports[1].gaps, 6u) << "the lost ones below the highest; the one sent again fills none";
  EXPECT_EQ(reports[1].delay_us, 5'000u)
      << "the queue grew by 5 ms: the interval's median transit (7 ms) less the least (2 ms)";
  EXPECT_EQ(reports[1].framesComplete, 0u);
  const ReceiverStats st = core.stats();
  EXPECT_EQ(st.reportsSent, 2u);
  EXPECT_NEAR(st.linkLoss, 6.0 / 100.0, 1e-9) << "over the last second's reports: 6 gaps in 100 datagrams";
  EXPECT_NEAR(st.linkDelay_ms, 5.0, 1e-9);
}

}  // namespace
}  // namespace microsnap::net

namespace microsnap::net {
namespace {

// While parity is on, a gyro batch goes twice: before its frame and again in
// the middle of the frame's fragments, so a lost first copy costs no reading.
TEST(SenderGyroCopies, ALostBatchArrivesInItsCopyBeforeTheFrameCompletes) {
  Sender sender("127.0.0.1", 9, {});
  std::vector<Bytes> sent;
  sender.setTap([&](Bytes d) { sent.push_back(std::move(d)); });
  sender.setRateControl({RateControl::Fec::Fixed, 0.25, false});
  sender.hello(test::cameraHello("copies", 640, 480, 200, 500, 30));
  const std::vector<GyroReading> readings = {{1'000'000, {0.1, 0, 0}}, {6'000'000, {0.2, 0, 0}}};
  sender.gyro(readings);
  sender.frame(frameBytes(50, 20 * kMaxFragmentData), 7'000'000);  // 20 fragments, 5 parity
  EXPECT_EQ(sender.stats().gyroCopies, 2u);
  // hello, gyro, fragments 0..9, the copy, fragments 10..19, parity
  ASSERT_EQ(sent.size(), 1u + 1u + 20u + 1u + 5u);
  const Decoded copy = decode(sent[12], {});
  ASSERT_TRUE(copy.message);
  const auto* batch = std::get_if<GyroBatch>(&copy.message->payload);
  ASSERT_TRUE(batch) << "the copy, after half the fragments";
  EXPECT_EQ(batch->readings, readings);
  EXPECT_NE(copy.message->header.sequence, decode(sent[1], {}).message->header.sequence)
      << "a datagram of its own: a keyed receiver's replay window takes it";
  // The first copy lost: the frame comes with every reading before it.
  std::vector<std::string> order;
  std::size_t gyroReadings = 0;
  ReceiverCore core({}, [&](StreamItem item) {
    if (const auto* g = std::get_if<GyroItem>(&item)) {
      order.push_back("gyro");
      gyroReadings += g->readings.size();
      EXPECT_EQ(g->lostBefore, 0u);
    }
    if (std::holds_alternative<FrameItem>(item)) order.push_back("frame");
  });
  std::int64_t t = 1'000'000'000;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    if (i != 1) core.onDatagram(sent[i], peer("127.0.0.1"), {t += 10'000, 0});
  }
  EXPECT_EQ(order, (std::vector<std::string>{"gyro", "frame"}));
  EXPECT_EQ(gyroReadings, 2u);
  EXPECT_EQ(core.stats().gyroLost, 0u);
  // Both copies arriving: the second is stale, nothing is handed on twice.
  ReceiverCore both({}, [&](StreamItem) {});
  for (const Bytes& d : sent) both.onDatagram(d, peer("127.0.0.1"), {t += 10'000, 0});
  EXPECT_EQ(both.stats().gyroReadings, 2u);
  EXPECT_EQ(both.stats().gyroStale, 2u);
}

}  // namespace
}  // namespace microsnap::net
