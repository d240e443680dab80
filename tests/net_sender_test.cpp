// The sending side: what Sender puts on the wire is always what decode()
// accepts, whatever readings and frames it is given.
#include <gtest/gtest.h>

#include <vector>

#include "net/limits.h"
#include "net/protocol.h"
#include "net/sender.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

// A sender whose datagrams are kept instead of sent.
struct Tapped {
  Tapped() : sender("127.0.0.1", 9, {}) {
    sender.setTap([this](Bytes d) { datagrams.push_back(std::move(d)); });
  }
  Sender sender;
  std::vector<Bytes> datagrams;
};

TEST(NetSender, ReadingsFartherApartThanABatchMaySpanGoInSeparateBatches) {
  Tapped t;
  std::vector<GyroReading> readings;
  std::int64_t t_ns = 1'000'000'000;
  for (int i = 0; i < 10; ++i) readings.push_back({t_ns += 5'000'000, {0.1, 0, 0}});
  t_ns += 2 * kMaxGyroBatchSpan_ns;  // the sensor paused: a gap of 2 s
  for (int i = 0; i < 10; ++i) readings.push_back({t_ns += 5'000'000, {0.2, 0, 0}});
  t.sender.gyro(readings);
  std::vector<GyroReading> got;
  std::uint32_t next = 0;
  for (const Bytes& d : t.datagrams) {
    const Decoded back = decode(d, {});
    ASSERT_TRUE(back.message) << rejectName(back.reject) << ": " << back.detail;
    const auto& batch = std::get<GyroBatch>(back.message->payload);
    EXPECT_EQ(batch.firstIndex, next);
    next += static_cast<std::uint32_t>(batch.readings.size());
    got.insert(got.end(), batch.readings.begin(), batch.readings.end());
  }
  ASSERT_EQ(got.size(), readings.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].t_ns, readings[i].t_ns);
  EXPECT_EQ(t.datagrams.size(), 2u);
}

}  // namespace
}  // namespace microsnap::net
