// A keyless stream against one forged datagram (issue 11, item 11): a frame id
// or gyro index far ahead, a gyro time far ahead, fragments claiming huge
// frames, a spoofed bye.  Each is refused or made harmless and counted, and
// the real stream goes on; a real stream that jumps (a pause, a receiver that
// joins late) recovers after a few consistent items.  The receiver's core is
// fed directly: nothing is lost that the test does not drop.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "net/protocol.h"
#include "net/receiver_core.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

Hello realHello() {
  return test::cameraHello("real");
}

// A session built datagram by datagram (the real sender's or a forger's, who
// has seen the session id on the network), fed to a core on a virtual clock.
class Session {
 public:
  explicit Session(std::uint32_t id = 0xC0FFEE) { header_.session = id; }

  // Everything the core hands on.
  struct Out {
    std::vector<std::uint32_t> frames;
    std::vector<std::int64_t> gyro;  // reading times
    int hellos = 0, ends = 0;
  };

  void send(const Payload& p) {
    now_ns_ += 100'000;
    header_.sent_ns = now_ns_;
    core_.onDatagram(encode(header_, p, {}), from_, {now_ns_, 0});
    ++header_.sequence;
  }
  void sendAs(std::uint32_t sequence, const Payload& p) {
    const std::uint32_t keep = header_.sequence;
    header_.sequence = sequence;
    send(p);
    header_.sequence = keep;
  }
  void hello() { send(realHello()); }
  // Frame `id`: `fragments` fragments of random bytes.
  void frame(std::uint32_t id, int fragments = 3) {
    const Bytes jpeg = bytes(static_cast<std::size_t>(fragments) * kMaxFragmentData - 100);
    for (const Fragment& f : fragment(jpeg, id, 1'000'000 + 33'000'000 * std::int64_t{id})) send(f);
  }
  // Readings [first, first + n), 5 ms apart from t0.
  void gyro(std::uint32_t first, int n, std::int64_t t0_ns) {
    GyroBatch g;
    g.firstIndex = first;
    for (int i = 0; i < n; ++i) g.readings.push_back({t0_ns + 5'000'000 * i, {0.1, 0, 0}});
    send(g);
  }
  // Frames [from, to) each after its 7 readings, as a sender streams them.
  void stream(std::uint32_t from, std::uint32_t to, std::int64_t offset_ns = 0) {
    for (std::uint32_t i = from; i < to; ++i) {
      gyro(7 * i, 7, offset_ns + 35'000'000 * std::int64_t{i});
      frame(i);
    }
  }
  void advance(std::int64_t ns) { now_ns_ += ns; }

  [[nodiscard]] ReceiverStats stats() const { return core_.stats(); }
  Out out() const { return out_; }
  ReceiverCore& core() { return core_; }

 private:
  Bytes bytes(std::size_t n) { return test::randomBytes(rng_, n); }
  void take(StreamItem item) {
    if (const auto* f = std::get_if<FrameItem>(&item)) out_.frames.push_back(f->frameId);
    if (const auto* g = std::get_if<GyroItem>(&item)) {
      for (const GyroReading& r : g->readings) out_.gyro.push_back(r.t_ns);
    }
    if (std::holds_alternative<HelloItem>(item)) ++out_.hellos;
    if (std::holds_alternative<EndItem>(item)) ++out_.ends;
  }

  Header header_;
  std::mt19937 rng_{5};
  std::int64_t now_ns_ = 1'000'000'000;
  PeerAddress from_ = *parseIpAddress("192.168.1.20");
  Out out_;
  ReceiverCore core_{{}, [this](StreamItem item) { take(std::move(item)); }};
};

std::vector<std::uint32_t> ids(std::uint32_t from, std::uint32_t to) {
  std::vector<std::uint32_t> v;
  for (std::uint32_t i = from; i < to; ++i) v.push_back(i);
  return v;
}

TEST(HostileStream, AFrameIdFarAheadIsRefusedAndTheStreamGoesOn) {
  Session s;
  s.hello();
  s.stream(0, 10);
  const Bytes one(100, 1);
  s.send(fragment(one, 0xFFFFFFF0, 5)[0]);  // a whole, valid frame, far ahead
  s.stream(10, 20);
  s.send(Bye{20, 140});
  EXPECT_EQ(s.out().frames, ids(0, 20));
  const ReceiverStats st = s.stats();
  EXPECT_EQ(st.framesUnseen, 0u) << st.json();
  EXPECT_EQ(st.fragmentsImplausible, 1u);
  EXPECT_EQ(st.staleFragments, 0u);
}

TEST(HostileStream, AGyroIndexFarAheadIsRefusedAndTheStreamGoesOn) {
  Session s;
  s.hello();
  s.stream(0, 10);
  s.gyro(0x7FFFFFFF, 1, 35'000'000 * 10);
  s.stream(10, 20);
  EXPECT_EQ(s.out().gyro.size(), 140u);
  const ReceiverStats st = s.stats();
  EXPECT_EQ(st.gyroImplausible, 1u) << st.json();
  EXPECT_EQ(st.gyroStale + st.gyroLost, 0u);
}

TEST(HostileStream, AGyroTimeFarAheadIsRefusedAndTheStreamGoesOn) {
  Session s;
  s.hello();
  s.stream(0, 10);
  s.gyro(70, 1, 9'000'000'000'000'000'000);  // the next index, at t = 9e18 ns
  s.stream(10, 20);
  EXPECT_EQ(s.out().gyro.size(), 140u) << s.stats().json();
  EXPECT_EQ(s.stats().gyroImplausible, 1u);
}

TEST(HostileStream, ARealStreamThatJumpsRecoversAfterAFewConsistentItems) {
  Session s;
  s.hello();
  s.stream(0, 10);
  // The network lost 10 minutes of it: frame ids, gyro indices and times jump.
  const std::uint32_t later = 10 * 60 * 30;
  s.stream(later, later + 20, 600'000'000'000);
  const auto got = s.out();
  ASSERT_GE(got.frames.size(), 10u + 18u) << s.stats().json();
  EXPECT_EQ(got.frames.back(), later + 19);
  EXPECT_GE(got.gyro.size(), 70u + 7 * 17u);
  const ReceiverStats st = s.stats();
  EXPECT_EQ(st.frameRebases, 1u);
  EXPECT_EQ(st.gyroRebases, 1u);
}

TEST(HostileStream, AReceiverThatJoinsLateFollowsTheStream) {
  Session s;
  s.hello();  // a heartbeat of a stream long under way
  s.stream(5000, 5020, 900'000'000'000);
  EXPECT_GE(s.out().frames.size(), 18u) << s.stats().json();
  EXPECT_EQ(s.out().frames.back(), 5019u);
  EXPECT_GE(s.out().gyro.size(), 7 * 17u);
}

TEST(HostileStream, FragmentsClaimingHugeFramesDoNotEvictTheFrameInProgress) {
  Session s;
  s.hello();
  s.stream(0, 5);
  const Bytes jpeg(8 * kMaxFragmentData, 7);
  const auto real = fragment(jpeg, 5, 200'000'000);
  for (std::size_t i = 0; i < 4; ++i) s.send(real[i]);
  // Eight claims of 4 MiB frames, one fragment each, just ahead of the stream.
  const Bytes huge(kMaxFrameBytes, 9);
  for (std::uint32_t id = 6; id < 14; ++id) s.send(fragment(huge, id, 1)[id]);
  for (std::size_t i = 4; i < real.size(); ++i) s.send(real[i]);
  const auto got = s.out();
  EXPECT_EQ(got.frames, ids(0, 6)) << s.stats().json();
  EXPECT_LE(s.core().bytesInFlight(), 8 * (kMaxFragmentData + 64));
}

TEST(HostileStream, AByeThatCannotBeTheSendersIsRefused) {
  Session s;
  s.hello();
  s.stream(0, 10);
  s.send(Bye{3, 70});           // fewer frames than were received
  s.send(Bye{0xFFFFFFFF, 70});  // more than could have been sent
  s.send(Bye{10, 0xFFFFFFFF});
  s.sendAs(0x80000000, Bye{10, 70});  // a sequence number far from the session's
  s.stream(10, 20);
  EXPECT_EQ(s.out().ends, 0);
  EXPECT_EQ(s.stats().byeRefused, 4u) << s.stats().json();
  s.send(Bye{20, 140});
  EXPECT_EQ(s.out().ends, 1);
  EXPECT_EQ(s.out().frames, ids(0, 20));
  EXPECT_TRUE(s.stats().bye);
}

}  // namespace
}  // namespace microsnap::net
