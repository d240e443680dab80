// The sending side: what Sender puts on the wire is always what decode()
// accepts, whatever readings and frames it is given.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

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

// A UDP socket bound to ::1 on a free port (fd -1 when the host has no ::1).
struct Ipv6Listener {
  Ipv6Listener() {
    fd = socket(AF_INET6, SOCK_DGRAM, 0);
    sockaddr_in6 a{};
    a.sin6_family = AF_INET6;
    a.sin6_addr = in6addr_loopback;
    if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      if (fd >= 0) close(fd);
      fd = -1;
      return;
    }
    socklen_t length = sizeof a;
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &length);
    port = ntohs(a.sin6_port);
    timeval timeout{0, 100'000};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  }
  ~Ipv6Listener() {
    if (fd >= 0) close(fd);
  }
  int fd = -1;
  std::uint16_t port = 0;
};

TEST(NetSender, SendsToAnIpv6Literal) {
  Ipv6Listener listener;
  if (listener.fd < 0) GTEST_SKIP() << "this host has no IPv6 loopback (::1)";
  Sender sender("::1", listener.port, {});
  // Loopback may drop a datagram on a busy machine: a few tries, each a whole hello.
  Bytes got(2048);
  ssize_t n = -1;
  for (int attempt = 0; attempt < 100 && n <= 0; ++attempt) {
    sender.bye();
    n = recv(listener.fd, got.data(), got.size(), 0);
  }
  ASSERT_GT(n, 0) << "nothing arrived on [::1]:" << listener.port;
  got.resize(static_cast<std::size_t>(n));
  const Decoded d = decode(got, {});
  ASSERT_TRUE(d.message) << rejectName(d.reject);
  EXPECT_EQ(d.message->header.session, sender.session());
}

}  // namespace
}  // namespace microsnap::net
