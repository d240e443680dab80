// A gyroscope beside a camera: its readings stamped as they arrive (a flood
// dropped), turned into the camera frame, merged before the frames in time
// order; and a phone's lines read from a real UDP socket on loopback.
#include "app/send/gyro_feed.h"

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <chrono>
#include <functional>
#include <limits>
#include <thread>

#include "app/send/gyro_items.h"
#include "net/sender.h"

namespace microsnap::app {
namespace {

constexpr std::int64_t kOneMs = 1'000'000;

std::vector<std::int64_t> timesOf(const std::vector<net::GyroReading>& readings) {
  std::vector<std::int64_t> t;
  for (const net::GyroReading& r : readings) t.push_back(r.t_ns);
  return t;
}

TEST(GyroStamper, OneReadingAnArrivalIsStampedAtItAndAFloodIsDropped) {
  GyroStamper s(100);
  EXPECT_EQ(timesOf(s.stamp(1000 * kOneMs, {{1, 2, 3}})),
            (std::vector<std::int64_t>{1000 * kOneMs}));
  EXPECT_TRUE(s.stamp(1000 * kOneMs + kOneMs / 4, {{1, 2, 3}}).empty());  // 4 kHz
  EXPECT_EQ(s.flooded(), 1);
  EXPECT_EQ(timesOf(s.stamp(1000 * kOneMs + kOneMs / 2, {{1, 2, 3}})),
            (std::vector<std::int64_t>{1000 * kOneMs + kOneMs / 2}));
  EXPECT_TRUE(s.stamp(1000 * kOneMs + kOneMs / 2, {}).empty());
  EXPECT_EQ(s.flooded(), 1);
}

TEST(GyroStamper, ReadingsOfOneArrivalAreSpreadOverTheTimeSinceTheLast) {
  GyroStamper s(100);
  const std::array<double, 3> r{0, 0, 0};
  // The first arrival: one nominal period apart, the last at the arrival.
  EXPECT_EQ(timesOf(s.stamp(1000 * kOneMs, {r, r, r})),
            (std::vector<std::int64_t>{980 * kOneMs, 990 * kOneMs, 1000 * kOneMs}));
  EXPECT_EQ(
      timesOf(s.stamp(1040 * kOneMs, {r, r, r, r})),
      (std::vector<std::int64_t>{1010 * kOneMs, 1020 * kOneMs, 1030 * kOneMs, 1040 * kOneMs}));
  EXPECT_EQ(
      timesOf(s.stamp(1044 * kOneMs, {r, r, r, r})),
      (std::vector<std::int64_t>{1041 * kOneMs, 1042 * kOneMs, 1043 * kOneMs, 1044 * kOneMs}));
  // Four readings in 1 ms: 4 kHz, every other one dropped.
  EXPECT_EQ(timesOf(s.stamp(1045 * kOneMs, {r, r, r, r})),
            (std::vector<std::int64_t>{1044 * kOneMs + kOneMs / 2, 1045 * kOneMs}));
  EXPECT_EQ(s.flooded(), 2);
}

// A gyro whose arrivals the test makes.
class GyroByHand : public GyroFeed {
 public:
  GyroByHand() : GyroFeed("gyro by hand", "lines", 100, AxisMap{}) {}
  using GyroFeed::arrived;
};

class CameraOfItems : public ItemSource {
 public:
  explicit CameraOfItems(std::vector<net::StreamItem> items) : items_(std::move(items)) {}
  std::optional<net::StreamItem> next() override {
    if (i_ == items_.size()) return std::nullopt;
    return items_[i_++];
  }
  void rewind() override { i_ = 0; }
  [[nodiscard]] std::string name() const override { return "camera of items"; }
  [[nodiscard]] std::size_t frames() const override { return 0; }
  [[nodiscard]] std::size_t position() const override { return i_; }
  [[nodiscard]] double secondsOf(std::int64_t t_ns) const override { return 1e-9 * t_ns; }
  [[nodiscard]] std::vector<std::string> status() const override { return {}; }
  [[nodiscard]] bool live() const override { return true; }

 private:
  std::vector<net::StreamItem> items_;
  std::size_t i_ = 0;
};

net::FrameItem frameAt(std::int64_t t_ns) {
  net::FrameItem f;
  f.capture_ns = t_ns;
  return f;
}

TEST(GyroMergedItems, ReadingsComeBeforeTheFrameTheyLeadUpTo) {
  net::HelloItem hello;
  hello.hello.origin_ns = 1000 * kOneMs;
  auto camera = std::make_unique<CameraOfItems>(std::vector<net::StreamItem>{
      hello, frameAt(1010 * kOneMs), frameAt(1030 * kOneMs), net::EndItem{"stopped"}});
  auto gyro = std::make_unique<GyroByHand>();
  for (const std::int64_t t : {990, 1005, 1015, 1025}) gyro->arrived(t * kOneMs, {{1, 2, 3}});
  GyroMergedItems items(std::move(camera), std::move(gyro), 200);

  auto hi = items.next();
  ASSERT_TRUE(hi && std::holds_alternative<net::HelloItem>(*hi));
  EXPECT_EQ(std::get<net::HelloItem>(*hi).hello.gyroRate_hz, 200);
  std::vector<std::vector<std::int64_t>> batches;
  std::vector<std::int64_t> frames;
  while (auto item = items.next()) {
    if (const auto* g = std::get_if<net::GyroItem>(&*item)) {
      batches.push_back(timesOf(g->readings));
      // The device's x, y, z as the camera's x, -y, -z (a phone's rear camera).
      EXPECT_EQ(g->readings.front().rate_rad_s, (std::array<double, 3>{1, -2, -3}));
      EXPECT_EQ(frames.size() + 1, batches.size()) << "one batch before each frame";
    } else if (const auto* f = std::get_if<net::FrameItem>(&*item)) {
      frames.push_back(f->capture_ns);
    } else {
      EXPECT_TRUE(std::holds_alternative<net::EndItem>(*item));
    }
  }
  // The reading before the hello is left out.
  EXPECT_EQ(batches, (std::vector<std::vector<std::int64_t>>{{1005 * kOneMs},
                                                             {1015 * kOneMs, 1025 * kOneMs}}));
  EXPECT_EQ(frames, (std::vector<std::int64_t>{1010 * kOneMs, 1030 * kOneMs}));
  ASSERT_EQ(items.status().size(), 1u);
  EXPECT_EQ(items.status()[0], "gyro by hand: 4 readings, 0 lines refused");
}

// Polls `done` until it holds or a generous 10 s have gone (then the
// expectations after it fail, naming what did not arrive).
void waitUntil(const std::function<bool()>& done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!done() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

TEST(UdpGyroFeed, ReadsAPhonesLinesOnLoopback) {
  namespace asio = boost::asio;
  GyroUdpConfig c;
  c.bind = "127.0.0.1";
  c.format.format = GyroFormat::Hyperimu;
  UdpGyroFeed feed(c, 100, AxisMap{});
  ASSERT_NE(feed.port(), 0);
  asio::io_context io;
  asio::ip::udp::socket phone(io, asio::ip::udp::v4());
  const asio::ip::udp::endpoint to(asio::ip::make_address("127.0.0.1"), feed.port());
  const std::int64_t before_ns = net::Sender::now_ns();
  auto send = [&](const std::string& datagram, std::int64_t readings, std::int64_t refused) {
    phone.send_to(asio::buffer(datagram), to);
    waitUntil([&] {
      const GyroFeedCounts k = feed.counts();
      return k.readings >= readings && k.refused >= refused;
    });
    // The next datagram arrives after this, beyond the 2 kHz flood bound.
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  };
  send("0.4,0.5,0.6#0.7,0.8,0.9#", 2, 0);
  send("1518819953744,0.1,0.2,0.3\r\n", 3, 0);
  send("1518819953744,0.1,0.2,abc\r\n@ a header line\r\n", 3, 1);
  const std::int64_t after_ns = net::Sender::now_ns();

  const GyroFeedCounts k = feed.counts();
  EXPECT_EQ(k.readings, 3);
  EXPECT_EQ(k.refused, 1);
  EXPECT_EQ(k.flooded, 0);
  EXPECT_EQ(feed.summary(),
            "gyro over UDP: 3 readings, 1 lines refused (last: hyperimu: field 3 'abc' is not a "
            "number)");
  const std::vector<net::GyroReading> r = feed.take(std::numeric_limits<std::int64_t>::max());
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].rate_rad_s, (std::array<double, 3>{0.4, -0.5, -0.6}));
  EXPECT_EQ(r[1].rate_rad_s, (std::array<double, 3>{0.7, -0.8, -0.9}));
  EXPECT_EQ(r[2].rate_rad_s, (std::array<double, 3>{0.1, -0.2, -0.3}));
  // On the frames' clock, in order; the first datagram's first reading one period before it.
  EXPECT_GE(r[0].t_ns, before_ns - 10 * kOneMs);
  EXPECT_LT(r[0].t_ns, r[1].t_ns);
  EXPECT_LT(r[1].t_ns, r[2].t_ns);
  EXPECT_LE(r[2].t_ns, after_ns);
  EXPECT_TRUE(feed.take(std::numeric_limits<std::int64_t>::max()).empty());
}

TEST(UdpGyroFeed, APortInUseOrAnAddressThatIsNoneIsNamed) {
  GyroUdpConfig c;
  c.bind = "127.0.0.1";
  UdpGyroFeed first(c, 100, AxisMap{});
  c.port = first.port();
  try {
    UdpGyroFeed second(c, 100, AxisMap{});
    ADD_FAILURE() << "bound a port in use";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(
        std::string(e.what()).find("cannot listen for gyro on 127.0.0.1:" + std::to_string(c.port)),
        std::string::npos)
        << e.what();
  }
  c.bind = "phone.local";
  try {
    UdpGyroFeed third(c, 100, AxisMap{});
    ADD_FAILURE() << "bound a name";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "--gyro-bind: 'phone.local' is not an IP address");
  }
}

}  // namespace
}  // namespace microsnap::app
