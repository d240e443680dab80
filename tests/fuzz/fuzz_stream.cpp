// Sequences of datagrams through the receiver's socket-free core: the fuzzer's
// bytes choose what each datagram is (type, session, frame ids, fragment
// indices, gyro indices and times, counts, clock stamps, sequence numbers),
// the order, replays of earlier datagrams and the passing of time; every
// datagram is encoded with a right CRC (and, keyed, a right tag), so the bytes
// drive the receiver's logic, not the checksum.  Checked after every step:
// memory and frames in flight stay bounded, the counts add up, and a frame is
// handed on only whole and matching a CRC some fragment claimed.
//
// Input: byte 0 bit 0 chooses a keyed receiver; then operations, each an
// opcode byte and its operands (little-endian, read from the front; missing
// bytes read as 0).
//
// Seed corpus: MICROSNAP_FUZZ_WRITE_SEEDS=DIR fuzz_stream -runs=0 writes a
// clean stream, a stream with forged jumps, and two sessions one after the other.
// MICROSNAP_FUZZ_TRACE=1 fuzz_stream FILE prints the receiver's counts for an input.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "net/fec.h"
#include "net/protocol.h"
#include "net/receiver_core.h"

namespace {

namespace net = microsnap::net;
using Bytes = std::vector<std::uint8_t>;

void check(bool ok) {
  if (!ok) __builtin_trap();
}

constexpr std::int64_t kWallStart_ns = 1'800'000'000'000'000'000;
enum Op : std::uint8_t {
  kHello, kFragment, kGyro, kBye, kAdvance, kExpire, kReplay, kRaw, kParity, kOps
};

// The fuzzer's bytes, front to back.
class Input {
 public:
  explicit Input(std::span<const std::uint8_t> b) : b_(b) {}
  [[nodiscard]] bool empty() const { return pos_ >= b_.size(); }
  template <typename T>
  T get() {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      v |= std::uint64_t{pos_ < b_.size() ? b_[pos_] : std::uint8_t{0}} << (8 * i);
      ++pos_;
    }
    return static_cast<T>(v);
  }
  std::span<const std::uint8_t> bytes(std::size_t n) {
    const std::size_t take = std::min(n, b_.size() - std::min(pos_, b_.size()));
    const auto out = b_.subspan(std::min(pos_, b_.size()), take);
    pos_ += n;
    return out;
  }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
};

// The same encoding, for writing seeds.
struct Output {
  Bytes b;
  template <typename T>
  Output& put(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      b.push_back(static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i)));
    }
    return *this;
  }
};

// Per session: what its sender would number next.
struct SenderState {
  std::uint32_t id = 0, sequence = 0, frame = 0, gyro = 0;
  net::Key bound;  // keyed: the key its session is bound to, once the receiver's ack came
  std::int64_t clock_ns = 1'000'000'000, started_ns = kWallStart_ns;
};

class Harness {
 public:
  explicit Harness(bool keyed) : key_(keyed ? net::Key{Bytes(32, 0x3C)} : net::Key{}) {
    net::ReceiverCoreConfig c;
    c.key = key_;
    c.reassembly.maxInFlight = 8;
    core_.emplace(
        c, [this](net::StreamItem item) { take(std::move(item)); },
        [this](Bytes d, const net::PeerAddress&) { answered(d); });
    for (std::uint32_t i = 0; i < senders_.size(); ++i) {
      senders_[i].id = 0x1000 + i;
      senders_[i].started_ns = kWallStart_ns + i * 1'000'000'000LL;
    }
  }

  void step(Input& in) {
    const auto op = static_cast<Op>(in.get<std::uint8_t>() % kOps);
    SenderState& s = senders_[in.get<std::uint8_t>() % senders_.size()];
    switch (op) {
      case kHello:
        return sendAs(s, in, hello(s, in));
      case kFragment:
        return sendAs(s, in, fragmentOf(s, in));
      case kGyro:
        return sendAs(s, in, gyro(s, in));
      case kBye:
        return sendAs(s, in, bye(s, in));
      case kAdvance:
        return advance(in.get<std::uint32_t>() % 5'000'000'000u);
      case kExpire:  // the receiver's timers: expiry, and the Nacks due
        core_->poll(mono_ns_);
        return core_->expire(mono_ns_);
      case kReplay:
        return replay(in.get<std::uint8_t>());
      case kRaw:
        return raw(in);
      case kParity:
        return sendAs(s, in, parityOf(s, in));
      case kOps:
        break;
    }
  }

  // Every answer is a well-formed Nack, HelloAck or Report of the session followed,
  // tagged when the stream is keyed (read here without the key: a bound one's
  // key holds the receiver's random nonce).
  // A HelloAck binds its session's sender, as a real sender would be bound.
  void answered(const Bytes& d) {
    const net::Decoded decoded = net::decode(d, {});
    const bool answer = decoded.message &&
                        (std::holds_alternative<net::Nack>(decoded.message->payload) ||
                         std::holds_alternative<net::HelloAck>(decoded.message->payload) ||
                         std::holds_alternative<net::Report>(decoded.message->payload));
    if (!answer || decoded.message->header.session != core_->stats().session ||
        decoded.unverified != !key_.empty()) {
      std::abort();
    }
    if (const auto* ack = std::get_if<net::HelloAck>(&decoded.message->payload)) {
      for (SenderState& s : senders_) {
        if (s.id == decoded.message->header.session) {
          s.bound = net::boundKey(key_, ack->nonce, s.id);
        }
      }
    }
  }

  void checkInvariants() const {
    const net::ReceiverStats st = core_->stats();
    check(core_->framesInFlight() <= 8);
    check(core_->bytesInFlight() <= 8 * (3 * std::size_t{net::kMaxFrameBytes} + net::kMaxFragmentData));
    // Every datagram is counted exactly once, by what became of it.
    check(st.datagrams == st.accepted + st.rejectedTotal() + st.foreignAddress + st.otherSession +
                              st.beforeHello + st.staleHellos + st.replayed + st.unbound);
    check(st.framesComplete == framesOut_);
    check(st.gyroReadings == gyroOut_);
  }

  void finish() {
    core_->stop();
    checkInvariants();
    check(ends_ >= 1);
    if (std::getenv("MICROSNAP_FUZZ_TRACE"))
      std::fprintf(stderr, "%s\n", core_->stats().json().c_str());
  }

 private:
  std::int64_t wall() const { return kWallStart_ns + mono_ns_; }
  void advance(std::int64_t ns) { mono_ns_ += ns; }

  net::Hello hello(SenderState& s, Input& in) {
    net::Hello h;
    const auto kind = in.get<std::uint8_t>();
    h.width = kind & 1 ? 640 : 320;
    h.height = kind & 1 ? 480 : 240;
    h.fx = h.fy = kind & 1 ? 500 : 250;
    h.cx = h.width / 2.0;
    h.cy = h.height / 2.0;
    h.frameRate_hz = kind & 2 ? 30 : 0;
    h.gyroRate_hz = kind & 4 ? 200 : 0;
    if (kind & 8) h.width = in.get<std::uint16_t>();  // mostly refused
    if (kind & 16) h.fx = static_cast<double>(in.get<std::uint32_t>()) * 1e-3;
    h.name = "fuzz";
    // The sender's clock: near the receiver's, or off by what the fuzzer says.
    h.wall_ns = wall() + static_cast<std::int32_t>(in.get<std::uint32_t>()) * 100'000LL;
    h.sessionStartWall_ns = std::min(s.started_ns, h.wall_ns);
    return h;
  }

  // One fragment of the sender's frame `frame - back`, or of a frame far off.
  net::Payload fragmentOf(SenderState& s, Input& in) {
    const auto mode = in.get<std::uint8_t>();
    std::uint32_t id = s.frame - std::min<std::uint32_t>(s.frame, mode & 3);
    if (mode & 4) id = in.get<std::uint32_t>();
    const std::size_t size = 1 + in.get<std::uint16_t>() % (mode & 8 ? 60'000 : 3000);
    Bytes& jpeg = frames_.emplace_back(size, static_cast<std::uint8_t>(id * 7 + size));
    if (frames_.size() > 64) frames_.pop_front();
    auto parts = net::fragment(jpeg, id, 1'000'000 + 33'000'000LL * id);
    crcs_.insert(parts[0].frameCrc);
    net::Fragment f = parts[in.get<std::uint16_t>() % parts.size()];
    if (mode & 16) f.count = static_cast<std::uint16_t>(f.count + in.get<std::uint8_t>() % 3);
    if (mode & 32)
      f.totalBytes = std::max<std::uint32_t>(1, in.get<std::uint32_t>() % net::kMaxFrameBytes);
    if (mode & 64) f.frameCrc ^= in.get<std::uint8_t>();
    crcs_.insert(f.frameCrc);
    if ((mode & 0x80) && id == s.frame) ++s.frame;
    return f;
  }

  // One parity shard of the sender's frame `frame - back` (as fragmentOf
  // makes its bytes), at a ratio and block size the fuzzer picks, its fields
  // sometimes bent.  Its frame's CRC is one a fragment may claim.
  net::Payload parityOf(SenderState& s, Input& in) {
    const auto mode = in.get<std::uint8_t>();
    const std::uint32_t id = s.frame - std::min<std::uint32_t>(s.frame, mode & 3);
    const std::size_t size = 1 + in.get<std::uint16_t>() % (mode & 8 ? 60'000 : 3000);
    Bytes& jpeg = frames_.emplace_back(size, static_cast<std::uint8_t>(id * 7 + size));
    if (frames_.size() > 64) frames_.pop_front();
    const double ratio = (1 + in.get<std::uint8_t>() % 100) * 0.01;
    const std::size_t block = 1 + in.get<std::uint8_t>() % net::kMaxFecBlock;
    parity_.push_back(net::makeParity(jpeg, id, 1'000'000 + 33'000'000LL * id, ratio, block));
    if (parity_.size() > 16) parity_.pop_front();
    crcs_.insert(net::crc32(jpeg));
    const std::vector<net::ParityShard>& shards = parity_.back();
    net::Parity p = shards[in.get<std::uint16_t>() % shards.size()].view();
    if (mode & 16) p.parityCount = static_cast<std::uint8_t>(p.parityCount + in.get<std::uint8_t>() % 3);
    if (mode & 32) p.block = static_cast<std::uint16_t>(p.block ^ in.get<std::uint8_t>());
    if (mode & 64) p.frameCrc ^= in.get<std::uint8_t>();
    crcs_.insert(p.frameCrc);
    return p;
  }

  // The sender's counts, give or take two frames and seven readings.
  static net::Payload bye(const SenderState& s, Input& in) {
    const auto frames = static_cast<std::uint32_t>(s.frame + in.get<std::uint8_t>() % 4u - 2u);
    const auto gyro = static_cast<std::uint32_t>(s.gyro + (in.get<std::uint8_t>() & 1 ? 0u : 7u));
    return net::Bye{frames, gyro};
  }

  net::Payload gyro(SenderState& s, Input& in) {
    const auto mode = in.get<std::uint8_t>();
    net::GyroBatch g;
    g.firstIndex = mode & 1 ? in.get<std::uint32_t>() : s.gyro;
    const std::size_t n = 1 + in.get<std::uint8_t>() % net::kMaxGyroPerBatch;
    std::int64_t t = mode & 2 ? static_cast<std::int64_t>(in.get<std::uint64_t>()) : s.clock_ns;
    const std::int64_t step = 1 + in.get<std::uint16_t>() * 1000LL;
    for (std::size_t i = 0; i < n; ++i) {
      g.readings.push_back({t, {0.01 * static_cast<std::int8_t>(in.get<std::uint8_t>()), 0.1, 0}});
      if (__builtin_add_overflow(t, step, &t)) break;
    }
    if (!(mode & 1)) s.gyro += static_cast<std::uint32_t>(g.readings.size());
    if (!(mode & 2)) s.clock_ns = t;
    return g;
  }

  void sendAs(SenderState& s, Input& in, const net::Payload& p) {
    net::Header h;
    h.session = s.id;
    const auto jump = in.get<std::uint8_t>();
    h.sequence = jump == 0xFF ? in.get<std::uint32_t>() : s.sequence++;
    h.sent_ns = s.clock_ns;
    Bytes d;
    try {
      d = net::encode(h, p, s.bound.empty() ? key_ : s.bound);
    } catch (const std::invalid_argument&) {
      return;  // the encoder refuses what cannot be sent (a name too long, a batch too large)
    }
    deliver(d);
  }

  void deliver(const Bytes& d) {
    sent_.push_back(d);
    if (sent_.size() > 32) sent_.pop_front();
    advance(50'000);
    core_->onDatagram(d, from_, {mono_ns_, wall()});
    checkInvariants();
  }

  void replay(std::uint8_t back) {
    if (sent_.empty()) return;
    const Bytes d = sent_[sent_.size() - 1 - back % sent_.size()];
    deliver(d);
  }

  // Bytes of the fuzzer's with the CRC they call for.
  void raw(Input& in) {
    const auto span = in.bytes(in.get<std::uint16_t>() % 1500);
    Bytes d(span.begin(), span.end());
    if (d.size() >= net::kHeaderBytes) {
      const std::size_t payload = d[24] | (std::size_t{d[25]} << 8);
      const std::size_t signedBytes = std::min(d.size(), net::kHeaderBytes + payload);
      for (std::size_t i = 28; i < 32; ++i) d[i] = 0;
      const std::uint32_t crc = net::crc32(std::span(d).first(signedBytes));
      for (std::size_t i = 0; i < 4; ++i) d[28 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    }
    const net::Decoded decoded = net::decode(d, key_);
    if (decoded.message) {
      if (const auto* f = std::get_if<net::Fragment>(&decoded.message->payload)) {
        crcs_.insert(f->frameCrc);
      }
    }
    deliver(d);
  }

  void take(net::StreamItem item) {
    check(!afterEnd_ || std::holds_alternative<net::HelloItem>(item) ||
          std::holds_alternative<net::EndItem>(item));
    if (const auto* f = std::get_if<net::FrameItem>(&item)) {
      ++framesOut_;
      check(!f->bytes.empty() && f->bytes.size() <= net::kMaxFrameBytes);
      check(crcs_.count(net::crc32(f->bytes)) == 1);   // whole, and as some fragment claimed
      check(!lastFrame_ || f->frameId > *lastFrame_);  // in order within a session
      lastFrame_ = f->frameId;
    } else if (const auto* g = std::get_if<net::GyroItem>(&item)) {
      check(!g->readings.empty());
      gyroOut_ += g->readings.size();
      for (std::size_t i = 1; i < g->readings.size(); ++i) {
        check(g->readings[i].t_ns > g->readings[i - 1].t_ns);
      }
    } else if (const auto* h = std::get_if<net::HelloItem>(&item)) {
      if (h->replacesSession || afterEnd_) lastFrame_.reset();
      afterEnd_ = false;
    } else {
      ++ends_;
      afterEnd_ = true;
      lastFrame_.reset();
    }
  }

  net::Key key_;
  std::optional<net::ReceiverCore> core_;
  std::array<SenderState, 3> senders_{};
  std::int64_t mono_ns_ = 1'000'000'000;
  net::PeerAddress from_ = *net::parseIpAddress("10.0.0.2");
  std::deque<Bytes> frames_, sent_;
  std::set<std::uint32_t> crcs_;
  std::deque<std::vector<net::ParityShard>> parity_;  // the shards' bytes stay while sent
  std::uint64_t framesOut_ = 0, gyroOut_ = 0;
  int ends_ = 0;
  bool afterEnd_ = false;
  std::optional<std::uint32_t> lastFrame_;
};

// ---- Seeds -------------------------------------------------------------------

void write(const std::string& path, const Bytes& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

void helloOp(Output& o, std::uint8_t sender) {
  o.put(std::uint8_t{kHello}).put(sender).put(std::uint8_t{7}).put(std::uint32_t{0});
  o.put(std::uint8_t{0});  // no sequence jump
}
// All fragments of the sender's next frame (3000-byte frames: 3 fragments), the last advancing it.
void frameOps(Output& o, std::uint8_t sender) {
  for (std::uint16_t i = 0; i < 3; ++i) {
    o.put(std::uint8_t{kFragment}).put(sender).put(static_cast<std::uint8_t>(i == 2 ? 0x80 : 0));
    o.put(std::uint16_t{2999}).put(i).put(std::uint8_t{0});
  }
}
void gyroOps(Output& o, std::uint8_t sender) {
  o.put(std::uint8_t{kGyro}).put(sender).put(std::uint8_t{0}).put(std::uint8_t{6});
  o.put(std::uint16_t{5000});
  for (int i = 0; i < 7; ++i) o.put(std::uint8_t{3});
  o.put(std::uint8_t{0});
}
void byeOp(Output& o, std::uint8_t sender) {
  o.put(std::uint8_t{kBye})
      .put(sender)
      .put(std::uint8_t{2})
      .put(std::uint8_t{1})
      .put(std::uint8_t{0});
}

void writeSeeds(const std::string& dir) {
  Output clean;
  clean.put(std::uint8_t{0});
  helloOp(clean, 0);
  for (int i = 0; i < 10; ++i) {
    gyroOps(clean, 0);
    frameOps(clean, 0);
  }
  byeOp(clean, 0);
  write(dir + "/clean_stream", clean.b);
  Output keyed = clean;
  keyed.b[0] = 1;
  write(dir + "/keyed_stream", keyed.b);

  Output forged;
  forged.put(std::uint8_t{0});
  helloOp(forged, 0);
  for (int i = 0; i < 6; ++i) {
    frameOps(forged, 0);
    // A fragment far ahead and a gyro batch at a far index and time.
    forged.put(std::uint8_t{kFragment}).put(std::uint8_t{0}).put(std::uint8_t{4});
    forged.put(std::uint32_t{0xFFFFFFF0})
        .put(std::uint16_t{10})
        .put(std::uint16_t{0})
        .put(std::uint8_t{0});
    forged.put(std::uint8_t{kGyro})
        .put(std::uint8_t{0})
        .put(std::uint8_t{3})
        .put(std::uint32_t{0x7FFFFFFF});
    forged.put(std::uint8_t{0})
        .put(std::uint64_t{9'000'000'000'000'000'000ULL})
        .put(std::uint16_t{1});
    forged.put(std::uint8_t{1}).put(std::uint8_t{0});
    forged.put(std::uint8_t{kReplay}).put(std::uint8_t{0}).put(std::uint8_t{3});
  }
  write(dir + "/forged_jumps", forged.b);

  Output two;
  two.put(std::uint8_t{1});
  helloOp(two, 0);
  frameOps(two, 0);
  two.put(std::uint8_t{kAdvance}).put(std::uint8_t{0}).put(std::uint32_t{3'000'000'000u});
  helloOp(two, 1);
  for (int i = 0; i < 4; ++i) frameOps(two, 1);
  byeOp(two, 1);
  write(dir + "/two_sessions", two.b);

  // Each frame loses its middle fragment, and a parity shard rebuilds it.
  Output parity;
  parity.put(std::uint8_t{0});
  helloOp(parity, 0);
  for (int i = 0; i < 5; ++i) {
    for (std::uint16_t f : {0, 2}) {
      parity.put(std::uint8_t{kFragment}).put(std::uint8_t{0}).put(static_cast<std::uint8_t>(f == 2 ? 0x80 : 0));
      parity.put(std::uint16_t{2999}).put(f).put(std::uint8_t{0});
    }
    // Of the frame just ended (back 1): 3000 bytes, ratio 34%, blocks of 3, shard 0.
    parity.put(std::uint8_t{kParity}).put(std::uint8_t{0}).put(std::uint8_t{1});
    parity.put(std::uint16_t{2999}).put(std::uint8_t{33}).put(std::uint8_t{2}).put(std::uint16_t{0});
    parity.put(std::uint8_t{0});
  }
  byeOp(parity, 0);
  write(dir + "/parity_rebuilds", parity.b);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("MICROSNAP_FUZZ_WRITE_SEEDS")) writeSeeds(dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in({data, size});
  Harness h((in.get<std::uint8_t>() & 1) != 0);
  for (int steps = 0; !in.empty() && steps < 4096; ++steps) h.step(in);
  h.finish();
  return 0;
}
