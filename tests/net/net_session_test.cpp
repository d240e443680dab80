// Which session the receiver follows (issue 11, item 9): a forged hello sent
// before the real sender, or a sender that restarts without a bye, must not
// lock the receiver out for good.  A session that has gone silent for the
// session timeout gives way to the next session's hello; a session that is
// streaming never does.  The new session's items continue on the stream's
// clock, so processing and recording see one stream.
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

Hello helloNamed(const std::string& name, std::uint16_t width = 640) {
  return test::cameraHello(name, width);
}

// A receiver core on a virtual clock the test moves, and what it hands on.
struct CoreReceiver {
  ReceiverCore core{{}, [this](StreamItem item) { items.push_back(std::move(item)); }};
  std::vector<StreamItem> items;
  std::int64_t now_ns = 10 * kSecond_ns;

  std::vector<const HelloItem*> hellos() const {
    std::vector<const HelloItem*> out;
    for (const auto& i : items) {
      if (const auto* h = std::get_if<HelloItem>(&i)) out.push_back(h);
    }
    return out;
  }
  std::vector<const FrameItem*> frames() const {
    std::vector<const FrameItem*> out;
    for (const auto& i : items) {
      if (const auto* f = std::get_if<FrameItem>(&i)) out.push_back(f);
    }
    return out;
  }
  // Every time handed on (readings and frames), in order.
  std::vector<std::int64_t> times() const {
    std::vector<std::int64_t> out;
    for (const auto& i : items) {
      if (const auto* f = std::get_if<FrameItem>(&i)) out.push_back(f->capture_ns);
      if (const auto* g = std::get_if<GyroItem>(&i)) {
        for (const auto& r : g->readings) out.push_back(r.t_ns);
      }
    }
    return out;
  }
};

// A sender of one session on its own clock, streaming 30 frames a second.
class ClockedSender {
 public:
  ClockedSender(CoreReceiver& to, std::uint32_t session, std::string name, std::int64_t clock_ns,
         std::uint16_t width = 640)
      : to_(to), name_(std::move(name)), clock_ns_(clock_ns), width_(width) {
    header_.session = session;
  }
  void send(const Payload& p) {
    header_.sent_ns = clock_ns_;
    to_.core.onDatagram(encode(header_, p, {}), from_, {to_.now_ns, 0});
    ++header_.sequence;
  }
  void hello() { send(helloNamed(name_, width_)); }
  // `seconds` of stream, a hello at the start of each second, as a sender's heartbeat.
  void stream(double seconds) {
    const int frames = static_cast<int>(seconds * 30);
    for (int i = 0; i < frames; ++i) {
      if (i % 30 == 0) hello();
      GyroBatch g;
      g.firstIndex = gyro_;
      for (int k = 0; k < 6; ++k) g.readings.push_back({clock_ns_ + k * 5'555'555, {0, 0.1, 0}});
      gyro_ += 6;
      send(g);
      const Bytes jpeg(2000, static_cast<std::uint8_t>(frame_));
      for (const Fragment& f : fragment(jpeg, frame_, clock_ns_ + 33'000'000)) send(f);
      ++frame_;
      clock_ns_ += 33'333'333;
      to_.now_ns += 33'333'333;
    }
  }

 private:
  CoreReceiver& to_;
  Header header_;
  std::string name_;
  std::int64_t clock_ns_;
  std::uint16_t width_;
  std::uint32_t frame_ = 0, gyro_ = 0;
  PeerAddress from_ = *parseIpAddress("192.168.1.30");
};

TEST(Sessions, AForgedHelloBeforeTheSenderHoldsTheReceiverOnlyUntilItFallsSilent) {
  CoreReceiver r;
  ClockedSender forger(r, 0xBAD, "forged", 5 * kSecond_ns);
  forger.hello();  // and nothing more
  r.now_ns += kSecond_ns / 2;
  ClockedSender real(r, 0x600D, "real", 100 * kSecond_ns);
  real.stream(5);
  const ReceiverStats s = r.core.stats();
  EXPECT_EQ(s.session, 0x600Du) << s.json();
  EXPECT_EQ(s.sessionsFollowed, 1u);
  EXPECT_GT(s.otherSession, 0u) << "the real stream before the forged session timed out";
  const auto hellos = r.hellos();
  ASSERT_EQ(hellos.size(), 2u);
  EXPECT_EQ(hellos[1]->hello.name, "real");
  EXPECT_TRUE(hellos[1]->replacesSession);
  EXPECT_EQ(hellos[1]->session, 0x600Du);
  // The forged session held it for its 2 s timeout (less the half second before
  // the real sender began); the next heartbeat took over.
  EXPECT_GE(r.frames().size(), 30u * 5 - 30 * 3);
}

TEST(Sessions, ASenderThatRestartsWithoutAByeIsFollowedAndItsClockSpliced) {
  CoreReceiver r;
  ClockedSender first(r, 1, "before", 500 * kSecond_ns);
  first.stream(3);
  const std::int64_t lastOfFirst = r.times().back();
  r.now_ns += 3 * kSecond_ns;                   // the sender restarts: silence, then a new session
  ClockedSender again(r, 2, "after", 7 * kSecond_ns);  // a new process: its clock starts anew
  again.stream(2);
  const ReceiverStats s = r.core.stats();
  EXPECT_EQ(s.session, 2u);
  EXPECT_EQ(s.sessionsFollowed, 1u);
  EXPECT_EQ(s.otherSession, 0u);
  ASSERT_EQ(r.frames().size(), 30u * 5);
  EXPECT_EQ(s.framesComplete, 30u * 5) << "the counts cover both sessions";
  const auto t = r.times();
  EXPECT_TRUE(std::is_sorted(t.begin(), t.end())) << "one stream clock across the sessions";
  const auto frames = r.frames();
  EXPECT_GT(frames[90]->capture_ns, lastOfFirst);
  EXPECT_LT(frames[90]->capture_ns, lastOfFirst + kSecond_ns / 10);
}

TEST(Sessions, AStreamingSessionIsNeverTakenOver) {
  CoreReceiver r;
  ClockedSender real(r, 1, "real", 100 * kSecond_ns);
  ClockedSender other(r, 2, "other", 100 * kSecond_ns);
  for (int second = 0; second < 6; ++second) {
    real.stream(1);
    other.hello();
  }
  const ReceiverStats s = r.core.stats();
  EXPECT_EQ(s.session, 1u);
  EXPECT_EQ(s.sessionsFollowed, 0u);
  EXPECT_EQ(s.otherSession, 6u);
  EXPECT_EQ(r.frames().size(), 180u);
}

TEST(Sessions, AFollowedSessionWithAnotherCameraSaysSo) {
  CoreReceiver r;
  ClockedSender first(r, 1, "640", 100 * kSecond_ns);
  first.stream(1);
  r.now_ns += 3 * kSecond_ns;
  ClockedSender wide(r, 2, "800", 100 * kSecond_ns, 800);
  wide.stream(1);
  const auto hellos = r.hellos();
  ASSERT_EQ(hellos.size(), 2u);
  EXPECT_TRUE(hellos[1]->replacesSession);
  EXPECT_EQ(hellos[1]->hello.width, 800);
  EXPECT_FALSE(sameCamera(hellos[0]->hello, hellos[1]->hello));
}

}  // namespace
}  // namespace microsnap::net
