// The receiver's core behind a link that drops, reorders and corrupts: every loss is counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "net/protocol.h"
#include "net/receiver_core.h"
#include "net/sender.h"
#include "net_stream_test_support.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

using stream_test_support::expectWholeStream;
using stream_test_support::Link;
using stream_test_support::makeStream;
using stream_test_support::Received;
using stream_test_support::rejected;
using stream_test_support::sendStream;
using stream_test_support::stopAndDrain;
using stream_test_support::Stream;

using test::randomBytes;

// ---- Fault injection -------------------------------------------------------

enum class Fate { Forward, Drop, Reorder, Duplicate, Flip, Truncate };

// What the relay knows of a datagram the sender sent (decoded before any harm).
struct Original {
  MessageType type = MessageType::Hello;
  std::uint32_t frameId = 0;
  std::uint16_t index = 0, count = 0;
  std::uint32_t gyroFirst = 0, gyroCount = 0;
  Fate fate = Fate::Forward;
};

// One datagram the relay sent on to the receiver.
struct Forwarded {
  enum class Kind { Intact, Flipped, Truncated, Garbage } kind = Kind::Intact;
  std::size_t original = 0;  // into RelayLog::originals, when Intact
  std::size_t bytes = 0;
  std::vector<std::size_t> flippedBytes;  // offsets, when Flipped
};

struct RelayLog {
  std::vector<Original> originals;   // in the order the sender sent them
  std::vector<Forwarded> forwarded;  // in the order they went on
};

// A link between sender and receiver core harming datagrams at `rate`: with
// that probability a datagram is dropped, held back (passed on after the next
// 1..3), duplicated, bit-flipped or truncated (one of the five at random), and
// at a fifth of it garbage goes in before a datagram.  Hello and bye pass
// untouched: they open and close the session every count refers to.
class FaultLink {
 public:
  FaultLink(Link& to, double rate, std::uint32_t seed) : to_(to), rate_(rate), rng_(seed) {}
  void tap(Sender& s) {
    s.setTap([this](Bytes d) { onDatagram(std::move(d)); });
  }
  [[nodiscard]] const RelayLog& log() const { return log_; }

 private:
  void send(const Bytes& d, Forwarded record) {
    record.bytes = d.size();
    to_.deliver(d);
    log_.forwarded.push_back(std::move(record));
  }

  void sendIntact(const Bytes& d, std::size_t original) {
    send(d, {Forwarded::Kind::Intact, original, 0, {}});
  }

  Original describe(const Bytes& d) {
    const Decoded decoded = decode(d, {});
    if (!decoded.message) throw std::logic_error("the sender sent a datagram decode refuses");
    Original o;
    o.type = decoded.message->header.type;
    if (const auto* f = std::get_if<Fragment>(&decoded.message->payload)) {
      o.frameId = f->frameId;
      o.index = f->index;
      o.count = f->count;
    } else if (const auto* g = std::get_if<GyroBatch>(&decoded.message->payload)) {
      o.gyroFirst = g->firstIndex;
      o.gyroCount = static_cast<std::uint32_t>(g->readings.size());
    }
    return o;
  }

  Fate chooseFate(MessageType type) {
    if (type == MessageType::Hello || type == MessageType::Bye) return Fate::Forward;
    if (!std::bernoulli_distribution(rate_)(rng_)) return Fate::Forward;
    static constexpr Fate kFaults[] = {Fate::Drop, Fate::Reorder, Fate::Duplicate, Fate::Flip,
                                       Fate::Truncate};
    return kFaults[std::uniform_int_distribution<int>(0, 4)(rng_)];
  }

  void injectGarbage() {
    Bytes g = randomBytes(rng_, std::uniform_int_distribution<std::size_t>(0, 2000)(rng_));
    if (g.size() >= 4 && g[0] == (kMagic & 0xFF)) g[0] ^= 0xFF;  // never the magic by chance
    send(g, {Forwarded::Kind::Garbage, 0, 0, {}});
  }

  void flip(const Bytes& d) {
    Bytes bad = d;
    const int bits = std::uniform_int_distribution<int>(1, 3)(rng_);
    std::set<std::size_t> positions;  // distinct bits, so no flip undoes another
    while (positions.size() < static_cast<std::size_t>(bits)) {
      positions.insert(std::uniform_int_distribution<std::size_t>(0, 8 * d.size() - 1)(rng_));
    }
    Forwarded record{Forwarded::Kind::Flipped, 0, 0, {}};
    for (std::size_t p : positions) {
      bad[p / 8] ^= static_cast<std::uint8_t>(1u << (p % 8));
      record.flippedBytes.push_back(p / 8);
    }
    send(bad, std::move(record));
  }

  void truncate(const Bytes& d) {
    const auto length = std::uniform_int_distribution<std::size_t>(0, d.size() - 1)(rng_);
    send(Bytes(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(length)),
         {Forwarded::Kind::Truncated, 0, 0, {}});
  }

  void releaseHeld(bool all) {
    for (auto it = held_.begin(); it != held_.end();) {
      if (all || --it->after == 0) {
        sendIntact(it->bytes, it->original);
        it = held_.erase(it);
      } else {
        ++it;
      }
    }
  }

  void onDatagram(Bytes d) {
    Original o = describe(d);
    o.fate = chooseFate(o.type);
    const std::size_t index = log_.originals.size();
    log_.originals.push_back(o);
    if (o.type == MessageType::Bye) releaseHeld(true);  // nothing may follow the bye
    if (std::bernoulli_distribution(rate_ / 5)(rng_)) injectGarbage();
    const std::size_t heldBefore = held_.size();
    switch (o.fate) {
      case Fate::Forward:
        sendIntact(d, index);
        break;
      case Fate::Drop:
        break;
      case Fate::Reorder:
        held_.push_back({d, index, std::uniform_int_distribution<int>(1, 3)(rng_)});
        break;
      case Fate::Duplicate:
        sendIntact(d, index);
        sendIntact(d, index);
        break;
      case Fate::Flip:
        flip(d);
        break;
      case Fate::Truncate:
        truncate(d);
        break;
    }
    // Held datagrams go after the next 1..3 from the sender (not counting this one).
    if (held_.size() > heldBefore) {
      const Held mine = held_.back();
      held_.pop_back();
      releaseHeld(false);
      held_.push_back(mine);
    } else {
      releaseHeld(false);
    }
  }

  struct Held {
    Bytes bytes;
    std::size_t original = 0;
    int after = 0;
  };
  Link& to_;
  double rate_;
  std::mt19937 rng_;
  std::vector<Held> held_;
  RelayLog log_;
};

// What must arrive, derived from what the relay did alone.
struct Expected {
  std::set<std::uint32_t> frames;  // every fragment index had an intact copy forwarded
  std::uint64_t intact = 0, corrupted = 0;
  std::uint64_t truncations = 0, shortGarbage = 0, magicGarbage = 0, longGarbage = 0;
  std::uint64_t flips = 0, flipsInMagic = 0, flipsInVersion = 0, flipsInCrcGuarded = 0;
  std::uint64_t fragmentCopies = 0, distinctFragments = 0;
  std::uint64_t gyroDelivered = 0, gyroLost = 0;
  std::vector<std::size_t> gyroBatches;  // originals delivered, in order
  std::map<Fate, std::uint64_t> fates;
};

// Bytes 8..23 (session, sequence, time) and 28.. (CRC, payload): only the CRC checks them.
bool crcGuarded(std::size_t offset) {
  return (offset >= 8 && offset < 24) || offset >= 28;
}

void countCorruption(const Forwarded& f, Expected& e) {
  ++e.corrupted;
  if (f.kind == Forwarded::Kind::Truncated) ++e.truncations;
  if (f.kind == Forwarded::Kind::Garbage) {
    ++(f.bytes < kHeaderBytes        ? e.shortGarbage
       : f.bytes > kMaxDatagramBytes ? e.longGarbage
                                     : e.magicGarbage);
  }
  if (f.kind == Forwarded::Kind::Flipped) {
    ++e.flips;
    const std::size_t first = *std::min_element(f.flippedBytes.begin(), f.flippedBytes.end());
    e.flipsInMagic += first < 4 ? 1 : 0;
    e.flipsInVersion += first == 4 ? 1 : 0;
    e.flipsInCrcGuarded +=
        std::all_of(f.flippedBytes.begin(), f.flippedBytes.end(), crcGuarded) ? 1 : 0;
  }
}

Expected expectedFrom(const RelayLog& log) {
  Expected e;
  for (const Original& o : log.originals) ++e.fates[o.fate];
  std::map<std::uint32_t, std::set<std::uint16_t>> have;
  std::map<std::uint32_t, std::uint16_t> count;
  std::uint32_t nextGyro = 0;
  for (const Forwarded& f : log.forwarded) {
    if (f.kind != Forwarded::Kind::Intact) {
      countCorruption(f, e);
      continue;
    }
    ++e.intact;
    const Original& o = log.originals[f.original];
    if (o.type == MessageType::Fragment) {
      ++e.fragmentCopies;
      have[o.frameId].insert(o.index);
      count[o.frameId] = o.count;
    }
    // Gyro goes on in order: a batch behind one already passed on is stale.
    if (o.type == MessageType::Gyro && o.gyroFirst >= nextGyro) {
      e.gyroLost += o.gyroFirst - nextGyro;
      e.gyroDelivered += o.gyroCount;
      nextGyro = o.gyroFirst + o.gyroCount;
      e.gyroBatches.push_back(f.original);
    }
  }
  for (const auto& [frame, indices] : have) {
    e.distinctFragments += indices.size();
    if (indices.size() == count[frame]) e.frames.insert(frame);
  }
  return e;
}

std::string percent(double rate) {
  return std::to_string(static_cast<int>(rate * 100 + 0.5)) + "%";
}

void printFigure(double rate, const Expected& e, const ReceiverStats& s, std::size_t frames,
                 std::size_t gyro) {
  auto fate = [&](Fate f) { return e.fates.count(f) ? e.fates.at(f) : 0; };
  std::cout << "[ figure   ] fault-injection rate=" << percent(rate) << " datagrams="
            << fate(Fate::Forward) + fate(Fate::Drop) + fate(Fate::Reorder) +
                   fate(Fate::Duplicate) + fate(Fate::Flip) + fate(Fate::Truncate)
            << " dropped=" << fate(Fate::Drop) << " reordered=" << fate(Fate::Reorder)
            << " duplicated=" << fate(Fate::Duplicate) << " flipped=" << fate(Fate::Flip)
            << " truncated=" << fate(Fate::Truncate)
            << " garbage=" << e.shortGarbage + e.magicGarbage + e.longGarbage
            << " | frames sent=" << frames << " delivered=" << s.framesComplete
            << " expected_lost=" << frames - e.frames.size()
            << " dropped=" << s.framesDroppedTotal() << " unseen=" << s.framesUnseen
            << " | gyro sent=" << gyro << " received=" << s.gyroReadings << " lost=" << s.gyroLost
            << " stale=" << s.gyroStale << " | rejected=" << s.rejectedTotal() << " (truncated "
            << rejected(s, Reject::Truncated) << ", bad_checksum "
            << rejected(s, Reject::BadChecksum) << ", bad_magic " << rejected(s, Reject::BadMagic)
            << ", other "
            << s.rejectedTotal() - rejected(s, Reject::Truncated) -
                   rejected(s, Reject::BadChecksum) - rejected(s, Reject::BadMagic)
            << ") duplicate_fragments=" << s.duplicateFragments
            << " stale_fragments=" << s.staleFragments << "\n";
}

void expectFramesAsExpected(const Stream& sent, const Expected& e, const Received& got,
                            const ReceiverStats& s) {
  std::set<std::uint32_t> delivered;
  for (const FrameItem& f : got.frames) {
    ASSERT_LT(f.frameId, sent.frames.size());
    EXPECT_TRUE(f.bytes == sent.frames[f.frameId]) << "frame " << f.frameId << " differs";
    EXPECT_EQ(f.capture_ns, sent.capture_ns[f.frameId]);
    EXPECT_TRUE(delivered.insert(f.frameId).second) << "frame " << f.frameId << " twice";
  }
  EXPECT_EQ(delivered, e.frames);
  EXPECT_EQ(s.framesComplete, e.frames.size());
  EXPECT_EQ(s.framesDroppedTotal() + s.framesUnseen, sent.frames.size() - e.frames.size());
  EXPECT_EQ(s.framesDropped[static_cast<std::size_t>(FrameDrop::BadCrc)] +
                s.framesDropped[static_cast<std::size_t>(FrameDrop::Inconsistent)],
            0u)
      << "a harmed datagram got past decode";
  EXPECT_GE(s.duplicateFragments + s.staleFragments, e.fragmentCopies - e.distinctFragments);
}

void expectRejectsAsExpected(const Expected& e, const ReceiverStats& s) {
  EXPECT_EQ(s.rejectedTotal(), e.corrupted);
  EXPECT_EQ(s.accepted, e.intact);
  EXPECT_EQ(rejected(s, Reject::BadMagic), e.magicGarbage + e.flipsInMagic);
  EXPECT_EQ(rejected(s, Reject::BadVersion), e.flipsInVersion);
  EXPECT_GE(rejected(s, Reject::Truncated), e.truncations + e.shortGarbage);
  EXPECT_GE(rejected(s, Reject::Oversize), e.longGarbage);
  EXPECT_GE(rejected(s, Reject::BadChecksum), e.flipsInCrcGuarded);
  EXPECT_EQ(rejected(s, Reject::Unauthenticated) + rejected(s, Reject::BadTag), 0u);
  EXPECT_EQ(s.otherSession + s.beforeHello + s.foreignAddress + s.unverified, 0u);
}

void expectGyroAsExpected(const Stream& sent, const Expected& e, const RelayLog& log,
                          const Received& got, const ReceiverStats& s) {
  EXPECT_EQ(s.gyroReadings, e.gyroDelivered);
  EXPECT_EQ(s.gyroLost, e.gyroLost);
  std::vector<GyroReading> want;
  for (std::size_t i : e.gyroBatches) {
    const Original& o = log.originals[i];
    want.insert(want.end(), sent.gyro.begin() + o.gyroFirst,
                sent.gyro.begin() + o.gyroFirst + o.gyroCount);
  }
  EXPECT_TRUE(std::equal(got.gyro.begin(), got.gyro.end(), want.begin(), want.end()));
}

class FaultInjection : public ::testing::TestWithParam<double> {};

TEST_P(FaultInjection, WhatArrivesIsExactlyWhatCouldAndEveryLossIsCounted) {
  const double rate = GetParam();
  Link link;
  FaultLink faults(link, rate, 1000 + static_cast<std::uint32_t>(rate * 100));
  Sender sender("127.0.0.1", 9, {});
  faults.tap(sender);
  // 5 to 31 fragments a frame: more than the link's reordering can carry a
  // fragment past, so a frame is lost only for want of a fragment.
  const Stream stream = makeStream(60, 6'000, 40'000, 2 + static_cast<std::uint32_t>(rate * 100));
  sendStream(sender, stream, "faulty");
  const Received got = stopAndDrain(link);
  const ReceiverStats s = link.core.stats();
  const RelayLog& log = faults.log();
  ASSERT_EQ(log.originals.size(), sender.stats().datagrams);
  ASSERT_EQ(s.datagrams, log.forwarded.size());
  const Expected want = expectedFrom(log);
  printFigure(rate, want, s, stream.frames.size(), stream.gyro.size());
  expectFramesAsExpected(stream, want, got, s);
  expectRejectsAsExpected(want, s);
  expectGyroAsExpected(stream, want, log, got, s);
  EXPECT_TRUE(s.bye);
  EXPECT_EQ(s.byeFramesSent, stream.frames.size());
  if (rate == 0) {
    expectWholeStream(stream, got);
  }
}

INSTANTIATE_TEST_SUITE_P(Rates, FaultInjection, ::testing::Values(0.0, 0.05, 0.15, 0.30),
                         [](const auto& info) {
                           return "Percent" +
                                  std::to_string(static_cast<int>(info.param * 100 + 0.5));
                         });

}  // namespace
}  // namespace microsnap::net
