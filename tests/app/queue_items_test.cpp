// QueueItems: a live stream's HandoffQueue read as an ItemSource ("nothing
// yet" is not the end; the bye or a closed queue is).
#include <gtest/gtest.h>

#include "app/stream/queue_items.h"
#include "test_streams.h"

namespace microsnap::app {
namespace {

TEST(QueueItems, NothingYetIsNotTheEndAndTheByeIs) {
  net::HandoffQueue queue(4, net::HandoffQueue::Policy::Block);
  QueueItems items(queue, "live test", [] { return std::vector<std::string>{"sender x"}; },
                   std::chrono::milliseconds(0));
  EXPECT_FALSE(items.next());
  EXPECT_TRUE(items.waiting()) << "an empty queue is a stream still to come";
  EXPECT_FALSE(items.canRewind());
  EXPECT_EQ(items.frames(), 0u);
  EXPECT_EQ(items.status(), std::vector<std::string>{"sender x"});
  queue.push(net::HelloItem{test::cameraHello("q", 160, 120, 200, 550, 20, 2'000'000'000), "s"});
  queue.push(net::FrameItem{0, 2'500'000'000, {1, 2, 3}, "s"});
  queue.push(net::EndItem{"bye"});
  ASSERT_TRUE(items.next());
  ASSERT_TRUE(items.next());
  EXPECT_EQ(items.position(), 1u);
  EXPECT_DOUBLE_EQ(items.secondsOf(2'500'000'000), 0.5) << "after the hello's origin";
  const auto end = items.next();
  ASSERT_TRUE(end && std::holds_alternative<net::EndItem>(*end));
  EXPECT_FALSE(items.next());
  EXPECT_FALSE(items.waiting()) << "after the bye the stream is over";
}

TEST(QueueItems, AClosedQueueEndsAfterWhatItStillHolds) {
  net::HandoffQueue queue(4, net::HandoffQueue::Policy::Block);
  QueueItems items(queue, "live test", {}, std::chrono::milliseconds(0));
  queue.push(net::FrameItem{0, 1, {1}, "s"});
  queue.close();
  ASSERT_TRUE(items.next()) << "pushed before the close";
  EXPECT_TRUE(items.waiting());
  EXPECT_FALSE(items.next());
  EXPECT_FALSE(items.waiting());
}

}  // namespace
}  // namespace microsnap::app
