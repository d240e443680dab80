// Addresses: HOST:PORT as typed (IPv6 in brackets), and a peer's address
// normalised so an IPv4 sender on a dual-stack socket is its IPv4 address.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>

#include <stdexcept>

#include "net/address.h"
#include "test_errors.h"

namespace microsnap::net {
namespace {

std::string problemOf(const std::string& text) {
  return test::messageOf<std::invalid_argument>([&] { parseHostPort(text); });
}

TEST(NetAddress, HostPortTakesNamesIpv4AndBracketedIpv6) {
  EXPECT_EQ(parseHostPort("127.0.0.1:5600").host, "127.0.0.1");
  EXPECT_EQ(parseHostPort("127.0.0.1:5600").port, 5600);
  EXPECT_EQ(parseHostPort("tablet.local:1").host, "tablet.local");
  EXPECT_EQ(parseHostPort("[::1]:5601").host, "::1");
  EXPECT_EQ(parseHostPort("[::1]:5601").port, 5601);
  EXPECT_EQ(parseHostPort("[fd00::2]:65535").host, "fd00::2");
}

TEST(NetAddress, HostPortMistakesAreNamed) {
  EXPECT_NE(problemOf("::1:5600").find("brackets"), std::string::npos);
  EXPECT_NE(problemOf("[::1]5600").find("[IPV6]:PORT"), std::string::npos);
  EXPECT_NE(problemOf("[::1:5600").find("[IPV6]:PORT"), std::string::npos);
  EXPECT_NE(problemOf("[127.0.0.1]:5600").find("not an IPv6 address"), std::string::npos);
  EXPECT_NE(problemOf("[tablet]:5600").find("not an IPv6 address"), std::string::npos);
  EXPECT_NE(problemOf("host:0").find("'0' is not a port"), std::string::npos);
  EXPECT_NE(problemOf("host:65536").find("'65536' is not a port"), std::string::npos);
  EXPECT_NE(problemOf("host:56x").find("'56x' is not a port"), std::string::npos);
  EXPECT_NE(problemOf("host:").find("is not a port"), std::string::npos);
  EXPECT_NE(problemOf("host").find("HOST:PORT"), std::string::npos);
  EXPECT_NE(problemOf(":5600").find("HOST:PORT"), std::string::npos);
}

TEST(NetAddress, Ipv4MappedAddressesAreTheirIpv4Address) {
  const auto mapped = parseIpAddress("::ffff:127.0.0.1");
  const auto plain = parseIpAddress("127.0.0.1");
  ASSERT_TRUE(mapped && plain);
  EXPECT_TRUE(mapped->sameAddress(*plain));
  EXPECT_TRUE(mapped->isV4());
  EXPECT_EQ(mapped->addressText(), "127.0.0.1");
  const auto v6 = parseIpAddress("::1");
  ASSERT_TRUE(v6);
  EXPECT_FALSE(v6->isV4());
  EXPECT_FALSE(v6->sameAddress(*plain));
  EXPECT_EQ(v6->addressText(), "::1");
  EXPECT_FALSE(parseIpAddress("not-an-address"));
  EXPECT_FALSE(parseIpAddress("1.2.3"));
  EXPECT_FALSE(parseIpAddress(""));
}

TEST(NetAddress, PeersFromEitherSocketFamilyCompareAndPrint) {
  sockaddr_in6 six{};
  six.sin6_family = AF_INET6;
  six.sin6_port = htons(4000);
  inet_pton(AF_INET6, "::ffff:10.0.0.7", &six.sin6_addr);
  sockaddr_in four{};
  four.sin_family = AF_INET;
  four.sin_port = htons(4000);
  inet_pton(AF_INET, "10.0.0.7", &four.sin_addr);
  const auto a = peerOf(reinterpret_cast<const sockaddr*>(&six));
  const auto b = peerOf(reinterpret_cast<const sockaddr*>(&four));
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
  EXPECT_EQ(a->endpointText(), "10.0.0.7:4000");
  inet_pton(AF_INET6, "fd00::2", &six.sin6_addr);
  EXPECT_EQ(peerOf(reinterpret_cast<const sockaddr*>(&six))->endpointText(), "[fd00::2]:4000");
}

}  // namespace
}  // namespace microsnap::net
