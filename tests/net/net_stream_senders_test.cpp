// The receiver's core fed loss-free: a clean stream, keys, address filter, second sender, flood.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "net/protocol.h"
#include "net/receiver_core.h"
#include "net/sender.h"
#include "net_stream_test_support.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

using stream_test_support::expectWholeStream;
using stream_test_support::Link;
using stream_test_support::makeStream;
using stream_test_support::peer;
using stream_test_support::Received;
using stream_test_support::rejected;
using stream_test_support::sendFrame;
using stream_test_support::sendStream;
using stream_test_support::stopAndDrain;
using stream_test_support::Stream;

using test::randomBytes;

// A sender whose datagrams go straight into `link`, from `from`.
void tapInto(Sender& s, Link& link, PeerAddress from = peer("127.0.0.1")) {
  s.setTap([&link, from](Bytes d) { link.deliver(d, from); });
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
