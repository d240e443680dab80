#include "net/receiver.h"

#include <sys/socket.h>
#include <time.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <numeric>
#include <sstream>

namespace microsnap::net {

namespace asio = boost::asio;
using asio::ip::udp;

namespace {

std::int64_t steadyNow_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double threadCpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string endpointText(const udp::endpoint& e) {
  std::ostringstream o;
  o << e.address().to_string() << ":" << e.port();
  return o.str();
}

}  // namespace

std::uint64_t ReceiverStats::rejectedTotal() const {
  return std::accumulate(rejected.begin(), rejected.end(), std::uint64_t{0});
}

std::uint64_t ReceiverStats::framesDroppedTotal() const {
  return std::accumulate(framesDropped.begin(), framesDropped.end(), std::uint64_t{0});
}

std::string ReceiverStats::json() const {
  std::ostringstream o;
  o.precision(6);
  auto text = [](const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (static_cast<unsigned char>(c) < 0x20) {
        out += ' ';
      } else {
        out += c;
      }
    }
    return out + "\"";
  };
  o << "{\"datagrams\": " << datagrams << ", \"bytes\": " << bytes << ", \"accepted\": " << accepted
    << ", \"rejected\": {";
  for (std::size_t i = 0; i < rejected.size(); ++i) {
    o << (i ? ", " : "") << "\"" << rejectName(static_cast<Reject>(i)) << "\": " << rejected[i];
  }
  o << "}, \"unverified\": " << unverified << ", \"foreign_address\": " << foreignAddress
    << ", \"other_session\": " << otherSession << ", \"before_hello\": " << beforeHello
    << ", \"hellos\": " << hellos << ", \"bye\": " << (bye ? "true" : "false")
    << ", \"frames_complete\": " << framesComplete << ", \"frames_dropped\": {";
  for (std::size_t i = 0; i < framesDropped.size(); ++i) {
    o << (i ? ", " : "") << "\"" << frameDropName(static_cast<FrameDrop>(i))
      << "\": " << framesDropped[i];
  }
  o << "}, \"frames_unseen\": " << framesUnseen
    << ", \"frames_queue_dropped\": " << framesQueueDropped
    << ", \"duplicate_fragments\": " << duplicateFragments
    << ", \"stale_fragments\": " << staleFragments << ", \"gyro_readings\": " << gyroReadings
    << ", \"gyro_lost\": " << gyroLost << ", \"gyro_gaps\": " << gyroGaps
    << ", \"gyro_stale\": " << gyroStale << ", \"has_gyro\": " << (hasGyro ? "true" : "false")
    << ", \"session\": " << session << ", \"sender\": " << text(sender)
    << ", \"sender_name\": " << text(senderName) << ", \"seconds\": " << seconds
    << ", \"datagrams_per_s\": " << (seconds > 0 ? static_cast<double>(datagrams) / seconds : 0.0)
    << ", \"frames_per_s\": " << (seconds > 0 ? static_cast<double>(framesComplete) / seconds : 0.0)
    << ", \"thread_cpu_s\": " << threadCpu_s << ", \"socket_buffer_bytes\": " << socketBufferBytes
    << "}";
  return o.str();
}

struct Receiver::Impl {
  Impl(ReceiverConfig c, HandoffQueue& q, HandoffQueue* copyTo)
      : config(std::move(c)),
        queue(q),
        copy(copyTo),
        socket(io),
        timer(io),
        reassembler(config.reassembly) {}

  ReceiverConfig config;
  HandoffQueue& queue;
  HandoffQueue* copy;
  asio::io_context io;
  udp::socket socket;
  asio::steady_timer timer;
  std::thread thread;
  std::array<std::uint8_t, 65536> buffer{};  // larger than any datagram: oversize is seen
  udp::endpoint from;
  std::optional<asio::ip::address> acceptFrom;

  // Touched by the receiver thread only.
  Reassembler reassembler;
  bool locked = false;  // a session's hello has arrived
  std::optional<Hello> hello;
  udp::endpoint senderEndpoint;
  std::uint32_t nextGyroIndex = 0;
  bool haveGyro = false;
  std::int64_t lastGyro_ns = 0;
  std::int64_t firstDatagram_ns = 0, lastDatagram_ns = 0;
  bool ended = false;
  std::uint16_t boundPort = 0;

  mutable std::mutex statsMutex;
  ReceiverStats stats;

  void push(StreamItem item) {
    if (copy) copy->push(item);
    queue.push(std::move(item));
  }

  void receive() {
    socket.async_receive_from(asio::buffer(buffer), from,
                              [this](const boost::system::error_code& ec, std::size_t n) {
                                if (ec == asio::error::operation_aborted) return;
                                if (!ec) onDatagram(n);
                                receive();
                              });
  }

  void tick() {
    timer.expires_after(std::chrono::milliseconds(20));
    timer.async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      reassembler.expire(steadyNow_ns());
      publish();
      tick();
    });
  }

  // Copies the reassembler's counters into the shared statistics.
  void publish() {
    std::lock_guard lock(statsMutex);
    stats.framesComplete = reassembler.completed();
    stats.duplicateFragments = reassembler.duplicateFragments();
    stats.staleFragments = reassembler.staleFragments();
    for (std::size_t i = 0; i < stats.framesDropped.size(); ++i) {
      stats.framesDropped[i] = reassembler.dropped(static_cast<FrameDrop>(i));
    }
    const std::uint64_t accounted = reassembler.completed() + reassembler.droppedTotal();
    const std::uint64_t expected =
        stats.bye ? std::max<std::uint64_t>(stats.byeFramesSent, reassembler.framesSeen())
                  : reassembler.framesSeen();
    stats.framesUnseen = expected > accounted + reassembler.inFlight()
                             ? expected - accounted - reassembler.inFlight()
                             : 0;
    stats.framesQueueDropped = queue.droppedFrames();
    stats.seconds = static_cast<double>(lastDatagram_ns - firstDatagram_ns) * 1e-9;
    stats.threadCpu_s = threadCpu_s();
  }

  void count(auto ReceiverStats::*field) {
    std::lock_guard lock(statsMutex);
    ++(stats.*field);
  }

  void onDatagram(std::size_t n) {
    const std::int64_t now = steadyNow_ns();
    if (firstDatagram_ns == 0) firstDatagram_ns = now;
    lastDatagram_ns = now;
    {
      std::lock_guard lock(statsMutex);
      ++stats.datagrams;
      stats.bytes += n;
    }
    if (acceptFrom && from.address() != *acceptFrom) return count(&ReceiverStats::foreignAddress);
    const Decoded d = decode(std::span<const std::uint8_t>(buffer.data(), n), config.key);
    if (!d.message) {
      std::lock_guard lock(statsMutex);
      ++stats.rejected[static_cast<std::size_t>(d.reject)];
      return;
    }
    if (d.unverified) count(&ReceiverStats::unverified);
    const Message& m = *d.message;
    if (const auto* h = std::get_if<Hello>(&m.payload)) return onHello(m.header, *h);
    if (!locked || m.header.session != stats.session) {
      return count(locked ? &ReceiverStats::otherSession : &ReceiverStats::beforeHello);
    }
    count(&ReceiverStats::accepted);
    std::visit(
        [&](const auto& p) {
          using T = std::decay_t<decltype(p)>;
          if constexpr (std::is_same_v<T, Fragment>) {
            if (auto frame = reassembler.add(p, now)) push(std::move(*frame));
          } else if constexpr (std::is_same_v<T, GyroBatch>) {
            onGyro(p);
          } else if constexpr (std::is_same_v<T, Bye>) {
            onBye(p);
          }
        },
        m.payload);
  }

  void onHello(const Header& header, const Hello& h) {
    if (locked && header.session != stats.session) return count(&ReceiverStats::otherSession);
    count(&ReceiverStats::accepted);
    count(&ReceiverStats::hellos);
    const bool changed = !hello || !(*hello == h);
    if (!locked) {
      locked = true;
      senderEndpoint = from;
      reassembler = Reassembler(config.reassembly);
      nextGyroIndex = 0;
      haveGyro = false;
      ended = false;
      std::lock_guard lock(statsMutex);
      stats.session = header.session;
      stats.sender = endpointText(from);
      stats.bye = false;
    }
    if (changed) {
      hello = h;
      {
        std::lock_guard lock(statsMutex);
        stats.senderName = h.name;
        stats.hasGyro = h.gyroRate_hz > 0;
      }
      push(HelloItem{h, endpointText(from)});
    }
  }

  void onGyro(const GyroBatch& g) {
    GyroItem item;
    std::uint64_t stale = 0, lost = 0;
    for (std::size_t i = 0; i < g.readings.size(); ++i) {
      const std::uint32_t index = g.firstIndex + static_cast<std::uint32_t>(i);
      const GyroReading& r = g.readings[i];
      if ((haveGyro && index < nextGyroIndex) || (haveGyro && r.t_ns <= lastGyro_ns)) {
        ++stale;  // a duplicate, or older than what was handed on
        continue;
      }
      if (index > nextGyroIndex && item.readings.empty()) {
        lost = index - nextGyroIndex;
        item.lostBefore = static_cast<std::uint32_t>(lost);
      }
      item.readings.push_back(r);
      nextGyroIndex = index + 1;
      lastGyro_ns = r.t_ns;
      haveGyro = true;
    }
    {
      std::lock_guard lock(statsMutex);
      stats.gyroStale += stale;
      stats.gyroLost += lost;
      stats.gyroGaps += lost > 0 ? 1 : 0;
      stats.gyroReadings += item.readings.size();
    }
    if (!item.readings.empty()) push(std::move(item));
  }

  void onBye(const Bye& b) {
    {
      std::lock_guard lock(statsMutex);
      stats.bye = true;
      stats.byeFramesSent = b.framesSent;
      stats.byeGyroSent = b.gyroSent;
    }
    reassembler.flush();
    publish();
    locked = false;  // the next hello may start a new session
    hello.reset();
    ended = true;
    push(EndItem{"bye"});
  }
};

Receiver::Receiver(ReceiverConfig config, HandoffQueue& out, HandoffQueue* copy)
    : impl_(std::make_unique<Impl>(std::move(config), out, copy)) {}

Receiver::~Receiver() {
  stop();
}

void Receiver::start() {
  Impl& m = *impl_;
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(m.config.bindAddress, ec);
  if (ec) throw std::runtime_error("--bind: '" + m.config.bindAddress + "' is not an IP address");
  if (!m.config.acceptFrom.empty()) {
    m.acceptFrom = asio::ip::make_address(m.config.acceptFrom, ec);
    if (ec)
      throw std::runtime_error("--accept-from: '" + m.config.acceptFrom + "' is not an IP address");
  }
  const udp::endpoint endpoint(address, m.config.port);
  m.socket.open(endpoint.protocol(), ec);
  if (!ec) m.socket.bind(endpoint, ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + m.config.bindAddress + ":" +
                             std::to_string(m.config.port) + ": " + ec.message());
  }
  // A frame arrives as a burst of ~80 datagrams: the socket buffer must hold
  // a few frames while this thread is not scheduled.  The kernel caps
  // SO_RCVBUF at net.core.rmem_max; SO_RCVBUFFORCE passes the cap when we are
  // allowed to (root), else the capped size stands.  Neither is an error.
  const int want = m.config.socketBufferBytes;
  if (setsockopt(m.socket.native_handle(), SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0) {
    boost::system::error_code ignored;
    m.socket.set_option(asio::socket_base::receive_buffer_size(want), ignored);
  }
  asio::socket_base::receive_buffer_size granted;
  boost::system::error_code ignored;
  m.socket.get_option(granted, ignored);
  m.stats.socketBufferBytes = granted.value();
  m.boundPort = m.socket.local_endpoint().port();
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
    m.timer.cancel();
    if (!m.ended) {
      m.reassembler.flush();
      m.ended = true;
      m.push(EndItem{"stopped"});
    }
    m.publish();
    // A tick (or a datagram) that completed before the timer was cancelled
    // (or the socket closed) still runs and re-arms itself, which would keep
    // run() going, and this join waiting, for ever.
    m.io.stop();
  });
  m.thread.join();
}

std::uint16_t Receiver::port() const {
  return impl_->boundPort;
}

ReceiverStats Receiver::stats() const {
  std::lock_guard lock(impl_->statsMutex);
  return impl_->stats;
}

}  // namespace microsnap::net
