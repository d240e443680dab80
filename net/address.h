// Addresses as the stream's two ends see them, IPv4 and IPv6 alike, without a
// socket: "HOST:PORT" as a user types it (IPv6 literals in brackets), and a
// peer's address normalised so that an IPv4 sender reaching a dual-stack
// socket (as ::ffff:a.b.c.d) is the IPv4 address it is.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

struct sockaddr;

namespace microsnap::net {

struct HostPort {
  std::string host;  // a name or an address, without brackets
  std::uint16_t port = 0;
};
// "host:5600", "10.0.0.7:5600", "[::1]:5600", "[fe80::1%eth0]:5600".  Throws
// std::invalid_argument saying what is wrong (a bare IPv6 address: "put it in
// brackets"; a port outside 1..65535).
HostPort parseHostPort(const std::string& text);

// An IP address and port; IPv4 is held as its IPv4-mapped IPv6 form, so the
// same sender compares equal whichever socket family it came in on.
struct PeerAddress {
  std::array<std::uint8_t, 16> ip{};
  std::uint32_t scope = 0;  // IPv6 link-local interface
  std::uint16_t port = 0;
  [[nodiscard]] bool isV4() const;
  // "127.0.0.1", "::1" (no port).
  [[nodiscard]] std::string addressText() const;
  // "127.0.0.1:5600", "[::1]:5600".
  [[nodiscard]] std::string endpointText() const;
  [[nodiscard]] bool sameAddress(const PeerAddress& o) const { return ip == o.ip; }
  bool operator==(const PeerAddress&) const = default;
};
// An IPv4 or IPv6 address in text ("::ffff:127.0.0.1" is 127.0.0.1); nullopt if it is none.
std::optional<PeerAddress> parseIpAddress(const std::string& text);
// From what recvmsg/recvfrom filled in (AF_INET or AF_INET6); nullopt for other families.
std::optional<PeerAddress> peerOf(const sockaddr* address);

}  // namespace microsnap::net
