// Reassembly hands on a frame only whole and CRC-checked, whatever the order
// or repetition of its fragments, and counts every frame it gives up by
// cause; the hand-off queue bounds frames by policy and keeps gyro and order.
#include "net/reassembler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <numeric>
#include <random>
#include <thread>
#include <vector>

#include "net/handoff_queue.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

// A frame's bytes and its fragments, which point into them (so never copied).
struct TestFrame {
  TestFrame(std::size_t size, std::uint32_t id, std::mt19937& rng) : bytes(size) {
    std::uniform_int_distribution<int> byte(0, 255);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(byte(rng));
    parts = fragment(bytes, id, 1'000'000 * std::int64_t{id} + 7);
  }
  TestFrame(const TestFrame&) = delete;
  TestFrame& operator=(const TestFrame&) = delete;
  Bytes bytes;
  std::vector<Fragment> parts;
};

std::unique_ptr<TestFrame> makeFrame(std::size_t size, std::uint32_t id, std::mt19937& rng) {
  return std::make_unique<TestFrame>(size, id, rng);
}

// Adds fragments in the given order; returns every frame handed on.
std::vector<FrameItem> addAll(Reassembler& r, const std::vector<Fragment>& fragments,
                              std::int64_t now_ns = 0) {
  std::vector<FrameItem> out;
  for (const Fragment& f : fragments) {
    for (FrameItem& item : r.add(f, now_ns)) out.push_back(std::move(item));
  }
  return out;
}

TEST(Reassembler, AnyOrderGivesTheExactBytes) {
  std::mt19937 rng(1);
  Reassembler r;
  for (std::uint32_t id = 0; id < 30; ++id) {
    const auto frame =
        makeFrame(std::uniform_int_distribution<std::size_t>(1, 200'000)(rng), id, rng);
    std::vector<Fragment> order = frame->parts;
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t i = 0; i < order.size(); ++i) {
      const std::vector<FrameItem> ready = r.add(order[i], 0);
      ASSERT_EQ(ready.size(), i + 1 == order.size() ? 1u : 0u) << "frame " << id << " fragment " << i;
      if (ready.empty()) continue;
      const FrameItem* item = &ready[0];
      EXPECT_EQ(item->frameId, id);
      EXPECT_EQ(item->capture_ns, frame->parts[0].capture_ns);
      EXPECT_EQ(item->bytes, frame->bytes);
    }
  }
  EXPECT_EQ(r.completed(), 30u);
  EXPECT_EQ(r.droppedTotal(), 0u);
  EXPECT_EQ(r.inFlight(), 0u);
  EXPECT_EQ(r.framesSeen(), 30u);
}

TEST(Reassembler, DuplicatesAreCountedAndHarmless) {
  std::mt19937 rng(2);
  Reassembler r;
  const auto frame = makeFrame(60'000, 0, rng);
  std::vector<Fragment> order;
  for (const Fragment& f : frame->parts) {
    for (int n = std::uniform_int_distribution<int>(1, 3)(rng); n > 0; --n) order.push_back(f);
  }
  std::shuffle(order.begin(), order.end(), rng);
  const auto out = addAll(r, order);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].bytes, frame->bytes);
  // Copies before completion are duplicates, after it stale: none is lost track of.
  EXPECT_GT(r.duplicateFragments(), 0u);
  EXPECT_EQ(r.duplicateFragments() + r.staleFragments(), order.size() - frame->parts.size());
  EXPECT_EQ(r.droppedTotal(), 0u);
}

TEST(Reassembler, MissingFragmentTimesOutAfterTheTimeout) {
  std::mt19937 rng(3);
  ReassemblyParams params;
  params.timeout_ns = 100'000'000;
  Reassembler r(params);
  const auto frame = makeFrame(20'000, 0, rng);
  std::vector<Fragment> allButOne = frame->parts;
  const Fragment missing = allButOne[5];
  allButOne.erase(allButOne.begin() + 5);
  EXPECT_TRUE(addAll(r, allButOne, 1000).empty());
  r.expire(1000 + params.timeout_ns - 1);
  EXPECT_EQ(r.inFlight(), 1u) << "given up before the timeout";
  EXPECT_EQ(r.droppedTotal(), 0u);
  r.expire(1000 + params.timeout_ns + 1);
  EXPECT_EQ(r.dropped(FrameDrop::Timeout), 1u);
  EXPECT_EQ(r.inFlight(), 0u);
  // Its straggler comes too late to make a frame of it.
  EXPECT_TRUE(r.add(missing, 1000 + params.timeout_ns + 2).empty());
  EXPECT_EQ(r.staleFragments(), 1u);
  EXPECT_EQ(r.completed(), 0u);
}

TEST(Reassembler, AddingLaterExpiresOldFrames) {
  std::mt19937 rng(4);
  ReassemblyParams params;
  params.timeout_ns = 50;
  Reassembler r(params);
  const auto old = makeFrame(5000, 0, rng);
  const auto next = makeFrame(5000, 1, rng);
  r.add(old->parts[0], 0);
  EXPECT_EQ(addAll(r, next->parts, 51).size(), 1u);
  EXPECT_EQ(r.dropped(FrameDrop::Timeout), 1u);
}

TEST(Reassembler, TooManyInFlightEvictsTheOldestOfFramesShownMoreThanOnce) {
  std::mt19937 rng(5);
  ReassemblyParams params;
  params.maxInFlight = 3;
  Reassembler r(params);
  std::vector<std::unique_ptr<TestFrame>> frames;
  for (std::uint32_t id = 0; id < 5; ++id) frames.push_back(makeFrame(5000, id, rng));
  for (const auto& f : frames) {  // all begun with two fragments, none complete
    r.add(f->parts[0], 0);
    r.add(f->parts[1], 0);
  }
  EXPECT_EQ(r.inFlight(), params.maxInFlight);
  EXPECT_EQ(r.dropped(FrameDrop::Evicted), frames.size() - params.maxInFlight);
  // The evicted (oldest) frames cannot complete; the newest still can.
  for (std::size_t id = 0; id < frames.size(); ++id) {
    const std::vector<Fragment> rest(frames[id]->parts.begin() + 2, frames[id]->parts.end());
    const auto out = addAll(r, rest);
    const bool evicted = id < frames.size() - params.maxInFlight;
    ASSERT_EQ(out.size(), evicted ? 0u : 1u) << "frame " << id;
    if (!evicted) {
      EXPECT_EQ(out[0].bytes, frames[id]->bytes);
    }
  }
  EXPECT_EQ(r.completed(), params.maxInFlight);
}

// A frame of which one fragment came (what a forged claim looks like) makes
// way before one that has shown more, the one farthest ahead first, even when
// it is the newcomer; and it holds only what came, not what it claims.
TEST(Reassembler, ClaimsOfOneFragmentMakeWayForTheFrameInProgress) {
  std::mt19937 rng(15);
  ReassemblyParams params;
  params.maxInFlight = 3;
  Reassembler r(params);
  const auto inProgress = makeFrame(6 * kMaxFragmentData, 0, rng);
  r.add(inProgress->parts[0], 0);
  r.add(inProgress->parts[1], 0);
  std::vector<std::unique_ptr<TestFrame>> claims;
  for (std::uint32_t id : {5u, 6u, 7u}) claims.push_back(makeFrame(kMaxFrameBytes, id, rng));
  for (const auto& c : claims) r.add(c->parts[100], 0);
  EXPECT_EQ(r.inFlight(), 3u);
  EXPECT_EQ(r.dropped(FrameDrop::Evicted), 1u) << "claim 7, the farthest ahead, refused";
  EXPECT_LE(r.bytesInFlight(), 4 * kMaxFragmentData);
  const auto real = makeFrame(3000, 3, rng);  // a frame of the stream, behind the claims
  r.add(real->parts[0], 0);                   // claim 6 makes way
  EXPECT_EQ(r.dropped(FrameDrop::Evicted), 2u);
  const std::vector<Fragment> rest(inProgress->parts.begin() + 2, inProgress->parts.end());
  const auto out = addAll(r, rest);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].bytes, inProgress->bytes);
  EXPECT_EQ(addAll(r, {real->parts.begin() + 1, real->parts.end()}).size(), 1u);
}

TEST(Reassembler, NewerCompleteFrameEvictsOlderIncompleteOnes) {
  std::mt19937 rng(6);
  Reassembler r;
  const auto older = makeFrame(9000, 0, rng);
  const auto newer = makeFrame(9000, 1, rng);
  const std::vector<Fragment> olderButLast(older->parts.begin(), older->parts.end() - 1);
  EXPECT_TRUE(addAll(r, olderButLast).empty());
  const auto out = addAll(r, newer->parts);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].frameId, 1u);
  EXPECT_EQ(r.dropped(FrameDrop::Evicted), 1u);
  EXPECT_EQ(r.inFlight(), 0u);
  EXPECT_TRUE(r.add(older->parts.back(), 0).empty()) << "handed on out of order";
}

TEST(Reassembler, CorruptedFragmentPayloadIsBadCrc) {
  std::mt19937 rng(7);
  Reassembler r;
  const auto frame = makeFrame(30'000, 0, rng);
  for (std::size_t victim = 0; victim < frame->parts.size(); victim += 7) {
    Reassembler fresh;
    Bytes wrong(frame->parts[victim].data.begin(), frame->parts[victim].data.end());
    wrong[wrong.size() / 2] ^= 0x01;
    std::vector<Fragment> parts = frame->parts;
    parts[victim].data = wrong;
    EXPECT_TRUE(addAll(fresh, parts).empty()) << "fragment " << victim;
    EXPECT_EQ(fresh.dropped(FrameDrop::BadCrc), 1u);
    EXPECT_EQ(fresh.completed(), 0u);
  }
  // Fragments that overlap (an offset off by one) leave a hole the CRC sees.
  std::vector<Fragment> parts = frame->parts;
  parts[2].offset -= 1;
  EXPECT_TRUE(addAll(r, parts).empty());
  EXPECT_EQ(r.dropped(FrameDrop::BadCrc), 1u);
}

TEST(Reassembler, FragmentsThatDisagreeAreInconsistent) {
  std::mt19937 rng(8);
  const auto frame = makeFrame(12'000, 0, rng);
  const std::vector<void (*)(Fragment&)> edits = {
      [](Fragment& f) { f.count = static_cast<std::uint16_t>(f.count + 1); },
      [](Fragment& f) { f.totalBytes += 1; },
      [](Fragment& f) { f.frameCrc ^= 1; },
      [](Fragment& f) { f.capture_ns += 1; },
  };
  for (std::size_t e = 0; e < edits.size(); ++e) {
    Reassembler r;
    std::vector<Fragment> parts = frame->parts;
    edits[e](parts[3]);
    EXPECT_TRUE(addAll(r, parts).empty()) << "edit " << e;
    EXPECT_EQ(r.dropped(FrameDrop::Inconsistent), 1u) << "edit " << e;
    EXPECT_EQ(r.droppedTotal(), 1u) << "edit " << e;
    // What follows the disagreement belongs to a frame already given up.
    EXPECT_EQ(r.staleFragments(), parts.size() - 4) << "edit " << e;
  }
}

// Fragments partition their frame: ones that overlap so as to hold more bytes
// than the frame has are no sender's, and cannot make a frame hold count x 1308.
TEST(Reassembler, FragmentsHoldingMoreThanTheFrameAreInconsistent) {
  const Bytes data(kMaxFragmentData, 0x33);
  Fragment f;
  f.frameId = 0;
  f.count = 3;
  f.totalBytes = static_cast<std::uint32_t>(kMaxFragmentData);
  f.frameCrc = crc32(data);
  f.offset = 0;
  f.data = data;
  Reassembler r;
  EXPECT_TRUE(r.add(f, 0).empty());
  f.index = 1;  // the same bytes again, under another index
  EXPECT_TRUE(r.add(f, 0).empty());
  EXPECT_EQ(r.dropped(FrameDrop::Inconsistent), 1u);
  EXPECT_EQ(r.bytesInFlight(), 0u);
  f.index = 2;
  EXPECT_TRUE(r.add(f, 0).empty()) << "a frame of one fragment's bytes in three";
  EXPECT_EQ(r.completed(), 0u);
}

TEST(Reassembler, FragmentsOfFramesAlreadyHandedOnAreStale) {
  std::mt19937 rng(9);
  Reassembler r;
  const auto earlier = makeFrame(4000, 3, rng);
  const auto frame = makeFrame(8000, 5, rng);
  ASSERT_EQ(addAll(r, frame->parts).size(), 1u);
  EXPECT_TRUE(addAll(r, frame->parts).empty());
  EXPECT_EQ(r.staleFragments(), frame->parts.size());
  // An older frame never seen can no longer be handed on in order either.
  EXPECT_TRUE(addAll(r, earlier->parts).empty());
  EXPECT_EQ(r.staleFragments(), frame->parts.size() + earlier->parts.size());
  EXPECT_EQ(r.completed(), 1u);
  EXPECT_EQ(r.framesSeen(), 6u);
}

TEST(Reassembler, FlushDropsWhatIsInFlightAsTimeout) {
  std::mt19937 rng(10);
  Reassembler r;
  const auto a = makeFrame(4000, 0, rng);
  const auto b = makeFrame(4000, 1, rng);
  r.add(a->parts[0], 0);
  r.add(b->parts[0], 0);
  r.flush();
  EXPECT_EQ(r.dropped(FrameDrop::Timeout), 2u);
  EXPECT_EQ(r.inFlight(), 0u);
}

// Items numbered so order can be checked: frames by id, gyro by its one reading's time.
StreamItem frameItem(std::uint32_t id) {
  return FrameItem{id, 0, {}, {}};
}
StreamItem gyroItem(std::int64_t id) {
  return GyroItem{{GyroReading{id, {}}}, 0};
}

std::int64_t idOf(const StreamItem& item) {
  if (const auto* f = std::get_if<FrameItem>(&item)) return f->frameId;
  return -std::get<GyroItem>(item).readings.at(0).t_ns - 1;  // gyro ids negative
}

bool isFrame(const StreamItem& item) {
  return std::holds_alternative<FrameItem>(item);
}

std::vector<std::int64_t> popAll(HandoffQueue& q) {
  std::vector<std::int64_t> out;
  while (auto item = q.pop(std::chrono::milliseconds(0))) out.push_back(idOf(*item));
  return out;
}

// A random mix of frames and gyro, ids rising.
std::vector<StreamItem> randomItems(std::size_t n, std::mt19937& rng) {
  std::vector<StreamItem> items;
  std::bernoulli_distribution frame(0.4);
  for (std::size_t i = 0; i < n; ++i) {
    items.push_back(frame(rng) ? frameItem(static_cast<std::uint32_t>(i))
                               : gyroItem(static_cast<std::int64_t>(i)));
  }
  return items;
}

TEST(HandoffQueue, NewestWinsDropsTheOldestFramesAndKeepsGyroInOrder) {
  std::mt19937 rng(11);
  const std::size_t capacity = 4;
  HandoffQueue q(capacity, HandoffQueue::Policy::NewestWins);
  const auto items = randomItems(200, rng);
  for (const auto& item : items) EXPECT_TRUE(q.push(item));
  const std::size_t frames =
      static_cast<std::size_t>(std::count_if(items.begin(), items.end(), isFrame));
  std::vector<std::int64_t> want;
  std::size_t framesSkipped = 0;
  for (const auto& item : items) {
    if (isFrame(item) && framesSkipped < frames - capacity) {
      ++framesSkipped;
      continue;
    }
    want.push_back(idOf(item));
  }
  EXPECT_EQ(popAll(q), want);
  EXPECT_EQ(q.droppedFrames(), frames - capacity);
  EXPECT_EQ(q.droppedOther(), 0u);
}

TEST(HandoffQueue, NewestWinsWithAConsumerDeliversASubsequenceEndingInTheNewest) {
  std::mt19937 rng(12);
  const std::size_t capacity = 3;
  HandoffQueue q(capacity, HandoffQueue::Policy::NewestWins);
  const auto items = randomItems(5000, rng);
  std::vector<std::int64_t> got;
  std::bernoulli_distribution popNow(0.3);
  for (const auto& item : items) {
    q.push(item);
    if (popNow(rng)) got.push_back(idOf(*q.pop(std::chrono::milliseconds(0))));
  }
  const auto rest = popAll(q);
  got.insert(got.end(), rest.begin(), rest.end());
  std::vector<std::int64_t> all;
  for (const auto& item : items) all.push_back(idOf(item));
  // Delivered in the order pushed (an item's position is its id, gyro ids negated).
  const auto position = [](std::int64_t id) { return id < 0 ? -id - 1 : id; };
  for (std::size_t i = 1; i < got.size(); ++i) {
    ASSERT_LT(position(got[i - 1]), position(got[i])) << "out of order at " << i;
  }
  const auto gyroIn = std::count_if(all.begin(), all.end(), [](std::int64_t id) { return id < 0; });
  const auto gyroOut =
      std::count_if(got.begin(), got.end(), [](std::int64_t id) { return id < 0; });
  EXPECT_EQ(gyroOut, gyroIn);
  EXPECT_EQ(all.size() - got.size(), q.droppedFrames());
  // The newest frames always win.
  std::vector<std::int64_t> newest;
  for (auto it = all.rbegin(); it != all.rend() && newest.size() < capacity; ++it) {
    if (*it >= 0) newest.push_back(*it);
  }
  for (std::int64_t id : newest) EXPECT_NE(std::find(got.begin(), got.end(), id), got.end()) << id;
}

TEST(HandoffQueue, GyroBeyondItsCapacityDropsTheOldestGyro) {
  HandoffQueue q(2, HandoffQueue::Policy::NewestWins, 3);
  for (std::int64_t i = 0; i < 5; ++i) q.push(gyroItem(i));
  q.push(frameItem(100));
  EXPECT_EQ(q.droppedOther(), 2u);
  EXPECT_EQ(q.droppedFrames(), 0u);
  EXPECT_EQ(popAll(q), (std::vector<std::int64_t>{-3, -4, -5, 100}));
}

TEST(HandoffQueue, BlockLosesNothingAndKeepsOrderOverTenThousandItems) {
  std::mt19937 rng(13);
  const std::size_t frameCapacity = 4, otherCapacity = 4;
  HandoffQueue q(frameCapacity, HandoffQueue::Policy::Block, otherCapacity);
  const auto items = randomItems(10'000, rng);
  std::thread producer([&] {
    for (const auto& item : items) EXPECT_TRUE(q.push(item));
    q.push(EndItem{"done"});
  });
  std::vector<std::int64_t> got;
  std::size_t largest = 0;
  for (;;) {
    largest = std::max(largest, q.size());
    auto item = q.pop(std::chrono::seconds(60));
    ASSERT_TRUE(item) << "the producer stalled";
    if (std::holds_alternative<EndItem>(*item)) break;
    got.push_back(idOf(*item));
    if (got.size() % 97 == 0) std::this_thread::yield();  // let the producer run ahead and wait
  }
  producer.join();
  std::vector<std::int64_t> want;
  for (const auto& item : items) want.push_back(idOf(item));
  EXPECT_EQ(got, want);
  EXPECT_EQ(q.droppedFrames(), 0u);
  EXPECT_EQ(q.droppedOther(), 0u);
  EXPECT_LE(largest, frameCapacity + otherCapacity + 1);  // + the end item
}

TEST(HandoffQueue, BlockedProducerReturnsOnlyAfterAPop) {
  HandoffQueue q(2, HandoffQueue::Policy::Block);
  q.push(frameItem(0));
  q.push(frameItem(1));
  std::atomic<bool> popped{false};
  std::atomic<bool> sawPop{false};
  std::thread producer([&] {
    EXPECT_TRUE(q.push(frameItem(2)));
    sawPop = popped.load();
  });
  // Give a queue that does not wait the chance to return early and be caught.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  popped = true;
  EXPECT_EQ(idOf(*q.pop(std::chrono::seconds(1))), 0);
  producer.join();
  EXPECT_TRUE(sawPop) << "push into a full Block queue returned before anything was taken";
  EXPECT_EQ(popAll(q), (std::vector<std::int64_t>{1, 2}));
}

TEST(HandoffQueue, CloseWakesWaitersAndKeepsWhatIsQueued) {
  HandoffQueue full(1, HandoffQueue::Policy::Block);
  full.push(frameItem(7));
  std::atomic<bool> pushed{true};
  std::thread producer([&] { pushed = full.push(frameItem(8)); });
  HandoffQueue empty(1, HandoffQueue::Policy::Block);
  std::atomic<bool> gotItem{true};
  std::thread consumer([&] { gotItem = empty.pop(std::chrono::hours(1)).has_value(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  full.close();
  empty.close();
  producer.join();  // a hang here is the failure: close did not wake them
  consumer.join();
  EXPECT_FALSE(pushed) << "push into a closed queue should refuse";
  EXPECT_FALSE(gotItem);
  EXPECT_TRUE(full.closed());
  EXPECT_EQ(popAll(full), (std::vector<std::int64_t>{7}));
  EXPECT_FALSE(full.push(frameItem(9)));
}

}  // namespace
}  // namespace microsnap::net
