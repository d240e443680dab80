#include "app/send/gyro_feed.h"

#include <poll.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/ip/v6_only.hpp>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "net/sender.h"

namespace microsnap::app {

namespace asio = boost::asio;
using asio::ip::udp;

std::vector<net::GyroReading> GyroStamper::stamp(
    std::int64_t arrival_ns, const std::vector<std::array<double, 3>>& rates_rad_s) {
  std::vector<net::GyroReading> out;
  const auto k = static_cast<std::int64_t>(rates_rad_s.size());
  if (k == 0) return out;
  double step_ns = period_ns_;
  if (lastArrival_ns_) {
    step_ns = std::min(step_ns,
                       static_cast<double>(arrival_ns - *lastArrival_ns_) / static_cast<double>(k));
  }
  lastArrival_ns_ = arrival_ns;
  for (std::int64_t i = 0; i < k; ++i) {
    const std::int64_t t_ns =
        arrival_ns - std::llround(static_cast<double>(k - 1 - i) * std::max(0.0, step_ns));
    if (lastKept_ns_ && t_ns - *lastKept_ns_ < kMinGap_ns) {
      ++flooded_;
      continue;
    }
    lastKept_ns_ = t_ns;
    out.push_back({t_ns, rates_rad_s[static_cast<std::size_t>(i)]});
  }
  return out;
}

GyroFeed::GyroFeed(std::string what, std::string refusedUnit, double rate_hz, const AxisMap& axes)
    : what_(std::move(what)),
      refusedUnit_(std::move(refusedUnit)),
      axes_(axes),
      stamper_(rate_hz) {}

void GyroFeed::arrived(std::int64_t arrival_ns,
                       const std::vector<std::array<double, 3>>& device_rad_s, int refused,
                       const std::string& why) {
  std::vector<std::array<double, 3>> camera;
  camera.reserve(device_rad_s.size());
  for (const auto& d : device_rad_s) camera.push_back(axes_.toCamera(d));
  const std::lock_guard lock(mutex_);
  for (const net::GyroReading& r : stamper_.stamp(arrival_ns, camera)) {
    if (held_.size() >= kMaxHeld) {
      held_.pop_front();
      ++counts_.unclaimed;
    }
    held_.push_back(r);
    ++counts_.readings;
  }
  counts_.flooded = stamper_.flooded();
  counts_.refused += refused;
  if (refused > 0) counts_.lastWhy = why;
}

std::vector<net::GyroReading> GyroFeed::take(std::int64_t upTo_ns) {
  const std::lock_guard lock(mutex_);
  const auto end = std::find_if(held_.begin(), held_.end(),
                                [&](const net::GyroReading& r) { return r.t_ns > upTo_ns; });
  std::vector<net::GyroReading> out(held_.begin(), end);
  held_.erase(held_.begin(), end);
  return out;
}

GyroFeedCounts GyroFeed::counts() const {
  const std::lock_guard lock(mutex_);
  return counts_;
}

std::string GyroFeed::summary() const {
  const GyroFeedCounts c = counts();
  std::string s = what_ + ": " + std::to_string(c.readings) + " readings, " +
                  std::to_string(c.refused) + " " + refusedUnit_ + " refused";
  if (c.refused > 0) s += " (last: " + c.lastWhy + ")";
  if (c.flooded > 0) s += ", " + std::to_string(c.flooded) + " dropped (faster than 2 kHz)";
  if (c.unclaimed > 0) {
    s += ", " + std::to_string(c.unclaimed) + " dropped (no frame came to take them)";
  }
  return s;
}

struct UdpGyroFeed::Impl {
  asio::io_context io;
  udp::socket socket{io};
  std::jthread reader;  // last: it uses the socket
};

namespace {

void bindTo(udp::socket& socket, const asio::ip::address& address, std::uint16_t port,
            boost::system::error_code& ec) {
  const udp::endpoint endpoint(address, port);
  socket.open(endpoint.protocol(), ec);
  if (!ec && address.is_v6() && address.is_unspecified()) {
    socket.set_option(asio::ip::v6_only(false), ec);  // IPv4 senders too
  }
  if (!ec) socket.bind(endpoint, ec);
  if (ec && socket.is_open()) {
    boost::system::error_code ignored;
    socket.close(ignored);
  }
}

}  // namespace

UdpGyroFeed::UdpGyroFeed(const GyroUdpConfig& c, double rate_hz, const AxisMap& axes)
    : GyroFeed("gyro over UDP", "lines", rate_hz, axes), impl_(std::make_unique<Impl>()) {
  boost::system::error_code ec;
  if (c.bind.empty()) {
    bindTo(impl_->socket, asio::ip::address_v6::any(), c.port, ec);
    if (ec) bindTo(impl_->socket, asio::ip::address_v4::any(), c.port, ec);  // no IPv6 here
  } else {
    const auto address = asio::ip::make_address(c.bind, ec);
    if (ec) throw std::runtime_error("--gyro-bind: '" + c.bind + "' is not an IP address");
    bindTo(impl_->socket, address, c.port, ec);
  }
  if (ec) {
    throw std::runtime_error("cannot listen for gyro on " + (c.bind.empty() ? "[::]" : c.bind) +
                             ":" + std::to_string(c.port) + ": " + ec.message());
  }
  impl_->reader = std::jthread([this, format = c.format](std::stop_token stop) {
    // One byte over the bound: a datagram that fills the buffer is too long.
    std::vector<char> buffer(kMaxGyroDatagramBytes + 1);
    udp::socket& socket = impl_->socket;
    while (!stop.stop_requested()) {
      pollfd p{socket.native_handle(), POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;  // a timeout checks the stop token
      udp::endpoint from;
      boost::system::error_code error;
      const std::size_t n = socket.receive_from(asio::buffer(buffer), from, 0, error);
      const std::int64_t arrival_ns = net::Sender::now_ns();
      if (error) continue;
      const GyroDatagram d = parseGyroDatagram(std::string_view(buffer.data(), n), format);
      arrived(arrival_ns, d.rates_rad_s, d.refused, d.lastWhy);
    }
  });
}

UdpGyroFeed::~UdpGyroFeed() {
  impl_->reader = std::jthread();  // stopped and joined while the socket is whole
}

std::uint16_t UdpGyroFeed::port() const {
  boost::system::error_code ec;
  return impl_->socket.local_endpoint(ec).port();
}

}  // namespace microsnap::app
