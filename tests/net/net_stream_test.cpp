// The receiver's core fed directly, datagram by datagram, by senders whose
// datagrams go to it instead of a socket: nothing is lost that the test does
// not lose on purpose, so every count can be exact.  A clean stream arrives
// whole; through a link that drops, reorders, duplicates and corrupts, what
// arrives is exactly what could arrive and every loss and refusal is counted;
// keys, address filters, second senders and floods are handled.  (Real
// sockets: net_loopback_test.cpp, which asserts only what holds under loss.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "net/protocol.h"
#include "net/receiver_core.h"
#include "net/sender.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

constexpr std::size_t kGyroPerFrame = 7;  // 200 Hz beside 30 frames/s
// Virtual time between two datagrams at the receiver: 10k datagrams/s.
constexpr std::int64_t kDatagramInterval_ns = 100'000;

std::size_t rejected(const ReceiverStats& s, Reject r) {
  return s.rejected[static_cast<std::size_t>(r)];
}

using test::randomBytes;

// What a sender sends, kept to compare with what arrives.
struct Stream {
  std::vector<Bytes> frames;
  std::vector<std::int64_t> capture_ns;
  std::vector<GyroReading> gyro;  // kGyroPerFrame after each frame
};

Stream makeStream(std::size_t frames, std::size_t minBytes, std::size_t maxBytes,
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

PeerAddress peer(const std::string& address, std::uint16_t port = 40000) {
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

// A sender whose datagrams go straight into `link`, from `from`.
void tapInto(Sender& s, Link& link, PeerAddress from = peer("127.0.0.1")) {
  s.setTap([&link, from](Bytes d) { link.deliver(d, from); });
}

void sendFrame(Sender& s, const Stream& stream, std::size_t i) {
  s.frame(stream.frames[i], stream.capture_ns[i]);
  s.gyro(std::span(stream.gyro).subspan(i * kGyroPerFrame, kGyroPerFrame));
}

// Hello, each frame and its gyro, bye.
void sendStream(Sender& s, const Stream& stream, const std::string& name = "stream") {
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
Received stopAndDrain(Link& link) {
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

void expectWholeStream(const Stream& sent, const Received& got) {
  ASSERT_EQ(got.frames.size(), sent.frames.size());
  for (std::size_t i = 0; i < sent.frames.size(); ++i) {
    EXPECT_EQ(got.frames[i].frameId, i);
    EXPECT_EQ(got.frames[i].capture_ns, sent.capture_ns[i]);
    EXPECT_TRUE(got.frames[i].bytes == sent.frames[i]) << "frame " << i << " differs";
  }
  EXPECT_TRUE(std::equal(got.gyro.begin(), got.gyro.end(), sent.gyro.begin(), sent.gyro.end()))
      << got.gyro.size() << " of " << sent.gyro.size() << " gyro readings, or not the same";
}

TEST(NetStream, CleanStreamArrivesWholeInOrderAndIsCounted) {
  Link link;
  Sender sender("127.0.0.1", 9, {});
  tapInto(sender, link);
  const Stream stream = makeStream(60, 20'000, 120'000, 1);
  sendStream(sender, stream, "clean");
  const Received got = stopAndDrain(link);
  expectWholeStream(stream, got);
  ASSERT_EQ(got.hellos.size(), 1u);
  EXPECT_TRUE(sameStream(got.hellos[0], test::cameraHello("clean")));
  EXPECT_GT(got.hellos[0].wall_ns, 0) << "stamped by the sender";
  EXPECT_EQ(got.ends, std::vector<std::string>{"bye"});

  const ReceiverStats s = link.core.stats();
  EXPECT_EQ(s.datagrams, sender.stats().datagrams);
  EXPECT_EQ(s.accepted, sender.stats().datagrams);
  EXPECT_EQ(s.rejectedTotal(), 0u);
  EXPECT_EQ(s.framesComplete, 60u);
  EXPECT_EQ(s.framesDroppedTotal(), 0u);
  EXPECT_EQ(s.framesUnseen, 0u);
  EXPECT_EQ(s.duplicateFragments + s.staleFragments, 0u);
  EXPECT_EQ(s.gyroReadings, stream.gyro.size());
  EXPECT_EQ(s.gyroLost + s.gyroGaps + s.gyroStale, 0u);
  EXPECT_EQ(s.otherSession + s.foreignAddress + s.beforeHello + s.unverified, 0u);
  EXPECT_TRUE(s.bye);
  EXPECT_EQ(s.byeFramesSent, 60u);
  EXPECT_EQ(s.byeGyroSent, stream.gyro.size());
  EXPECT_EQ(s.session, sender.session());
  EXPECT_EQ(s.senderName, "clean");
  EXPECT_EQ(s.sender, "127.0.0.1:40000");
  EXPECT_TRUE(s.hasGyro);
}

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

// ---- Authentication, address filter, second sender, flood ------------------

class KeyedStream : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::temp_directory_path() /
            ("microsnap_stream_" + std::to_string(getpid()) + ".key");
    std::ofstream(path_) << "5f1c9a0e7b3d2c4a6e8f0b1d3c5a7e9f\n";
  }
  void TearDown() override { std::filesystem::remove(path_); }
  ReceiverCoreConfig keyed() const {
    ReceiverCoreConfig c;
    c.key = loadKeyFile(path_.string());
    return c;
  }
  std::filesystem::path path_;
};

TEST_F(KeyedStream, SameKeyOnBothEndsPassesEverything) {
  Link link(keyed());
  Sender sender("127.0.0.1", 9, loadKeyFile(path_.string()));
  tapInto(sender, link);
  const Stream stream = makeStream(10, 20'000, 60'000, 3);
  sendStream(sender, stream);
  expectWholeStream(stream, stopAndDrain(link));
  const ReceiverStats s = link.core.stats();
  EXPECT_EQ(s.rejectedTotal(), 0u);
  EXPECT_EQ(s.unverified, 0u);
  EXPECT_EQ(s.accepted, sender.stats().datagrams);
}

// A keyed receiver facing `senderKey`: everything refused, for `cause`.
void expectAllRefused(ReceiverCoreConfig receiver, const Key& senderKey, Reject cause) {
  Link link(std::move(receiver));
  Sender sender("127.0.0.1", 9, senderKey);
  tapInto(sender, link);
  sendStream(sender, makeStream(5, 20'000, 40'000, 4));
  const Received got = stopAndDrain(link);
  const ReceiverStats s = link.core.stats();
  EXPECT_EQ(rejected(s, cause), sender.stats().datagrams) << rejectName(cause);
  EXPECT_EQ(s.rejectedTotal(), sender.stats().datagrams);
  EXPECT_EQ(s.accepted, 0u);
  EXPECT_TRUE(got.frames.empty());
  EXPECT_TRUE(got.hellos.empty());
  EXPECT_EQ(got.ends, std::vector<std::string>{"stopped"});
}

TEST_F(KeyedStream, UnauthenticatedSenderIsRefusedWhole) {
  expectAllRefused(keyed(), {}, Reject::Unauthenticated);
}

TEST_F(KeyedStream, WrongKeySenderIsRefusedAsBadTag) {
  const Key wrong{Bytes(32, 0x42)};
  expectAllRefused(keyed(), wrong, Reject::BadTag);
}

TEST_F(KeyedStream, ReceiverWithoutKeyPassesTaggedStreamAsUnverified) {
  Link link;
  Sender sender("127.0.0.1", 9, loadKeyFile(path_.string()));
  tapInto(sender, link);
  const Stream stream = makeStream(5, 20'000, 40'000, 5);
  sendStream(sender, stream);
  expectWholeStream(stream, stopAndDrain(link));
  EXPECT_EQ(link.core.stats().unverified, sender.stats().datagrams);
}

TEST(NetStream, OnlyTheAcceptedAddressIsListenedTo) {
  for (const std::string from : {"127.0.0.2", "::1", "127.0.0.1", "::ffff:127.0.0.1"}) {
    ReceiverCoreConfig config;
    config.acceptFrom = parseIpAddress("127.0.0.1");
    Link link(config);
    Sender sender("127.0.0.1", 9, {});
    tapInto(sender, link, peer(from));
    sendStream(sender, makeStream(5, 20'000, 40'000, 6));
    const Received got = stopAndDrain(link);
    const ReceiverStats s = link.core.stats();
    const bool same = from == "127.0.0.1" || from == "::ffff:127.0.0.1";
    EXPECT_EQ(s.foreignAddress, same ? 0u : s.datagrams) << from;
    EXPECT_EQ(got.frames.size(), same ? 5u : 0u) << from;
    if (same) {
      EXPECT_EQ(s.sender, "127.0.0.1:40000") << "an IPv4-mapped sender shows as IPv4";
    }
  }
}

TEST(NetStream, SecondSessionIsCountedAndLeavesTheFirstAlone) {
  Link link;
  Sender first("127.0.0.1", 9, {}, 1111);
  Sender second("127.0.0.1", 9, {}, 2222);
  tapInto(first, link, peer("10.0.0.1"));
  tapInto(second, link, peer("10.0.0.2"));
  const Stream a = makeStream(20, 20'000, 60'000, 7);
  const Stream b = makeStream(20, 5'000, 30'000, 8);
  first.hello(test::cameraHello("first"));
  second.hello(test::cameraHello("second"));
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    sendFrame(first, a, i);
    sendFrame(second, b, i);
  }
  second.bye();
  first.bye();
  const Received got = stopAndDrain(link);
  expectWholeStream(a, got);
  ASSERT_EQ(got.hellos.size(), 1u);
  EXPECT_EQ(got.hellos[0].name, "first");
  const ReceiverStats s = link.core.stats();
  EXPECT_EQ(s.otherSession, second.stats().datagrams);
  EXPECT_EQ(s.accepted, first.stats().datagrams);
  EXPECT_EQ(s.session, 1111u);
  EXPECT_EQ(s.senderName, "first");
  EXPECT_EQ(s.framesComplete, a.frames.size());
  EXPECT_EQ(s.rejectedTotal(), 0u);
}

TEST(NetStream, FloodOfRandomDatagramsDoesNotCostTheStreamAFrame) {
  Link link;
  Sender sender("127.0.0.1", 9, {});
  tapInto(sender, link);
  std::mt19937 rng(9);
  const std::size_t floodPerFrame = 500;
  const Stream stream = makeStream(100, 20'000, 40'000, 10);
  sender.hello(test::cameraHello("flooded"));
  for (std::size_t i = 0; i < stream.frames.size(); ++i) {
    for (std::size_t k = 0; k < floodPerFrame; ++k) {
      link.deliver(randomBytes(rng, std::uniform_int_distribution<std::size_t>(0, 2000)(rng)),
                   peer("10.0.0.66"));
    }
    sendFrame(sender, stream, i);
  }
  sender.bye();
  expectWholeStream(stream, stopAndDrain(link));
  const ReceiverStats s = link.core.stats();
  EXPECT_EQ(s.rejectedTotal(), floodPerFrame * stream.frames.size());
  EXPECT_EQ(s.accepted, sender.stats().datagrams);
  EXPECT_EQ(s.framesComplete, stream.frames.size());
}

}  // namespace
}  // namespace microsnap::net
