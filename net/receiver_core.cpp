#include "net/receiver_core.h"

#include <algorithm>

namespace microsnap::net {

ReceiverCore::ReceiverCore(ReceiverCoreConfig config, Sink sink)
    : config_(std::move(config)), sink_(std::move(sink)), reassembler_(config_.reassembly) {}

ReceiverStats ReceiverCore::stats() const {
  ReceiverStats s = stats_;
  s.framesComplete = reassembler_.completed();
  s.duplicateFragments = reassembler_.duplicateFragments();
  s.staleFragments = reassembler_.staleFragments();
  for (std::size_t i = 0; i < s.framesDropped.size(); ++i) {
    s.framesDropped[i] = reassembler_.dropped(static_cast<FrameDrop>(i));
  }
  const std::uint64_t accounted =
      reassembler_.completed() + reassembler_.droppedTotal() + reassembler_.inFlight();
  const std::uint64_t expected =
      s.bye ? std::max<std::uint64_t>(s.byeFramesSent, reassembler_.framesSeen())
            : reassembler_.framesSeen();
  s.framesUnseen = expected > accounted ? expected - accounted : 0;
  if (firstDatagram_ns_) {
    s.seconds = static_cast<double>(*lastDatagram_ns_ - *firstDatagram_ns_) * 1e-9;
  }
  return s;
}

std::optional<std::int64_t> ReceiverCore::lastAccepted_ns() const {
  return lastAccepted_ns_;
}

void ReceiverCore::refuse(const Decoded& d, const PeerAddress& from) {
  ++stats_.rejected[static_cast<std::size_t>(d.reject)];
  if (d.reject == Reject::Malformed) stats_.lastMalformed = from.endpointText() + ": " + d.detail;
}

void ReceiverCore::onDatagram(std::span<const std::uint8_t> datagram, const PeerAddress& from,
                              const Arrival& at) {
  if (!firstDatagram_ns_) firstDatagram_ns_ = at.mono_ns;
  lastDatagram_ns_ = at.mono_ns;
  ++stats_.datagrams;
  stats_.bytes += datagram.size();
  if (config_.acceptFrom && !from.sameAddress(*config_.acceptFrom)) {
    ++stats_.foreignAddress;
    return;
  }
  const Decoded d = decode(datagram, config_.key);
  if (!d.message) return refuse(d, from);
  if (d.unverified) ++stats_.unverified;
  const Message& m = *d.message;
  if (const auto* h = std::get_if<Hello>(&m.payload)) {
    onHello(m.header, *h, from);
    if (locked_ && m.header.session == stats_.session) lastAccepted_ns_ = at.mono_ns;
    return;
  }
  if (!locked_ || m.header.session != stats_.session) {
    ++(locked_ ? stats_.otherSession : stats_.beforeHello);
    return;
  }
  ++stats_.accepted;
  lastAccepted_ns_ = at.mono_ns;
  if (const auto* f = std::get_if<Fragment>(&m.payload)) {
    onFragment(*f, at);
  } else if (const auto* g = std::get_if<GyroBatch>(&m.payload)) {
    onGyro(*g);
  } else if (const auto* b = std::get_if<Bye>(&m.payload)) {
    onBye(*b);
  }
}

void ReceiverCore::onFragment(const Fragment& f, const Arrival& at) {
  if (auto frame = reassembler_.add(f, at.mono_ns)) sink_(std::move(*frame));
}

void ReceiverCore::onHello(const Header& header, const Hello& h, const PeerAddress& from) {
  if (locked_ && header.session != stats_.session) {
    ++stats_.otherSession;
    return;
  }
  ++stats_.accepted;
  ++stats_.hellos;
  const bool changed = !hello_ || !(*hello_ == h);
  if (!locked_) {
    locked_ = true;
    reassembler_ = Reassembler(config_.reassembly);
    nextGyroIndex_ = 0;
    haveGyro_ = false;
    ended_ = false;
    stats_.session = header.session;
    stats_.sender = from.endpointText();
    stats_.bye = false;
  }
  if (changed) {
    hello_ = h;
    stats_.senderName = h.name;
    stats_.hasGyro = h.gyroRate_hz > 0;
    sink_(HelloItem{h, from.endpointText()});
  }
}

void ReceiverCore::onGyro(const GyroBatch& g) {
  GyroItem item;
  std::uint64_t stale = 0, lost = 0;
  for (std::size_t i = 0; i < g.readings.size(); ++i) {
    const std::uint32_t index = g.firstIndex + static_cast<std::uint32_t>(i);
    const GyroReading& r = g.readings[i];
    if ((haveGyro_ && index < nextGyroIndex_) || (haveGyro_ && r.t_ns <= lastGyro_ns_)) {
      ++stale;  // a duplicate, or older than what was handed on
      continue;
    }
    if (index > nextGyroIndex_ && item.readings.empty()) {
      lost = index - nextGyroIndex_;
      item.lostBefore = static_cast<std::uint32_t>(lost);
    }
    item.readings.push_back(r);
    nextGyroIndex_ = index + 1;
    lastGyro_ns_ = r.t_ns;
    haveGyro_ = true;
  }
  stats_.gyroStale += stale;
  stats_.gyroLost += lost;
  stats_.gyroGaps += lost > 0 ? 1 : 0;
  stats_.gyroReadings += item.readings.size();
  if (!item.readings.empty()) sink_(std::move(item));
}

void ReceiverCore::onBye(const Bye& b) {
  stats_.bye = true;
  stats_.byeFramesSent = b.framesSent;
  stats_.byeGyroSent = b.gyroSent;
  reassembler_.flush();
  locked_ = false;  // the next hello may start a new session
  hello_.reset();
  ended_ = true;
  sink_(EndItem{"bye"});
}

void ReceiverCore::expire(std::int64_t mono_ns) {
  reassembler_.expire(mono_ns);
}

void ReceiverCore::stop() {
  if (ended_) return;
  reassembler_.flush();
  ended_ = true;
  sink_(EndItem{"stopped"});
}

}  // namespace microsnap::net
