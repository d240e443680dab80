// The receiver's answers to its sender (ReceiverCore's second half): hello
// acknowledgements, Nacks of what is missing, and the reports on the link
// (with what they measure of each datagram).
#include <algorithm>
#include <climits>

#include "net/clocks.h"
#include "net/receiver_core.h"

namespace microsnap::net {

// A datagram of the session, for the reports: its sequence number against the
// highest (a step over numbers is a gap: datagrams lost, or reordered), and,
// when it is new (not a datagram sent again, which keeps its first stamp),
// its transit time (arrival - sent, on two clocks: only its growth means anything).
void ReceiverCore::measure(const Header& header, const Arrival& at) {
  // The highest sequence number follows plausible steps only: a forged one far
  // ahead must not make the sender's own bye look out of place.
  const auto ahead = static_cast<std::int32_t>(header.sequence - highestSequence_);
  if (ahead <= 0 || ahead > kSequenceAhead) return;
  highestSequence_ = header.sequence;
  gaps_ += static_cast<std::uint64_t>(ahead - 1);
  const std::int64_t transit = saturatingSub(at.mono_ns, header.sent_ns);
  leastDelay_ns_ = std::min(leastDelay_ns_.value_or(transit), transit);
  constexpr std::size_t kMaxSamples = 4096;
  if (intervalDelays_ns_.size() < kMaxSamples) intervalDelays_ns_.push_back(transit);
}

// A keyed session's unbound hello: this receiver's nonce, signed by the key
// alone (the sender is not bound yet), to where the session's datagrams come from.
void ReceiverCore::acknowledge(const Header& session) {
  if (nonce_ == 0 || !senderAddress_) return;
  Header h;
  h.type = MessageType::HelloAck;
  h.session = session.session;
  h.sequence = answerSequence_++;
  h.sent_ns = lastDatagram_ns_.value_or(0);
  answers_(encode(h, HelloAck{nonce_}, config_.key), *senderAddress_);
  ++stats_.acksSent;
}

std::int64_t ReceiverCore::answerDeadline_ns() const {
  if (config_.answers.deadline_ns > 0) return config_.answers.deadline_ns;
  const double rate = hello_ ? hello_->frameRate_hz : 0;
  return rate > 0 ? static_cast<std::int64_t>(1.5e9 / rate) : 50'000'000;
}

std::optional<std::int64_t> ReceiverCore::nackDue(const Reassembler::Incomplete& f) const {
  const AnswerParams& a = config_.answers;
  const auto it = asked_.find(f.frameId);
  const int rounds = it == asked_.end() ? 0 : it->second.rounds;
  if (rounds >= a.rounds) return std::nullopt;
  // Known frames from their first fragment, unseen ones from when they were
  // noticed (the caller notes that at once: they are due right away).
  const std::int64_t start = f.known ? f.firstSeen_ns : it == asked_.end() ? 0 : it->second.noticed_ns;
  const bool hole = f.known && !f.missing.empty() && f.missing.front() < f.highestIndex;
  const bool newer = newerBegun(f.frameId);
  std::int64_t due = f.known ? f.lastSeen_ns + (hole || newer ? a.quiet_ns : a.tailQuiet_ns) : start;
  if (rounds > 0) due = std::max(due, it->second.last_ns + a.retry_ns);
  if (it != asked_.end() || f.known) {
    if (due > start + answerDeadline_ns()) return std::nullopt;
  }
  return due;
}

std::optional<std::int64_t> ReceiverCore::nextPoll_ns() const {
  if (!answers_ || !config_.answers.enabled || !hello_ || ended_) return std::nullopt;
  std::optional<std::int64_t> next = lastReport_ns_ + kReportInterval_ns;
  for (const Reassembler::Incomplete& f : reassembler_.incomplete()) {
    if (!f.known && !asked_.contains(f.frameId)) return 0;  // newly noticed: now
    if (const auto due = nackDue(f)) next = std::min(next.value_or(*due), *due);
  }
  return next;
}

void ReceiverCore::poll(std::int64_t mono_ns) {
  if (!answers_ || !config_.answers.enabled || !hello_ || ended_ || !senderAddress_) return;
  if (mono_ns - lastReport_ns_ >= kReportInterval_ns) report(mono_ns);
  const std::vector<Reassembler::Incomplete> frames = reassembler_.incomplete();
  // What is no longer in question is forgotten.
  for (auto it = asked_.begin(); it != asked_.end();) {
    const bool inQuestion = std::any_of(frames.begin(), frames.end(), [&](const auto& f) {
      return f.frameId == it->first;
    });
    it = inQuestion ? std::next(it) : asked_.erase(it);
  }
  for (Reassembler::Incomplete f : frames) {
    if (!f.known && !asked_.contains(f.frameId)) asked_[f.frameId].noticed_ns = mono_ns;
    const auto due = nackDue(f);
    if (!due || *due > mono_ns) continue;
    // The tail only once it is due too: before, its fragments may still be coming.
    if (f.known && !newerBegun(f.frameId) && mono_ns < f.lastSeen_ns + config_.answers.tailQuiet_ns) {
      std::erase_if(f.missing, [&](std::uint16_t i) { return i > f.highestIndex; });
    }
    Asked& a = asked_[f.frameId];
    ++a.rounds;
    a.last_ns = mono_ns;
    Header h;
    h.type = MessageType::Nack;
    h.session = stats_.session;
    h.sequence = answerSequence_++;
    h.sent_ns = mono_ns;
    // A frame lacking more than one Nack holds asks in pieces.
    for (std::size_t from = 0; from < std::max<std::size_t>(1, f.missing.size());
         from += kMaxNackIndices) {
      Nack n;
      n.frameId = f.frameId;
      const std::size_t to = std::min(f.missing.size(), from + kMaxNackIndices);
      n.missing.assign(f.missing.begin() + static_cast<std::ptrdiff_t>(std::min(from, to)),
                       f.missing.begin() + static_cast<std::ptrdiff_t>(to));
      answers_(encode(h, n, bound_ ? boundKey_ : config_.key), *senderAddress_);
      ++stats_.nacksSent;
      h.sequence = answerSequence_++;
    }
    stats_.fragmentsAsked += f.missing.size();
    stats_.framesAsked += f.known ? 0 : 1;
  }
}

// The session so far, to its sender (Report), and the interval's figures
// into the stats (the Source panel's "link" line).
void ReceiverCore::report(std::int64_t mono_ns) {
  const std::uint64_t expected = std::uint64_t{highestSequence_ - firstSequence_} + 1;
  const double seconds = static_cast<double>(mono_ns - lastReport_ns_) * 1e-9;
  Report r;
  r.expected = static_cast<std::uint32_t>(std::min<std::uint64_t>(expected, UINT32_MAX));
  r.gaps = static_cast<std::uint32_t>(std::min<std::uint64_t>(gaps_, r.expected));
  r.framesComplete = static_cast<std::uint32_t>(std::min<std::uint64_t>(reassembler_.completed(), UINT32_MAX));
  r.framesLost = static_cast<std::uint32_t>(std::min<std::uint64_t>(reassembler_.droppedTotal(), UINT32_MAX));
  r.fragmentsRebuilt = static_cast<std::uint32_t>(std::min<std::uint64_t>(reassembler_.fragmentsRebuilt(), UINT32_MAX));
  std::int64_t delay_ns = 0;
  if (!intervalDelays_ns_.empty() && leastDelay_ns_) {
    auto middle = intervalDelays_ns_.begin() + static_cast<std::ptrdiff_t>(intervalDelays_ns_.size() / 2);
    std::nth_element(intervalDelays_ns_.begin(), middle, intervalDelays_ns_.end());
    delay_ns = saturatingSub(*middle, *leastDelay_ns_);
  }
  r.delay_us = static_cast<std::uint32_t>(std::clamp<std::int64_t>(delay_ns / 1000, 0, UINT32_MAX));
  Header h;
  h.type = MessageType::Report;
  h.session = stats_.session;
  h.sequence = answerSequence_++;
  h.sent_ns = mono_ns;
  answers_(encode(h, r, bound_ ? boundKey_ : config_.key), *senderAddress_);
  ++stats_.reportsSent;
  // The Source panel's figures: over the last kShownIntervals reports (a
  // second), so that 24 fps in 200 ms windows does not read as 20 or 25.
  Interval now;
  now.datagrams = r.expected - std::min<std::uint64_t>(r.expected, lastReportExpected_);
  now.gaps = r.gaps - std::min<std::uint64_t>(r.gaps, lastReportGaps_);
  now.frames = intervalFrames_;
  now.frameBytes = intervalFrameBytes_;
  now.seconds = seconds;
  shown_.push_back(now);
  if (shown_.size() > kShownIntervals) shown_.pop_front();
  Interval sum;
  for (const Interval& i : shown_) {
    sum.datagrams += i.datagrams;
    sum.gaps += i.gaps;
    sum.frames += i.frames;
    sum.frameBytes += i.frameBytes;
    sum.seconds += i.seconds;
  }
  if (sum.datagrams > 0) {
    stats_.linkLoss = static_cast<double>(sum.gaps) / static_cast<double>(sum.datagrams);
  }
  stats_.linkDelay_ms = static_cast<double>(r.delay_us) * 1e-3;
  stats_.linkFrameRate_hz = sum.seconds > 0 ? static_cast<double>(sum.frames) / sum.seconds : 0.0;
  stats_.linkFrameBytes =
      sum.frames > 0 ? static_cast<double>(sum.frameBytes) / static_cast<double>(sum.frames) : 0.0;
  lastReportExpected_ = r.expected;
  lastReportGaps_ = r.gaps;
  intervalDelays_ns_.clear();
  intervalFrames_ = intervalFrameBytes_ = 0;
  lastReport_ns_ = mono_ns;
}

}  // namespace microsnap::net
