// The receiver and sender over real UDP on 127.0.0.1: a clean stream arrives
// whole; through a relay that drops, reorders, duplicates and corrupts, what
// arrives is exactly what could arrive and every loss and refusal is counted;
// keys, address filters, second senders and floods are handled.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "net/handoff_queue.h"
#include "net/protocol.h"
#include "net/receiver.h"
#include "net/sender.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;
using namespace std::chrono_literals;

constexpr auto kFramePeriod = 5ms;        // pacing, so loopback itself loses nothing
constexpr auto kHangGuard = 30s;          // how long to wait before calling it a hang
constexpr std::size_t kGyroPerFrame = 7;  // 200 Hz beside 30 frames/s

// When frame i is due, counted from `start`.
std::chrono::steady_clock::time_point frameTime(std::chrono::steady_clock::time_point start,
                                                std::size_t i) {
  return start + static_cast<int>(i) * kFramePeriod;
}

std::size_t rejected(const ReceiverStats& s, Reject r) {
  return s.rejected[static_cast<std::size_t>(r)];
}

template <typename Done>
bool waitUntil(Done done) {
  const auto deadline = std::chrono::steady_clock::now() + kHangGuard;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

Bytes randomBytes(std::mt19937& rng, std::size_t n) {
  Bytes b(n);
  std::uniform_int_distribution<int> byte(0, 255);
  for (auto& v : b) v = static_cast<std::uint8_t>(byte(rng));
  return b;
}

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

Hello testHello(const std::string& name) {
  Hello h;
  h.width = 640;
  h.height = 480;
  h.fx = h.fy = 500;
  h.cx = 320;
  h.cy = 240;
  h.frameRate_hz = 30;
  h.gyroRate_hz = 200;
  h.name = name;
  return h;
}

void sendFrame(Sender& s, const Stream& stream, std::size_t i) {
  s.frame(stream.frames[i], stream.capture_ns[i]);
  s.gyro(std::span(stream.gyro).subspan(i * kGyroPerFrame, kGyroPerFrame));
}

// Hello, each frame and its gyro at kFramePeriod, bye.
void sendStream(Sender& s, const Stream& stream, const std::string& name = "loopback") {
  s.hello(testHello(name));
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < stream.frames.size(); ++i) {
    std::this_thread::sleep_until(frameTime(start, i));
    sendFrame(s, stream, i);
  }
  s.bye();
}

ReceiverConfig loopbackConfig(Key key = {}) {
  ReceiverConfig c;
  c.bindAddress = "127.0.0.1";
  c.port = 0;
  c.key = std::move(key);
  // A stalled test machine must not turn into a timed-out frame: losses here
  // are the network's (or the relay's), and a frame given up is given up on
  // completion of a newer one or at the bye.
  c.reassembly.timeout_ns = 10'000'000'000;
  return c;
}

// A receiver on a free port and a queue that holds a whole test's stream.
struct Endpoint {
  explicit Endpoint(ReceiverConfig config)
      : queue(4096, HandoffQueue::Policy::NewestWins, 1 << 16), receiver(std::move(config), queue) {
    receiver.start();
  }
  HandoffQueue queue;
  Receiver receiver;
};

struct Received {
  std::vector<FrameItem> frames;
  std::vector<GyroReading> gyro;
  std::vector<Hello> hellos;
  std::vector<std::string> ends;
};

// Stops the receiver and takes everything it handed on.
Received stopAndDrain(Endpoint& e) {
  e.receiver.stop();
  Received r;
  while (auto item = e.queue.pop(0ms)) {
    if (auto* f = std::get_if<FrameItem>(&*item)) r.frames.push_back(std::move(*f));
    if (auto* g = std::get_if<GyroItem>(&*item)) {
      r.gyro.insert(r.gyro.end(), g->readings.begin(), g->readings.end());
    }
    if (auto* h = std::get_if<HelloItem>(&*item)) r.hellos.push_back(h->hello);
    if (auto* end = std::get_if<EndItem>(&*item)) r.ends.push_back(end->reason);
  }
  return r;
}

bool sameReading(const GyroReading& a, const GyroReading& b) {
  return a.t_ns == b.t_ns && a.rate_rad_s == b.rate_rad_s;
}

void expectWholeStream(const Stream& sent, const Received& got) {
  ASSERT_EQ(got.frames.size(), sent.frames.size());
  for (std::size_t i = 0; i < sent.frames.size(); ++i) {
    EXPECT_EQ(got.frames[i].frameId, i);
    EXPECT_EQ(got.frames[i].capture_ns, sent.capture_ns[i]);
    EXPECT_TRUE(got.frames[i].bytes == sent.frames[i]) << "frame " << i << " differs";
  }
  EXPECT_TRUE(
      std::equal(got.gyro.begin(), got.gyro.end(), sent.gyro.begin(), sent.gyro.end(), sameReading))
      << got.gyro.size() << " of " << sent.gyro.size() << " gyro readings, or not the same";
}

// Waits until the receiver has taken `datagrams` datagrams (and the bye, if
// one is due); a shortfall is loopback's loss, which no count here can explain.
::testing::AssertionResult receivedAll(const Receiver& r, std::uint64_t datagrams, bool bye) {
  const bool done = waitUntil([&] {
    const ReceiverStats s = r.stats();
    return s.datagrams >= datagrams && (!bye || s.bye);
  });
  if (done) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "the receiver got " << r.stats().datagrams << " of " << datagrams
         << " datagrams sent over loopback: the kernel dropped some (socket buffers too small "
            "or the machine too busy), so the counts cannot be checked";
}

TEST(NetLoopback, CleanStreamArrivesWholeInOrderAndIsCounted) {
  Endpoint e(loopbackConfig());
  Sender sender("127.0.0.1", e.receiver.port(), {});
  const Stream stream = makeStream(60, 20'000, 120'000, 1);
  sendStream(sender, stream, "clean");
  ASSERT_TRUE(receivedAll(e.receiver, sender.stats().datagrams, true));
  const Received got = stopAndDrain(e);
  expectWholeStream(stream, got);
  ASSERT_EQ(got.hellos.size(), 1u);
  EXPECT_EQ(got.hellos[0], testHello("clean"));
  EXPECT_EQ(got.ends, std::vector<std::string>{"bye"});

  const ReceiverStats s = e.receiver.stats();
  EXPECT_EQ(s.datagrams, sender.stats().datagrams);
  EXPECT_EQ(s.accepted, sender.stats().datagrams);
  EXPECT_EQ(s.rejectedTotal(), 0u);
  EXPECT_EQ(s.framesComplete, 60u);
  EXPECT_EQ(s.framesDroppedTotal(), 0u);
  EXPECT_EQ(s.framesUnseen, 0u);
  EXPECT_EQ(s.framesQueueDropped, 0u);
  EXPECT_EQ(s.duplicateFragments + s.staleFragments, 0u);
  EXPECT_EQ(s.gyroReadings, stream.gyro.size());
  EXPECT_EQ(s.gyroLost + s.gyroGaps + s.gyroStale, 0u);
  EXPECT_EQ(s.otherSession + s.foreignAddress + s.beforeHello + s.unverified, 0u);
  EXPECT_TRUE(s.bye);
  EXPECT_EQ(s.byeFramesSent, 60u);
  EXPECT_EQ(s.byeGyroSent, stream.gyro.size());
  EXPECT_EQ(s.session, sender.session());
  EXPECT_EQ(s.senderName, "clean");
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
  std::uint64_t sendFailures = 0;
};

// A UDP relay on 127.0.0.1 between sender and receiver, with its own thread,
// harming datagrams at `rate`: with that probability a datagram is dropped,
// held back (sent after the next 1..3), duplicated, bit-flipped or truncated
// (one of the five at random), and at a fifth of it garbage goes in before a
// datagram.  Hello and bye pass untouched: they open and close the session
// every count refers to.
class FaultRelay {
 public:
  FaultRelay(std::uint16_t receiverPort, double rate, std::uint32_t seed)
      : rate_(rate), rng_(seed) {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd_ < 0) throw std::runtime_error("relay: no socket");
    const int buffer = 4 << 20;
    setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
    setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &buffer, sizeof buffer);
    timeval timeout{0, 50'000};  // so the thread sees stop_ in time
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    sockaddr_in self = loopback(0);
    if (bind(fd_, reinterpret_cast<sockaddr*>(&self), sizeof self) != 0) {
      throw std::runtime_error("relay: cannot bind");
    }
    socklen_t length = sizeof self;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&self), &length);
    port_ = ntohs(self.sin_port);
    to_ = loopback(receiverPort);
    thread_ = std::thread([this] { run(); });
  }
  ~FaultRelay() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    close(fd_);
  }
  FaultRelay(const FaultRelay&) = delete;
  FaultRelay& operator=(const FaultRelay&) = delete;

  [[nodiscard]] std::uint16_t port() const { return port_; }
  // Waits until the relay has passed on the bye; its log is then complete.
  const RelayLog* finish() {
    if (!waitUntil([&] { return byeForwarded_.load(); })) return nullptr;
    thread_.join();
    return &log_;
  }
  [[nodiscard]] std::uint64_t receivedFromSender() const { return fromSender_; }

 private:
  static sockaddr_in loopback(std::uint16_t port) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return a;
  }

  void run() {
    Bytes buffer(65536);
    while (!stop_ && !byeForwarded_) {
      const ssize_t n = recv(fd_, buffer.data(), buffer.size(), 0);
      if (n < 0) continue;  // the timeout: look at stop_ again
      ++fromSender_;
      onDatagram(Bytes(buffer.begin(), buffer.begin() + n));
    }
  }

  void send(const Bytes& d, Forwarded record) {
    record.bytes = d.size();
    const ssize_t n =
        sendto(fd_, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
    if (n != static_cast<ssize_t>(d.size())) ++log_.sendFailures;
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
    if (o.type == MessageType::Bye) byeForwarded_ = true;
  }

  struct Held {
    Bytes bytes;
    std::size_t original = 0;
    int after = 0;
  };
  double rate_;
  std::mt19937 rng_;
  int fd_ = -1;
  std::uint16_t port_ = 0;
  sockaddr_in to_{};
  std::thread thread_;
  std::atomic<bool> stop_{false}, byeForwarded_{false};
  std::atomic<std::uint64_t> fromSender_{0};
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
  EXPECT_TRUE(std::equal(got.gyro.begin(), got.gyro.end(), want.begin(), want.end(), sameReading));
}

class FaultInjection : public ::testing::TestWithParam<double> {};

TEST_P(FaultInjection, WhatArrivesIsExactlyWhatCouldAndEveryLossIsCounted) {
  const double rate = GetParam();
  Endpoint e(loopbackConfig());
  FaultRelay relay(e.receiver.port(), rate, 1000 + static_cast<std::uint32_t>(rate * 100));
  Sender sender("127.0.0.1", relay.port(), {});
  // 5 to 31 fragments a frame: more than the relay's reordering can carry a
  // fragment past, so a frame is lost only for want of a fragment.
  const Stream stream = makeStream(60, 6'000, 40'000, 2 + static_cast<std::uint32_t>(rate * 100));
  sendStream(sender, stream, "faulty");
  const RelayLog* log = relay.finish();
  ASSERT_NE(log, nullptr) << "the relay never passed on the bye";
  ASSERT_EQ(relay.receivedFromSender(), sender.stats().datagrams)
      << "loopback lost datagrams between sender and relay";
  ASSERT_EQ(log->sendFailures, 0u);
  ASSERT_TRUE(receivedAll(e.receiver, log->forwarded.size(), true));
  const Received got = stopAndDrain(e);
  const ReceiverStats s = e.receiver.stats();
  ASSERT_EQ(s.datagrams, log->forwarded.size()) << "more datagrams arrived than were forwarded";
  const Expected want = expectedFrom(*log);
  printFigure(rate, want, s, stream.frames.size(), stream.gyro.size());
  expectFramesAsExpected(stream, want, got, s);
  expectRejectsAsExpected(want, s);
  expectGyroAsExpected(stream, want, *log, got, s);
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

class KeyedLoopback : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::temp_directory_path() /
            ("microsnap_loopback_" + std::to_string(getpid()) + ".key");
    std::ofstream(path_) << "5f1c9a0e7b3d2c4a6e8f0b1d3c5a7e9f\n";
  }
  void TearDown() override { std::filesystem::remove(path_); }
  std::filesystem::path path_;
};

TEST_F(KeyedLoopback, SameKeyOnBothEndsPassesEverything) {
  const Key key = loadKeyFile(path_.string());
  Endpoint e(loopbackConfig(key));
  Sender sender("127.0.0.1", e.receiver.port(), key);
  const Stream stream = makeStream(10, 20'000, 60'000, 3);
  sendStream(sender, stream);
  ASSERT_TRUE(receivedAll(e.receiver, sender.stats().datagrams, true));
  expectWholeStream(stream, stopAndDrain(e));
  const ReceiverStats s = e.receiver.stats();
  EXPECT_EQ(s.rejectedTotal(), 0u);
  EXPECT_EQ(s.unverified, 0u);
  EXPECT_EQ(s.accepted, sender.stats().datagrams);
}

// A keyed receiver facing `senderKey`: everything refused, for `cause`.
void expectAllRefused(const Key& receiverKey, const Key& senderKey, Reject cause) {
  Endpoint e(loopbackConfig(receiverKey));
  Sender sender("127.0.0.1", e.receiver.port(), senderKey);
  sendStream(sender, makeStream(5, 20'000, 40'000, 4));
  ASSERT_TRUE(receivedAll(e.receiver, sender.stats().datagrams, false));
  const Received got = stopAndDrain(e);
  const ReceiverStats s = e.receiver.stats();
  EXPECT_EQ(rejected(s, cause), sender.stats().datagrams) << rejectName(cause);
  EXPECT_EQ(s.rejectedTotal(), sender.stats().datagrams);
  EXPECT_EQ(s.accepted, 0u);
  EXPECT_TRUE(got.frames.empty());
  EXPECT_TRUE(got.hellos.empty());
  EXPECT_EQ(got.ends, std::vector<std::string>{"stopped"});
}

TEST_F(KeyedLoopback, UnauthenticatedSenderIsRefusedWhole) {
  expectAllRefused(loadKeyFile(path_.string()), {}, Reject::Unauthenticated);
}

TEST_F(KeyedLoopback, WrongKeySenderIsRefusedAsBadTag) {
  const Key wrong{Bytes(32, 0x42)};
  expectAllRefused(loadKeyFile(path_.string()), wrong, Reject::BadTag);
}

TEST_F(KeyedLoopback, ReceiverWithoutKeyPassesTaggedStreamAsUnverified) {
  Endpoint e(loopbackConfig());
  Sender sender("127.0.0.1", e.receiver.port(), loadKeyFile(path_.string()));
  const Stream stream = makeStream(5, 20'000, 40'000, 5);
  sendStream(sender, stream);
  ASSERT_TRUE(receivedAll(e.receiver, sender.stats().datagrams, true));
  expectWholeStream(stream, stopAndDrain(e));
  EXPECT_EQ(e.receiver.stats().unverified, sender.stats().datagrams);
}

// A receiver accepting only `acceptFrom`, fed a short stream from 127.0.0.1.
ReceiverStats streamWithAcceptFrom(const std::string& acceptFrom, Received& got) {
  ReceiverConfig config = loopbackConfig();
  config.acceptFrom = acceptFrom;
  Endpoint e(config);
  Sender sender("127.0.0.1", e.receiver.port(), {});
  const Stream stream = makeStream(5, 20'000, 40'000, 6);
  sendStream(sender, stream);
  EXPECT_TRUE(receivedAll(e.receiver, sender.stats().datagrams, false));
  got = stopAndDrain(e);
  ReceiverStats s = e.receiver.stats();
  EXPECT_EQ(s.datagrams, sender.stats().datagrams);
  return s;
}

// stop() at any moment returns, also when the receiver's periodic tick (every
// 20 ms) comes due just as it stops: the times swept cover that moment.  A
// receiver whose stop() hangs is left running (leaked) so the test can fail.
TEST(NetLoopback, StopReturnsWheneverItIsCalled) {
  for (int delay_us = 15'000; delay_us <= 25'000; delay_us += 400) {
    auto* e = new Endpoint(loopbackConfig());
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

TEST(NetLoopback, OnlyTheAcceptedAddressIsListenedTo) {
  Received got;
  const ReceiverStats other = streamWithAcceptFrom("127.0.0.2", got);
  EXPECT_EQ(other.foreignAddress, other.datagrams);
  EXPECT_EQ(other.accepted + other.rejectedTotal(), 0u);
  EXPECT_TRUE(got.frames.empty());
  const ReceiverStats same = streamWithAcceptFrom("127.0.0.1", got);
  EXPECT_EQ(same.foreignAddress, 0u);
  EXPECT_EQ(got.frames.size(), 5u);
  ReceiverConfig bad = loopbackConfig();
  bad.acceptFrom = "not-an-address";
  HandoffQueue queue(1, HandoffQueue::Policy::NewestWins);
  Receiver receiver(bad, queue);
  EXPECT_THROW(receiver.start(), std::runtime_error);
}

TEST(NetLoopback, SecondSessionIsCountedAndLeavesTheFirstAlone) {
  Endpoint e(loopbackConfig());
  Sender first("127.0.0.1", e.receiver.port(), {}, 1111);
  Sender second("127.0.0.1", e.receiver.port(), {}, 2222);
  const Stream a = makeStream(20, 20'000, 60'000, 7);
  const Stream b = makeStream(20, 5'000, 30'000, 8);
  first.hello(testHello("first"));
  ASSERT_TRUE(waitUntil([&] { return e.receiver.stats().hellos == 1; }));
  second.hello(testHello("second"));
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    std::this_thread::sleep_until(frameTime(start, i));
    sendFrame(first, a, i);
    sendFrame(second, b, i);
  }
  second.bye();
  // Both senders' datagrams in before the first says bye (which frees the receiver).
  ASSERT_TRUE(receivedAll(e.receiver, first.stats().datagrams + second.stats().datagrams, false));
  first.bye();
  ASSERT_TRUE(receivedAll(e.receiver, first.stats().datagrams + second.stats().datagrams, true));
  const Received got = stopAndDrain(e);
  expectWholeStream(a, got);
  ASSERT_EQ(got.hellos.size(), 1u);
  EXPECT_EQ(got.hellos[0].name, "first");
  const ReceiverStats s = e.receiver.stats();
  EXPECT_EQ(s.otherSession, second.stats().datagrams);
  EXPECT_EQ(s.accepted, first.stats().datagrams);
  EXPECT_EQ(s.session, 1111u);
  EXPECT_EQ(s.senderName, "first");
  EXPECT_EQ(s.framesComplete, a.frames.size());
  EXPECT_EQ(s.rejectedTotal(), 0u);
}

// Random datagrams from another socket, kept at most `ahead` in front of what
// the receiver has taken, so the kernel's buffer (not the receiver) is never the limit.
void flood(Sender& from, const Receiver& r, const std::atomic<std::uint64_t>& streamSent,
           std::size_t datagrams, std::uint64_t ahead) {
  std::mt19937 rng(9);
  std::uint64_t taken = 0;
  for (std::size_t i = 0; i < datagrams; ++i) {
    while (i + streamSent > taken + ahead) {
      taken = r.stats().datagrams;
      if (i + streamSent > taken + ahead) std::this_thread::sleep_for(100us);
    }
    from.raw(randomBytes(rng, std::uniform_int_distribution<std::size_t>(0, 2000)(rng)));
  }
}

TEST(NetLoopback, FloodOfRandomDatagramsDoesNotCostTheStreamAFrame) {
  Endpoint e(loopbackConfig());
  Sender sender("127.0.0.1", e.receiver.port(), {});
  Sender flooder("127.0.0.1", e.receiver.port(), {});
  const std::size_t floodDatagrams = 100'000;
  const Stream stream = makeStream(2000, 20'000, 40'000, 10);
  std::atomic<std::uint64_t> streamSent{0};
  std::atomic<bool> flooding{true};
  sender.hello(testHello("flooded"));
  streamSent = sender.stats().datagrams;
  std::thread attacker([&] {
    flood(flooder, e.receiver, streamSent, floodDatagrams, 1000);
    flooding = false;
  });
  // The stream goes on for as long as the flood does (at least 30 frames).
  Stream sent;
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < stream.frames.size() && (flooding || i < 30); ++i) {
    std::this_thread::sleep_until(frameTime(start, i));
    sendFrame(sender, stream, i);
    streamSent = sender.stats().datagrams;
    sent.frames.push_back(stream.frames[i]);
    sent.capture_ns.push_back(stream.capture_ns[i]);
    sent.gyro.insert(sent.gyro.end(), stream.gyro.begin() + i * kGyroPerFrame,
                     stream.gyro.begin() + (i + 1) * kGyroPerFrame);
  }
  attacker.join();
  sender.bye();
  ASSERT_TRUE(receivedAll(e.receiver, sender.stats().datagrams + floodDatagrams, true));
  expectWholeStream(sent, stopAndDrain(e));
  const ReceiverStats s = e.receiver.stats();
  EXPECT_EQ(s.rejectedTotal(), floodDatagrams);
  EXPECT_EQ(s.accepted, sender.stats().datagrams);
  EXPECT_EQ(s.framesComplete, sent.frames.size());
}

}  // namespace
}  // namespace microsnap::net
