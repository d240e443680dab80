#include "net/link_proxy.h"

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "net/link_relay.h"
#include "net/protocol.h"
#include "net/sender.h"

namespace microsnap::net {

namespace asio = boost::asio;
using asio::ip::udp;

struct LinkProxy::Impl {
  asio::io_context io;
  udp::socket listen{io};
  mutable std::mutex mutex;
  std::optional<udp::endpoint> client;  // where the stream comes from: the answers go there
  std::uint64_t senders = 0;
  std::optional<Sender> onward;         // its socket goes to the receiver and hears its answers
  std::optional<LinkRelay> forward, back;
  std::jthread reader;  // last: it uses everything above

  // To the stream's sender, from the listening socket (sendto on the native
  // handle: the reader thread receives on the same socket meanwhile).
  void answer(const std::vector<std::uint8_t>& d) {
    std::optional<udp::endpoint> to;
    {
      const std::lock_guard lock(mutex);
      to = client;
    }
    if (!to) return;
    ::sendto(listen.native_handle(), d.data(), d.size(), 0, to->data(),
             static_cast<socklen_t>(to->size()));
  }

  void read(const std::stop_token& stop) {
    std::vector<std::uint8_t> buffer(kMaxDatagramBytes + 1);
    while (!stop.stop_requested()) {
      pollfd p{listen.native_handle(), POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;  // a timeout checks the stop token
      udp::endpoint from;
      boost::system::error_code ec;
      const std::size_t n = listen.receive_from(asio::buffer(buffer), from, 0, ec);
      if (ec) continue;
      {
        const std::lock_guard lock(mutex);
        if (!client || *client != from) ++senders;
        client = from;
      }
      forward->send(std::vector<std::uint8_t>(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n)));
    }
  }
};

LinkProxy::LinkProxy(const LinkProxyConfig& c) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(c.listenHost, ec);
  if (ec) throw std::runtime_error("relay: cannot listen on '" + c.listenHost + "': not an address");
  m.listen.open(address.is_v6() ? udp::v6() : udp::v4(), ec);
  if (!ec) m.listen.bind(udp::endpoint(address, c.listenPort), ec);
  if (ec) {
    throw std::runtime_error("relay: cannot listen on " + c.listenHost + ":" +
                             std::to_string(c.listenPort) + ": " + ec.message());
  }
  boost::system::error_code ignored;
  m.listen.set_option(asio::socket_base::receive_buffer_size(4 << 20), ignored);
  m.onward.emplace(c.toHost, c.toPort, Key{});
  m.forward.emplace(c.forward, [&m](const std::vector<std::uint8_t>& d) { m.onward->raw(d); });
  m.back.emplace(c.back, [&m](const std::vector<std::uint8_t>& d) { m.answer(d); });
  m.onward->listenForAnswers([&m](std::span<const std::uint8_t> d) {
    m.back->send(std::vector<std::uint8_t>(d.begin(), d.end()));
  });
  m.reader = std::jthread([&m](std::stop_token stop) { m.read(stop); });
}

LinkProxy::~LinkProxy() {
  Impl& m = *impl_;
  m.reader = std::jthread();  // no more forwarding
  m.onward.reset();           // nor answers: its listener stops first
  m.back.reset();
  m.forward.reset();
}

std::uint16_t LinkProxy::port() const {
  return impl_->listen.local_endpoint().port();
}

LinkProxy::Counts LinkProxy::counts() const {
  Counts c;
  c.forward = impl_->forward->counts();
  c.back = impl_->back->counts();
  c.forwardBytes = impl_->forward->bytesDelivered();
  c.backBytes = impl_->back->bytesDelivered();
  const std::lock_guard lock(impl_->mutex);
  c.senders = impl_->senders;
  return c;
}

std::string LinkProxy::json() const {
  const Counts c = counts();
  auto side = [](const LinkModel::Counts& k, std::uint64_t bytes) {
    std::ostringstream o;
    o << "{\"datagrams\": " << k.datagrams << ", \"lost\": " << k.lost
      << ", \"loss_bursts\": " << k.bursts << ", \"duplicated\": " << k.duplicated
      << ", \"reordered\": " << k.reordered << ", \"bytes_delivered\": " << bytes << "}";
    return o.str();
  };
  return "{\"forward\": " + side(c.forward, c.forwardBytes) + ", \"back\": " +
         side(c.back, c.backBytes) + ", \"senders\": " + std::to_string(c.senders) + "}";
}

}  // namespace microsnap::net
