#include "net/address.h"

#include <arpa/inet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace microsnap::net {

namespace {

constexpr std::array<std::uint8_t, 12> kV4MappedPrefix{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xFF, 0xFF};

PeerAddress fromV4(const in_addr& a, std::uint16_t port) {
  PeerAddress p;
  std::copy(kV4MappedPrefix.begin(), kV4MappedPrefix.end(), p.ip.begin());
  std::memcpy(p.ip.data() + 12, &a, 4);
  p.port = port;
  return p;
}

PeerAddress fromV6(const in6_addr& a, std::uint32_t scope, std::uint16_t port) {
  PeerAddress p;
  std::memcpy(p.ip.data(), &a, 16);
  p.scope = p.isV4() ? 0 : scope;
  p.port = port;
  return p;
}

std::uint16_t portNumber(const std::string& text, const std::string& whole) {
  std::size_t used = 0;
  long port = 0;
  try {
    port = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || port < 1 || port > 65535 || text[0] == '+' ||
      text[0] == '-') {
    throw std::invalid_argument("'" + text + "' is not a port number 1..65535 (in '" + whole +
                                "')");
  }
  return static_cast<std::uint16_t>(port);
}

}  // namespace

HostPort parseHostPort(const std::string& text) {
  HostPort out;
  std::string port;
  if (!text.empty() && text[0] == '[') {
    const auto close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      throw std::invalid_argument("expected [IPV6]:PORT, got '" + text + "'");
    }
    out.host = text.substr(1, close - 1);
    if (!parseIpAddress(out.host) || parseIpAddress(out.host)->isV4()) {
      throw std::invalid_argument("'" + out.host + "' in brackets is not an IPv6 address");
    }
    port = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos || colon == 0) {
      throw std::invalid_argument("expected HOST:PORT, got '" + text + "'");
    }
    out.host = text.substr(0, colon);
    if (out.host.find(':') != std::string::npos) {
      throw std::invalid_argument("'" + text +
                                  "': an IPv6 address goes in brackets, as [::1]:5600");
    }
    port = text.substr(colon + 1);
  }
  out.port = portNumber(port, text);
  return out;
}

bool PeerAddress::isV4() const {
  return std::equal(kV4MappedPrefix.begin(), kV4MappedPrefix.end(), ip.begin());
}

std::string PeerAddress::addressText() const {
  char b[INET6_ADDRSTRLEN + IF_NAMESIZE + 2] = {};
  if (isV4()) {
    inet_ntop(AF_INET, ip.data() + 12, b, sizeof b);
    return b;
  }
  inet_ntop(AF_INET6, ip.data(), b, sizeof b);
  if (scope == 0) return b;
  const std::size_t used = std::strlen(b);
  std::snprintf(b + used, sizeof b - used, "%%%u", static_cast<unsigned>(scope));
  return b;
}

std::string PeerAddress::endpointText() const {
  const std::string a = addressText();
  return (isV4() ? a : "[" + a + "]") + ":" + std::to_string(port);
}

std::optional<PeerAddress> parseIpAddress(const std::string& text) {
  in_addr v4{};
  if (inet_pton(AF_INET, text.c_str(), &v4) == 1) return fromV4(v4, 0);
  const auto percent = text.find('%');
  const std::string address = text.substr(0, percent);
  in6_addr v6{};
  if (inet_pton(AF_INET6, address.c_str(), &v6) != 1) return std::nullopt;
  std::uint32_t scope = 0;
  if (percent != std::string::npos) {
    const std::string zone = text.substr(percent + 1);
    const bool numeric = !zone.empty() && zone.size() < 10 &&
                         zone.find_first_not_of("0123456789") == std::string::npos;
    scope = numeric ? static_cast<std::uint32_t>(std::stoul(zone)) : if_nametoindex(zone.c_str());
    if (scope == 0) return std::nullopt;
  }
  return fromV6(v6, scope, 0);
}

std::optional<PeerAddress> peerOf(const sockaddr* address) {
  if (address->sa_family == AF_INET) {
    sockaddr_in a{};
    std::memcpy(&a, address, sizeof a);
    return fromV4(a.sin_addr, ntohs(a.sin_port));
  }
  if (address->sa_family == AF_INET6) {
    sockaddr_in6 a{};
    std::memcpy(&a, address, sizeof a);
    return fromV6(a.sin6_addr, a.sin6_scope_id, ntohs(a.sin6_port));
  }
  return std::nullopt;
}

}  // namespace microsnap::net
