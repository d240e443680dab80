// The receiver's arrival times: the kernel's stamp where it is true, and never
// the receiver's own stall held against datagrams that waited in its socket,
// also when the kernel stamped them only as they were read.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "net/arrival_clock.h"
#include "net/reassembler.h"

namespace microsnap::net {
namespace {

constexpr std::int64_t kMs = 1'000'000;
// The wall clock reads this much more than the steady clock, in these tests.
constexpr std::int64_t kWallOffset = 1'700'000'000'000'000'000;

std::optional<std::int64_t> stampAt(std::int64_t mono_ns) {
  return mono_ns + kWallOffset;
}

TEST(ArrivalClock, ATrueKernelStampIsTheArrival) {
  ArrivalClock clock;
  const Arrival a = clock.arrival(500 * kMs, 500 * kMs + kWallOffset, stampAt(20 * kMs));
  EXPECT_EQ(a.mono_ns, 20 * kMs);
  EXPECT_EQ(a.wall_ns, 20 * kMs + kWallOffset);
}

TEST(ArrivalClock, WithoutAStampTheReadTimeIsTheArrival) {
  ArrivalClock clock;
  EXPECT_EQ(clock.arrival(500 * kMs, 500 * kMs + kWallOffset, std::nullopt).mono_ns, 500 * kMs);
}

// Blocked 1.2 s handing a frame on; the datagrams read afterwards, without a
// stamp or stamped as they were read, arrived no later than the stall began.
TEST(ArrivalClock, TheReceiversStallIsNotHeldAgainstWaitingDatagrams) {
  for (const bool stampedOnRead : {false, true}) {
    ArrivalClock clock;
    clock.arrival(10 * kMs, 10 * kMs + kWallOffset, std::nullopt);
    clock.blocked(1200 * kMs);  // from 11 ms to 1211 ms
    const std::int64_t read = 1212 * kMs;
    const auto stamp = stampedOnRead ? stampAt(read) : std::nullopt;
    const Arrival a = clock.arrival(read, read + kWallOffset, stamp);
    EXPECT_GE(a.mono_ns, 10 * kMs) << stampedOnRead;
    EXPECT_LE(a.mono_ns, 12 * kMs) << stampedOnRead;
  }
}

// Once a read found the socket empty, later datagrams arrived after it: the
// stall before is over and counts no more.
TEST(ArrivalClock, AnEmptySocketEndsTheStallsCredit) {
  ArrivalClock clock;
  clock.blocked(1200 * kMs);
  clock.socketEmpty();
  EXPECT_EQ(clock.arrival(1300 * kMs, 1300 * kMs + kWallOffset, std::nullopt).mono_ns, 1300 * kMs);
}

// A stamp after the read (a wall clock stepped back) or before the previous
// arrival (stepped forward) is held within what is possible.
TEST(ArrivalClock, AStampFromASteppedWallClockIsClamped) {
  ArrivalClock clock;
  EXPECT_EQ(clock.arrival(100 * kMs, 100 * kMs + kWallOffset, stampAt(900 * kMs)).mono_ns,
            100 * kMs);
  EXPECT_EQ(clock.arrival(200 * kMs, 200 * kMs + kWallOffset, stampAt(-5000 * kMs)).mono_ns,
            100 * kMs);
  EXPECT_EQ(clock.arrival(300 * kMs, 300 * kMs + kWallOffset, std::nullopt).mono_ns, 300 * kMs);
}

// The property the receiver needs: a frame whose first fragment came before
// the stall and whose others waited in the socket through it is completed,
// not timed out, also when the kernel gave no stamps.
TEST(ArrivalClock, AFrameWhoseFragmentsWaitedThroughAStallIsKept) {
  const std::vector<std::uint8_t> jpeg(3 * kMaxFragmentData, 0x5a);
  const auto parts = fragment(jpeg, 0, 1'000);
  ASSERT_EQ(parts.size(), 3u);
  ArrivalClock clock;
  Reassembler reassembler({.maxInFlight = 8, .timeout_ns = 1000 * kMs});
  EXPECT_TRUE(reassembler.add(parts[0], clock.arrival(5 * kMs, 0, std::nullopt).mono_ns).empty());
  clock.blocked(1200 * kMs);
  EXPECT_TRUE(reassembler.add(parts[1], clock.arrival(1206 * kMs, 0, std::nullopt).mono_ns).empty());
  const auto ready = reassembler.add(parts[2], clock.arrival(1207 * kMs, 0, std::nullopt).mono_ns);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].bytes, jpeg);
  EXPECT_EQ(reassembler.dropped(FrameDrop::Timeout), 0u);
}

}  // namespace
}  // namespace microsnap::net
