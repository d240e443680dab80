#include "net/receiver_core.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <limits>
#include <random>

#include "net/clocks.h"
#include "net/limits.h"

namespace microsnap::net {

namespace {
// How far behind the session's highest a bye's sequence number may be (reordering).
constexpr std::int32_t kByeSequenceBehind = 1024;
// Keyed: sessions whose anti-replay windows are kept (the current and the last ones).
constexpr std::size_t kRememberedSessions = 16;
}  // namespace

ReceiverCore::ReceiverCore(ReceiverCoreConfig config, Sink sink, AnswerSink answers)
    : config_(std::move(config)),
      sink_(std::move(sink)),
      answers_(std::move(answers)),
      reassembler_(config_.reassembly) {}

ReceiverStats ReceiverCore::stats() const {
  ReceiverStats s = stats_;
  s.framesComplete = carried_.framesComplete + reassembler_.completed();
  s.duplicateFragments = carried_.duplicateFragments + reassembler_.duplicateFragments();
  s.staleFragments = carried_.staleFragments + reassembler_.staleFragments();
  s.parityShards = carried_.parityShards + reassembler_.parityShards();
  s.parityUnneeded = carried_.parityUnneeded + reassembler_.parityUnneeded();
  s.fragmentsRebuilt = carried_.fragmentsRebuilt + reassembler_.fragmentsRebuilt();
  for (std::size_t i = 0; i < s.framesDropped.size(); ++i) {
    s.framesDropped[i] =
        carried_.framesDropped[i] + reassembler_.dropped(static_cast<FrameDrop>(i));
  }
  const std::uint64_t accounted =
      reassembler_.completed() + reassembler_.droppedTotal() + reassembler_.inFlight();
  const std::uint64_t expected =
      s.bye ? std::max<std::uint64_t>(s.byeFramesSent, reassembler_.framesSeen())
            : reassembler_.framesSeen();
  s.framesUnseen = carried_.framesUnseen + (expected > accounted ? expected - accounted : 0);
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
  // Keyed with a nonce given: bound to it first; else (a hello that starts
  // the binding, or a sender that cannot receive) by the key alone.
  bool bound = false;
  Decoded d;
  if (nonce_ != 0) {
    d = decode(datagram, boundKey_);
    bound = d.message.has_value();
  }
  if (!bound) d = decode(datagram, config_.key);
  if (!d.message) return refuse(d, from);
  if (d.unverified) ++stats_.unverified;
  const Message& m = *d.message;
  if (std::holds_alternative<Nack>(m.payload) || std::holds_alternative<HelloAck>(m.payload) ||
      std::holds_alternative<Report>(m.payload)) {
    ++stats_.rejected[static_cast<std::size_t>(Reject::BadType)];  // answers go to senders
    return;
  }
  if (const auto* h = std::get_if<Hello>(&m.payload)) {
    onHello(m.header, *h, from, at);
    if (hello_ && m.header.session == stats_.session) measure(m.header, at);
    if (binding() && !bound && hello_ && m.header.session == stats_.session) {
      acknowledge(m.header);
    }
    return;
  }
  if (!hello_ || m.header.session != stats_.session) {
    ++(hello_ ? stats_.otherSession : stats_.beforeHello);
    return;
  }
  if (binding() && !bound && !config_.allowUnbound) {
    ++stats_.unbound;
    return;
  }
  bound_ = bound_ || bound;
  if (!notReplayed(m.header)) return;
  ++stats_.accepted;
  lastAccepted_ns_ = at.mono_ns;
  senderAddress_ = from;  // answers go where the session's datagrams come from now
  // The highest sequence number follows plausible steps only: a forged one far
  // ahead must not make the sender's own bye look out of place.
  if (!std::holds_alternative<Bye>(m.payload)) measure(m.header, at);
  if (const auto* f = std::get_if<Fragment>(&m.payload)) {
    onFragment(*f, at);
  } else if (const auto* q = std::get_if<Parity>(&m.payload)) {
    onParity(*q, at);
  } else if (const auto* g = std::get_if<GyroBatch>(&m.payload)) {
    onGyro(*g, at);
  } else if (const auto* b = std::get_if<Bye>(&m.payload)) {
    onBye(m.header, *b, at);
  }
}

// Whether a fragment's or parity shard's frame id is plausible for the session.
template <typename P>
bool ReceiverCore::frameAllowed(const P& p) {
  switch (frameGate_.check(p.frameId, reassembler_.nextExpected())) {
    case FrameGate::Verdict::Refuse:
      ++stats_.fragmentsImplausible;
      return false;
    case FrameGate::Verdict::Rebase:
      ++stats_.frameRebases;
      break;
    case FrameGate::Verdict::Accept:
      break;
  }
  return true;
}

// Hands on the frames the reassembler has ready, in order.
void ReceiverCore::handReady(std::int64_t mono_ns, std::vector<FrameItem> ready) {
  for (FrameItem& frame : ready) {
    frameProgress_ns_ = mono_ns;
    ++intervalFrames_;
    intervalFrameBytes_ += frame.bytes.size();
    hand(std::move(frame));
  }
}

void ReceiverCore::onFragment(const Fragment& f, const Arrival& at) {
  if (!frameAllowed(f)) return;
  handReady(at.mono_ns, reassembler_.add(f, at.mono_ns));
}

void ReceiverCore::onParity(const Parity& p, const Arrival& at) {
  if (!frameAllowed(p)) return;
  handReady(at.mono_ns, reassembler_.add(p, at.mono_ns));
}

// The counts of the session that ends here stay in the receiver's totals.
void ReceiverCore::carryCounts() {
  const ReceiverStats now = stats();
  carried_.framesComplete = now.framesComplete;
  carried_.duplicateFragments = now.duplicateFragments;
  carried_.staleFragments = now.staleFragments;
  carried_.parityShards = now.parityShards;
  carried_.parityUnneeded = now.parityUnneeded;
  carried_.fragmentsRebuilt = now.fragmentsRebuilt;
  carried_.framesDropped = now.framesDropped;
  carried_.framesUnseen = now.framesUnseen;
}

void ReceiverCore::startSession(const Header& header, const PeerAddress& from, const Arrival& at) {
  reassembler_.flush();
  handReady(at.mono_ns, reassembler_.takeReady());  // the last session's complete frames that waited
  carryCounts();
  reassembler_ = Reassembler(config_.reassembly);
  frameGate_.reset();
  gyroGate_.reset();
  nextGyroIndex_ = 0;
  lastGyro_ns_.reset();
  highestSequence_ = firstSequence_ = header.sequence;
  gaps_ = lastReportExpected_ = lastReportGaps_ = 0;
  leastDelay_ns_.reset();
  intervalDelays_ns_.clear();
  intervalFrames_ = intervalFrameBytes_ = 0;
  shown_.clear();
  // The first report is due at once: it tells the sender its hello came.
  lastReport_ns_ = saturatingSub(at.mono_ns, kReportInterval_ns);
  frameProgress_ns_ = gyroProgress_ns_ = at.mono_ns;
  ended_ = false;
  offsetPending_ = lastOut_ns_.has_value();
  stats_.session = header.session;
  stats_.sender = from.endpointText();
  senderAddress_ = from;
  asked_.clear();
  bound_ = false;
  nonce_ = 0;
  if (binding()) {
    std::random_device rd;
    while (nonce_ == 0) nonce_ = (std::uint64_t{rd()} << 32) | rd();
    boundKey_ = boundKey(config_.key, nonce_, header.session);
  }
  stats_.bye = false;
}

bool ReceiverCore::silent(const Arrival& at) const {
  return !lastAccepted_ns_ || at.mono_ns - *lastAccepted_ns_ >= kSessionTimeout_ns;
}

// Whether another session's hello takes the receiver over: when the current
// session has gone silent; with a key, also at once when the new session
// started later than the current one (its sender restarted: only a holder of
// the key can say so, and a replay of an older session never can).
bool ReceiverCore::takesOver(const Hello& h, const Arrival& at) const {
  if (silent(at)) return true;
  return !config_.key.empty() && h.sessionStartWall_ns > hello_->sessionStartWall_ns;
}

// A keyed hello must have been sent within kHelloWindow_ns of now.
bool ReceiverCore::freshHello(const Hello& h, const Arrival& at) {
  if (config_.key.empty()) return true;
  const auto skew = static_cast<std::uint64_t>(h.wall_ns) - static_cast<std::uint64_t>(at.wall_ns);
  const auto window = static_cast<std::uint64_t>(kHelloWindow_ns);
  if (skew <= window || skew >= -window) return true;  // |h.wall - at.wall| <= window, mod 2^64
  ++stats_.staleHellos;
  return false;
}

// A keyed datagram passes its session's anti-replay window once.
bool ReceiverCore::notReplayed(const Header& header) {
  if (config_.key.empty()) return true;
  auto it = windows_.find(header.session);
  if (it == windows_.end()) {
    if (windowOrder_.size() >= kRememberedSessions) {
      windows_.erase(windowOrder_.front());
      windowOrder_.pop_front();
    }
    it = windows_.emplace(header.session, ReplayWindow()).first;
    windowOrder_.push_back(header.session);
  }
  if (it->second.accept(header.sequence)) return true;
  ++stats_.replayed;
  return false;
}

void ReceiverCore::onHello(const Header& header, const Hello& h, const PeerAddress& from,
                           const Arrival& at) {
  if (!freshHello(h, at)) return;
  const bool other = hello_ && header.session != stats_.session;
  if (other && !takesOver(h, at)) {
    ++stats_.otherSession;
    return;
  }
  if (!notReplayed(header)) return;
  ++stats_.accepted;
  ++stats_.hellos;
  const bool starts = !hello_ || other;
  if (other) ++stats_.sessionsFollowed;
  if (starts) startSession(header, from, at);
  lastAccepted_ns_ = at.mono_ns;
  const bool changed = starts || !sameStream(*hello_, h);
  hello_ = h;  // a repeat of the session's hello: its latest stamps
  // With answers, a complete frame waits (up to the answers' deadline) for
  // older ones being asked for again, so that frames go on in order.
  reassembler_.setHold(answers_ && config_.answers.enabled ? answerDeadline_ns() : 0);
  if (changed) {
    stats_.senderName = h.name;
    stats_.nominalFrameRate_hz = h.frameRate_hz;
    stats_.hasGyro = h.gyroRate_hz > 0;
    spliceGap_ns_ = h.gyroRate_hz > 0    ? static_cast<std::int64_t>(1e9 / h.gyroRate_hz)
                    : h.frameRate_hz > 0 ? static_cast<std::int64_t>(1e9 / h.frameRate_hz)
                                         : 1'000'000;
    const bool replaces = starts && hadSession_;
    hadSession_ = true;
    sink_(HelloItem{h, from.endpointText(), header.session, replaces});
  }
}


// A time of the current session on the stream's clock.
void ReceiverCore::splice(std::int64_t& t_ns) {
  if (offsetPending_) {
    offsetPending_ = false;
    // Only a clock that would go back is moved: a sender whose clock runs on
    // across its restart keeps its times (and the gap they show).
    offset_ns_ =
        t_ns <= *lastOut_ns_ ? saturatingAdd(saturatingSub(*lastOut_ns_, t_ns), spliceGap_ns_) : 0;
  }
  t_ns = saturatingAdd(t_ns, offset_ns_);
  lastOut_ns_ = std::max(lastOut_ns_.value_or(t_ns), t_ns);
}

// Hands an item on, its times on the stream's clock.
void ReceiverCore::hand(StreamItem item) {
  if (auto* f = std::get_if<FrameItem>(&item)) splice(f->capture_ns);
  if (auto* g = std::get_if<GyroItem>(&item)) {
    for (GyroReading& r : g->readings) splice(r.t_ns);
  }
  sink_(std::move(item));
}

void ReceiverCore::onGyro(const GyroBatch& g, const Arrival& at) {
  const std::size_t n = g.readings.size();
  // Only the followed session's datagrams come here: hello_ is its hello.
  if (hello_->gyroRate_hz <= 0) {  // the hello said: no gyroscope
    stats_.gyroImplausible += n;
    return;
  }
  // Readings already handed on (by index) are duplicates or late: stale.
  std::uint64_t stale = 0;
  std::size_t from = 0;
  while (from < n && std::uint64_t{g.firstIndex} + from < nextGyroIndex_) ++from;
  stale += from;
  if (from < n) {
    const std::uint64_t first = std::uint64_t{g.firstIndex} + from;
    const std::uint64_t last = std::uint64_t{g.firstIndex} + n - 1;
    switch (gyroGate_.check(first, g.readings[from].t_ns, last, g.readings.back().t_ns,
                            nextGyroIndex_, lastGyro_ns_)) {
      case GyroGate::Verdict::Refuse:
        stats_.gyroImplausible += n - from;
        stats_.gyroStale += stale;
        return;
      case GyroGate::Verdict::Rebase:
        ++stats_.gyroRebases;
        lastGyro_ns_.reset();  // the stream's readings from here on
        break;
      case GyroGate::Verdict::Accept:
        break;
    }
    gyroProgress_ns_ = at.mono_ns;
  }
  acceptGyro(g, from, stale);
}

// Hands on the readings of `g` from `from` on (the gate has passed them).
void ReceiverCore::acceptGyro(const GyroBatch& g, std::size_t from, std::uint64_t& stale) {
  GyroItem item;
  std::uint64_t lost = 0;
  for (std::size_t i = from; i < g.readings.size(); ++i) {
    const std::uint64_t index = std::uint64_t{g.firstIndex} + i;
    const GyroReading& r = g.readings[i];
    if (lastGyro_ns_ && r.t_ns <= *lastGyro_ns_) {
      ++stale;  // older than what was handed on
      continue;
    }
    if (index > nextGyroIndex_ && item.readings.empty()) {
      lost = index - nextGyroIndex_;
      item.lostBefore = static_cast<std::uint32_t>(std::min<std::uint64_t>(lost, UINT32_MAX));
    }
    item.readings.push_back(r);
    nextGyroIndex_ = index + 1;
    lastGyro_ns_ = r.t_ns;
  }
  stats_.gyroStale += stale;
  stats_.gyroLost += lost;
  stats_.gyroGaps += lost > 0 ? 1 : 0;
  stats_.gyroReadings += item.readings.size();
  if (!item.readings.empty()) hand(std::move(item));
}

// A bye ends the session, so a forged one must not pass for the sender's: it
// cannot have sent fewer frames or readings than arrived, nor more than could
// have gone missing since the last that arrived, and its sequence number must
// be near the session's.
bool ReceiverCore::plausibleBye(const Header& header, const Bye& b, const Arrival& at) const {
  const std::uint64_t frames = std::max(reassembler_.nextExpected(), frameGate_.base());
  const double frameSilence_s = static_cast<double>(at.mono_ns - frameProgress_ns_) * 1e-9;
  const double gyroSilence_s = static_cast<double>(at.mono_ns - gyroProgress_ns_) * 1e-9;
  const double framesMissing = static_cast<double>(b.framesSent) - static_cast<double>(frames);
  const double gyroMissing = static_cast<double>(b.gyroSent) - static_cast<double>(nextGyroIndex_);
  const auto sequenceAhead = static_cast<std::int32_t>(header.sequence - highestSequence_);
  return framesMissing >= 0 && framesMissing <= kFrameWindow + kMaxFrameRate_hz * frameSilence_s &&
         gyroMissing >= 0 && gyroMissing <= kGyroWindow + kMaxGyroRate_hz * gyroSilence_s &&
         sequenceAhead >= -kByeSequenceBehind && sequenceAhead <= kSequenceAhead;
}

void ReceiverCore::onBye(const Header& header, const Bye& b, const Arrival& at) {
  if (!plausibleBye(header, b, at)) {
    ++stats_.byeRefused;
    return;
  }
  stats_.bye = true;
  stats_.byeFramesSent = b.framesSent;
  stats_.byeGyroSent = b.gyroSent;
  reassembler_.flush();
  handReady(at.mono_ns, reassembler_.takeReady());
  hello_.reset();  // the next hello may start a new session
  ended_ = true;
  sink_(EndItem{"bye"});
}

void ReceiverCore::expire(std::int64_t mono_ns) {
  reassembler_.expire(mono_ns);
  handReady(mono_ns, reassembler_.takeReady());
}

void ReceiverCore::stop() {
  if (ended_) return;
  reassembler_.flush();
  handReady(lastDatagram_ns_.value_or(0), reassembler_.takeReady());
  ended_ = true;
  sink_(EndItem{"stopped"});
}

}  // namespace microsnap::net
