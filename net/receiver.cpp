#include "net/receiver.h"

#include <sys/socket.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/ip/v6_only.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>

#include "net/arrival_clock.h"
#include "net/clocks.h"
#include "net/receiver_core.h"

namespace microsnap::net {

namespace asio = boost::asio;
using asio::ip::udp;

namespace {

// Datagrams taken per wake-up before the timer gets its turn (a flood must not starve it).
constexpr int kDatagramsPerWake = 256;

double threadCpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Opens and binds `socket` to `address` (dual-stack when it is IPv6's "::").
void bindTo(udp::socket& socket, const asio::ip::address& address, std::uint16_t port,
            boost::system::error_code& ec) {
  const udp::endpoint endpoint(address, port);
  socket.open(endpoint.protocol(), ec);
  if (!ec && address.is_v6() && address.is_unspecified()) {
    socket.set_option(asio::ip::v6_only(false), ec);
  }
  if (!ec) socket.bind(endpoint, ec);
  if (ec && socket.is_open()) {
    boost::system::error_code ignored;
    socket.close(ignored);
  }
}

// A peer as an endpoint of `socket`'s family (an IPv4 peer of a dual-stack
// socket as its IPv4-mapped IPv6 address).
udp::endpoint endpointOf(const PeerAddress& p, const udp::socket& socket) {
  boost::system::error_code ec;
  const bool v6 = socket.local_endpoint(ec).address().is_v6();
  if (!v6 && p.isV4()) {
    return {asio::ip::address_v4({p.ip[12], p.ip[13], p.ip[14], p.ip[15]}), p.port};
  }
  return {asio::ip::address_v6(p.ip, p.scope), p.port};
}

}  // namespace

struct Receiver::Impl {
  Impl(ReceiverConfig c, HandoffQueue& q, HandoffQueue* copyTo)
      : config(std::move(c)), queue(q), copy(copyTo), socket(io), timer(io), nackTimer(io) {}

  ReceiverConfig config;
  HandoffQueue& queue;
  HandoffQueue* copy;
  std::atomic<int> linesWaiting{0};
  asio::io_context io;
  udp::socket socket;
  asio::steady_timer timer;
  asio::steady_timer nackTimer;  // armed for the core's next due Nack
  // After io, so destroyed before it: the server's acceptor and timer need
  // io's services; handlers still queued hold its state, which io's shutdown
  // then releases.
  std::unique_ptr<WebServer> web;
  std::thread thread;
  std::array<std::uint8_t, 65536> buffer{};  // larger than any datagram: oversize is seen
  std::optional<ReceiverCore> core;          // touched by the receiver thread only
  ArrivalClock arrivals;
  std::uint16_t boundPort = 0;
  std::string bound;

  mutable std::mutex statsMutex;
  ReceiverStats stats;
  std::optional<std::int64_t> lastAccepted_ns;

  // Hands an item on; the time spent waiting for a full queue is told to the
  // arrival clock, so that it does not count against datagrams waiting meanwhile.
  void push(StreamItem item) {
    const std::int64_t before = steadyNow_ns();
    if (copy) copy->push(item);
    queue.push(std::move(item));
    arrivals.blocked(steadyNow_ns() - before);
  }

  // Takes one datagram waiting in the socket; false when none is.
  bool receiveOne() {
    sockaddr_storage from{};
    iovec iov{buffer.data(), buffer.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(socket.native_handle(), &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) return true;
      if (errno == EAGAIN || errno == EWOULDBLOCK) arrivals.socketEmpty();
      return false;
    }
    std::optional<std::int64_t> kernel;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        kernel = std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
      }
    }
    const auto peer = peerOf(reinterpret_cast<const sockaddr*>(&from));
    if (peer) {
      core->onDatagram(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                       *peer, arrivals.arrival(steadyNow_ns(), wallNow_ns(), kernel));
    }
    return true;
  }

  // A datagram from a page, as one from the socket: its arrival now, its
  // answers due (the socket's wake-ups send them too).
  void onPageDatagram(std::span<const std::uint8_t> datagram, const PeerAddress& from) {
    core->onDatagram(datagram, from, arrivals.readNow(steadyNow_ns(), wallNow_ns()));
    answer();
  }

  // Where the followed session's datagrams come from.
  [[nodiscard]] std::optional<PeerAddress> senderAddress() const { return core->senderAddress(); }

  void receive() {
    socket.async_wait(udp::socket::wait_read, [this](const boost::system::error_code& ec) {
      if (ec == asio::error::operation_aborted || !socket.is_open()) return;
      for (int i = 0; i < kDatagramsPerWake && receiveOne(); ++i) {
      }
      answer();
      receive();
    });
  }

  // Sends the Nacks due now and arms the timer for the next.  Only with the
  // socket empty: a fragment still waiting there is not missing (a receiver
  // that fell behind would otherwise ask for what it has not yet read); the
  // wake-up for those datagrams comes back here.
  void answer() {
    boost::system::error_code ec;
    if (socket.available(ec) > 0) return;
    core->poll(steadyNow_ns());
    const auto next = core->nextPoll_ns();
    if (!next) return;
    nackTimer.expires_after(std::chrono::nanoseconds(std::max<std::int64_t>(0, *next - steadyNow_ns())));
    nackTimer.async_wait([this](const boost::system::error_code& ec) {
      if (ec || !socket.is_open()) return;
      answer();
    });
  }

  void sendAnswer(const std::vector<std::uint8_t>& datagram, const PeerAddress& to) {
    if (web && web->answer(datagram, to)) return;
    boost::system::error_code ec;  // an answer lost is a Nack lost: the deadline covers it
    socket.send_to(asio::buffer(datagram), endpointOf(to, socket), 0, ec);
  }

  void tick() {
    timer.expires_after(std::chrono::milliseconds(20));
    timer.async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      // Datagrams still waiting may complete frames in time: they go first
      // (the next wake-up), and expiry waits for an empty socket.
      boost::system::error_code ignored;
      if (socket.available(ignored) == 0) core->expire(steadyNow_ns());
      publish();
      tick();
    });
  }

  // Copies the core's counts into the statistics other threads read: on every
  // tick (20 ms) and at the stop, not per wake-up (a copy and a system call).
  void publish() {
    ReceiverStats s = core->stats();
    s.framesQueueDropped = queue.droppedFrames();
    if (web) {
      s.web = web->stats();
      const auto sender = senderAddress();
      s.senderIsPage = sender && web->isPage(*sender);
    }
    s.threadCpu_s = threadCpu_s();
    std::lock_guard lock(statsMutex);
    s.socketBufferBytes = stats.socketBufferBytes;
    stats = std::move(s);
    lastAccepted_ns = core->lastAccepted_ns();
  }

  void bindSocket() {
    boost::system::error_code ec;
    if (config.bindAddress.empty()) {
      bindTo(socket, asio::ip::address_v6::any(), config.port, ec);
      if (ec) bindTo(socket, asio::ip::address_v4::any(), config.port, ec);  // no IPv6 here
    } else {
      const auto address = asio::ip::make_address(config.bindAddress, ec);
      if (ec) throw std::runtime_error("--bind: '" + config.bindAddress + "' is not an IP address");
      bindTo(socket, address, config.port, ec);
    }
    if (ec) {
      throw std::runtime_error("cannot listen on " +
                               (config.bindAddress.empty() ? "[::]" : config.bindAddress) + ":" +
                               std::to_string(config.port) + ": " + ec.message());
    }
    const int on = 1;
    setsockopt(socket.native_handle(), SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
    // A frame arrives as a burst of ~80 datagrams: the socket buffer must hold
    // a few frames while this thread is not scheduled.  The kernel caps
    // SO_RCVBUF at net.core.rmem_max; SO_RCVBUFFORCE passes the cap when we are
    // allowed to (root), else the capped size stands.  Neither is an error.
    const int want = config.socketBufferBytes;
    if (setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0) {
      socket.set_option(asio::socket_base::receive_buffer_size(want), ec);
    }
    asio::socket_base::receive_buffer_size granted;
    socket.get_option(granted, ec);
    stats.socketBufferBytes = granted.value();
    boundPort = socket.local_endpoint().port();
    const auto local = socket.local_endpoint();
    if (const auto address = peerOf(local.data())) bound = address->endpointText();
  }
};

Receiver::Receiver(ReceiverConfig config, HandoffQueue& out, HandoffQueue* copy)
    : impl_(std::make_unique<Impl>(std::move(config), out, copy)) {}

Receiver::~Receiver() {
  stop();
}

void Receiver::start() {
  Impl& m = *impl_;
  ReceiverCoreConfig core;
  if (!m.config.acceptFrom.empty()) {
    core.acceptFrom = parseIpAddress(m.config.acceptFrom);
    if (!core.acceptFrom) {
      throw std::runtime_error("--accept-from: '" + m.config.acceptFrom + "' is not an IP address");
    }
  }
  core.key = m.config.key;
  core.reassembly = m.config.reassembly;
  m.bindSocket();
  core.answers = m.config.answers;
  core.allowUnbound = m.config.allowUnbound;
  m.core.emplace(
      std::move(core), [&m](StreamItem item) { m.push(std::move(item)); },
      [&m](std::vector<std::uint8_t> d, const PeerAddress& to) { m.sendAnswer(d, to); });
  if (m.config.web) {
    m.web = std::make_unique<WebServer>(
        m.io, *m.config.web, [&m](std::span<const std::uint8_t> d, const PeerAddress& from) {
          m.onPageDatagram(d, from);
        });
    m.web->start();
  }
  m.receive();
  m.tick();
  m.thread = std::thread([&m] { m.io.run(); });
}

void Receiver::stop() {
  Impl& m = *impl_;
  if (!m.thread.joinable()) return;
  asio::post(m.io, [&m] {
    boost::system::error_code ignored;
    m.socket.close(ignored);
    if (m.web) m.web->stop();
    m.timer.cancel();
    m.nackTimer.cancel();
    m.core->stop();
    m.publish();
    // A tick (or a wake-up) that completed before the timer was cancelled (or
    // the socket closed) still runs and re-arms itself, which would keep
    // run() going, and this join waiting, for ever.
    m.io.stop();
  });
  m.thread.join();
}

std::uint16_t Receiver::port() const {
  return impl_->boundPort;
}

std::string Receiver::boundEndpoint() const {
  return impl_->bound;
}

ReceiverStats Receiver::stats() const {
  std::lock_guard lock(impl_->statsMutex);
  return impl_->stats;
}

const WebServer* Receiver::web() const {
  return impl_->web.get();
}

void Receiver::toPages(std::string line) {
  Impl& m = *impl_;
  if (!m.web || !m.thread.joinable()) return;
  if (m.linesWaiting.fetch_add(1) >= static_cast<int>(kMaxWebQueuedMessages)) {
    --m.linesWaiting;
    return;
  }
  asio::post(m.io, [&m, line = std::move(line)] {
    --m.linesWaiting;
    m.web->broadcast(line);
  });
}

double Receiver::silence_s() const {
  std::lock_guard lock(impl_->statsMutex);
  if (!impl_->lastAccepted_ns) return -1;
  return static_cast<double>(steadyNow_ns() - *impl_->lastAccepted_ns) * 1e-9;
}

}  // namespace microsnap::net
