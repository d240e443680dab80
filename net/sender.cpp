#include "net/sender.h"

#include <poll.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

#include "net/clocks.h"
#include "net/fec.h"
#include "net/limits.h"

namespace microsnap::net {

namespace asio = boost::asio;
using asio::ip::udp;

struct Sender::Impl {
  asio::io_context io;
  udp::socket socket{io};
  udp::endpoint target;
  Key key;
  std::uint32_t session = 0;
  std::uint32_t sequence = 0;
  std::uint32_t nextFrame = 0;
  std::uint32_t nextGyro = 0;
  SenderStats stats;
  std::function<void(std::vector<std::uint8_t>)> tap;
  std::int64_t started_ns = 0;  // real-time clock when the session began
  // Every send, and the kept frames, under one lock: answers come from
  // another thread (listenForAnswers) or the caller's.
  std::recursive_mutex mutex;
  Key plainKey;                      // the pre-shared key; `key` is bound to a receiver once acked
  std::condition_variable_any boundChanged;
  bool bound = false;
  bool heard = false;
  struct Kept {
    std::uint32_t frameId = 0;
    std::vector<std::vector<std::uint8_t>> datagrams;  // by fragment index, as sent
    std::vector<int> resends;
  };
  std::deque<Kept> kept;
  // Gyro batches sent since the last frame, sent once more in the middle of
  // the next frame's fragments while the link loses (parity on).
  std::vector<GyroBatch> gyroCopies;
  // No parity until told (setRateControl): adaptive parity needs the answers read.
  RateControl rate{RateControl::Params{RateControl::Fec::Off, 0, true}};
  std::jthread listener;  // last: it uses the socket
};

Sender::Sender(const std::string& host, std::uint16_t port, Key key, std::uint32_t session)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.key = key;
  m.plainKey = std::move(key);
  m.started_ns = wallNow_ns();
  boost::system::error_code ec;
  // An address literal (IPv4 or IPv6) is used as it is; a name is resolved,
  // to whichever family the resolver ranks first.
  const auto literal = asio::ip::make_address(host, ec);
  if (!ec) {
    m.target = udp::endpoint(literal, port);
  } else {
    udp::resolver resolver(m.io);
    const auto results = resolver.resolve(host, std::to_string(port), ec);
    if (ec || results.empty()) {
      throw std::runtime_error("cannot resolve " + host + ":" + std::to_string(port) +
                               (ec ? ": " + ec.message() : ""));
    }
    m.target = *results.begin();
  }
  m.socket.open(m.target.protocol(), ec);
  if (ec) throw std::runtime_error("cannot open a UDP socket: " + ec.message());
  boost::system::error_code ignored;
  m.socket.set_option(asio::socket_base::send_buffer_size(1 << 20), ignored);
  m.session = session != 0 ? session : [] {
    std::random_device rd;
    std::uint32_t s = 0;
    while (s == 0) s = rd();
    return s;
  }();
}

Sender::~Sender() {
  impl_->listener = std::jthread();  // stopped and joined while everything it uses is whole
}

std::int64_t Sender::now_ns() {
  return steadyNow_ns();
}

void Sender::raw(std::span<const std::uint8_t> datagram) {
  Impl& m = *impl_;
  const std::lock_guard lock(m.mutex);
  ++m.stats.datagrams;
  m.stats.bytes += datagram.size();
  if (m.tap) {
    m.tap(std::vector<std::uint8_t>(datagram.begin(), datagram.end()));
    return;
  }
  boost::system::error_code ec;
  // A full socket buffer or an ICMP "port unreachable" from an earlier send
  // is the network's loss, not the sender's failure: UDP carries on.
  m.socket.send_to(asio::buffer(datagram.data(), datagram.size()), m.target, 0, ec);
}

std::vector<std::uint8_t> Sender::send(const Payload& payload) {
  Impl& m = *impl_;
  const std::lock_guard lock(m.mutex);
  Header h;
  h.session = m.session;
  h.sequence = m.sequence++;
  h.sent_ns = now_ns();
  std::vector<std::uint8_t> datagram = encode(h, payload, m.key);
  raw(datagram);
  return datagram;
}

void Sender::hello(const Hello& h) {
  // Stamped here, so a keyed receiver can tell a fresh hello from a captured one.
  Hello stamped = h;
  stamped.wall_ns = wallNow_ns();
  stamped.sessionStartWall_ns = std::min(impl_->started_ns, stamped.wall_ns);
  send(stamped);
  ++impl_->stats.hellos;
}

std::uint32_t Sender::frame(std::span<const std::uint8_t> jpeg, std::int64_t capture_ns,
                            std::chrono::nanoseconds spread) {
  Impl& m = *impl_;
  const std::uint32_t id = m.nextFrame++;
  const std::vector<Fragment> fragments = fragment(jpeg, id, capture_ns);
  Impl::Kept* kept = nullptr;  // kept from its first fragment on: a Nack may come mid-frame
  {
    const std::lock_guard lock(m.mutex);
    m.kept.push_back({id, {}, std::vector<int>(fragments.size(), 0)});
    if (m.kept.size() > kKeptFrames) m.kept.pop_front();
    kept = &m.kept.back();  // only this thread adds or removes kept frames
  }
  double parity = 0;
  {
    const std::lock_guard lock(m.mutex);
    parity = m.rate.state().parity;
  }
  // Parity after the fragments: a receiver knows, once it has some, that every
  // fragment was sent, and rebuilds at once what its block can.
  const std::vector<ParityShard> shards =
      parity > 0 ? makeParity(fragments, parity) : std::vector<ParityShard>{};
  const std::size_t total = fragments.size() + shards.size();
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < total; ++i) {
    if (spread.count() > 0 && i > 0) {
      std::this_thread::sleep_until(start + spread * static_cast<std::int64_t>(i) /
                                                static_cast<std::int64_t>(total));
    }
    const std::lock_guard lock(m.mutex);
    // The gyro batches before this frame, again: apart from the first copies
    // (a burst seldom takes both), and before the frame can be complete (its
    // last fragment), so that its readings are there when the frame is.
    if (i == fragments.size() / 2) sendGyroCopies();
    if (i < fragments.size()) {
      kept->datagrams.push_back(send(fragments[i]));
    } else {
      send(shards[i - fragments.size()].view());
      ++m.stats.parity;
    }
  }
  const std::lock_guard lock(m.mutex);
  ++m.stats.frames;
  return id;
}

namespace {

// How many of `readings` (from the first) fit one batch: at most
// kMaxGyroPerBatch, spanning at most kMaxGyroBatchSpan_ns.
std::size_t batchLength(std::span<const GyroReading> readings) {
  std::size_t n = 1;
  while (n < std::min(kMaxGyroPerBatch, readings.size()) &&
         readings[n].t_ns - readings[0].t_ns <= kMaxGyroBatchSpan_ns) {
    ++n;
  }
  return n;
}

}  // namespace

void Sender::gyro(std::span<const GyroReading> readings) {
  Impl& m = *impl_;
  while (!readings.empty()) {
    const std::size_t n = batchLength(readings);
    GyroBatch batch;
    batch.firstIndex = m.nextGyro;
    batch.readings.assign(readings.begin(), readings.begin() + static_cast<std::ptrdiff_t>(n));
    m.nextGyro += static_cast<std::uint32_t>(n);
    send(batch);
    {
      const std::lock_guard lock(m.mutex);
      if (m.rate.state().parity > 0) m.gyroCopies.push_back(std::move(batch));
    }
    m.stats.gyroReadings += n;
    readings = readings.subspan(n);
  }
}

void Sender::sendGyroCopies() {
  Impl& m = *impl_;
  const std::lock_guard lock(m.mutex);
  for (const GyroBatch& b : m.gyroCopies) {
    send(b);
    m.stats.gyroCopies += b.readings.size();
  }
  m.gyroCopies.clear();
}

void Sender::bye() {
  Impl& m = *impl_;
  sendGyroCopies();
  // On a lossy link (parity on) three times: a lost bye leaves the receiver
  // waiting; the copies after the first end nothing (the session has ended).
  const int copies = rate().parity > 0 ? 3 : 1;
  for (int i = 0; i < copies; ++i) {
    send(Bye{static_cast<std::uint32_t>(m.stats.frames), m.nextGyro});
  }
}

void Sender::answer(std::span<const std::uint8_t> datagram) {
  Impl& m = *impl_;
  const std::lock_guard lock(m.mutex);
  // Signed with the bound key once the receiver has seen the session bound,
  // with the key alone before (and always, a hello acknowledgement).
  Decoded d = decode(datagram, m.key);
  if (!d.message && m.bound) d = decode(datagram, m.plainKey);
  if (d.message && !m.plainKey.empty() && !d.unverified) {
    if (const auto* ack = std::get_if<HelloAck>(&d.message->payload);
        ack && d.message->header.session == m.session) {
      m.key = boundKey(m.plainKey, ack->nonce, m.session);
      m.bound = true;
      m.heard = true;
      ++m.stats.acks;
      m.boundChanged.notify_all();
      return;
    }
  }
  const bool ours =
      d.message && d.message->header.session == m.session && (m.key.empty() || !d.unverified);
  if (const auto* report = ours ? std::get_if<Report>(&d.message->payload) : nullptr) {
    ++m.stats.reports;
    m.heard = true;
    // On the receiver's clock (its stamp): the reports' own intervals.
    m.rate.onReport(*report, d.message->header.sent_ns);
    return;
  }
  const Nack* nack = ours ? std::get_if<Nack>(&d.message->payload) : nullptr;
  if (!nack) {
    ++m.stats.answersRefused;
    return;
  }
  ++m.stats.nacks;
  m.heard = true;
  const auto kept = std::find_if(m.kept.begin(), m.kept.end(),
                                 [&](const Impl::Kept& k) { return k.frameId == nack->frameId; });
  if (kept == m.kept.end()) {
    ++m.stats.answersRefused;  // too old, or never sent
    return;
  }
  auto resend = [&](std::size_t i) {
    if (i >= kept->datagrams.size() || kept->resends[i] >= kMaxResends) return;
    ++kept->resends[i];
    ++m.stats.resent;
    raw(kept->datagrams[i]);  // as first sent: its sequence number is the one that was lost
  };
  if (nack->missing.empty()) {
    for (std::size_t i = 0; i < kept->datagrams.size(); ++i) resend(i);
  } else {
    for (const std::uint16_t i : nack->missing) resend(i);
  }
}

bool Sender::waitBound(std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  std::unique_lock lock(m.mutex);
  return m.boundChanged.wait_for(lock, timeout, [&] { return m.bound; });
}

void Sender::listenForAnswers(std::function<void(std::span<const std::uint8_t>)> handler) {
  Impl& m = *impl_;
  if (m.listener.joinable()) return;
  m.listener = std::jthread([this, &m, handler = std::move(handler)](std::stop_token stop) {
    std::vector<std::uint8_t> buffer(kMaxDatagramBytes + 1);
    while (!stop.stop_requested()) {
      pollfd p{m.socket.native_handle(), POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;  // a timeout checks the stop token
      udp::endpoint from;
      boost::system::error_code ec;
      const std::size_t n = m.socket.receive_from(asio::buffer(buffer), from, 0, ec);
      if (ec || from.address() != m.target.address()) continue;
      const std::span<const std::uint8_t> datagram(buffer.data(), n);
      if (handler) {
        handler(datagram);
      } else {
        answer(datagram);
      }
    }
  });
}

void Sender::setRateControl(RateControl::Params p) {
  const std::lock_guard lock(impl_->mutex);
  impl_->rate = RateControl(p);
}

bool Sender::heard() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->heard;
}

RateState Sender::rate() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->rate.state();
}

void Sender::setTap(std::function<void(std::vector<std::uint8_t>)> tap) {
  impl_->tap = std::move(tap);
}

std::uint32_t Sender::session() const {
  return impl_->session;
}
const SenderStats& Sender::stats() const {
  return impl_->stats;
}

}  // namespace microsnap::net
