// The receiver's work on each datagram, without a socket: decode, the session
// it belongs to, reassembly, the gyro sequence, and the counts of everything
// refused.  net::Receiver feeds it from its UDP socket; tests and the stream
// fuzz target feed it datagrams directly, loss-free and in an order they
// choose.  Time is what the caller says a datagram arrived at, never when it is
// processed: a receiver that falls behind does not time out frames whose
// fragments arrived in time.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include "net/address.h"
#include "net/protocol.h"
#include "net/reassembler.h"
#include "net/receiver_stats.h"
#include "net/replay_window.h"
#include "net/sequence_gate.h"
#include "net/stream.h"

namespace microsnap::net {

// When a datagram arrived, on the receiver's clocks.
struct Arrival {
  std::int64_t mono_ns = 0;  // monotonic (steady_clock): reassembly and session timeouts
  std::int64_t wall_ns = 0;  // real time (UTC, ns since 1970): keyed hellos' freshness
};

// A session with no accepted datagram for this long gives way to the next
// session's hello (a sender that restarted without a bye, or a forged hello's
// session that went quiet).
inline constexpr std::int64_t kSessionTimeout_ns = 2'000'000'000;
// A keyed hello is fresh when its wall clock stamp is within this of the
// receiver's real-time clock: clocks of a phone and a desktop agree to seconds
// (NTP), a replay of a hello captured longer ago than this is refused.
inline constexpr std::int64_t kHelloWindow_ns = 60'000'000'000;

// The receiver's answers: which fragments it asks for again, and when.  A
// frame in flight whose fragments have stopped coming for `quiet_ns` is asked
// for those missing below the highest that came (a hole: they were sent);
// those after it (the tail) only once a newer frame has begun or after
// `tailQuiet_ns` (a sender that spreads its fragments may just be slow).  An
// id below the highest seen of which nothing came is asked for whole.  Each
// is asked for (a Nack to the session's sender) up to `rounds` times,
// `retry_ns` apart, until `deadline_ns` after it was first seen or noticed.
struct AnswerParams {
  bool enabled = true;
  std::int64_t quiet_ns = 2'000'000;
  std::int64_t tailQuiet_ns = 8'000'000;
  std::int64_t retry_ns = 10'000'000;
  int rounds = 3;
  // 0: one and a half of the hello's frame periods (50 ms without a rate).
  std::int64_t deadline_ns = 0;
};

// How often the receiver reports on the session to its sender (answers on).
inline constexpr std::int64_t kReportInterval_ns = 200'000'000;

struct ReceiverCoreConfig {
  std::optional<PeerAddress> acceptFrom;  // only datagrams from this address
  Key key;                                // empty: no authentication required
  ReassemblyParams reassembly;
  AnswerParams answers;
  // Keyed, with answers: a session's hellos are answered with a HelloAck
  // carrying this receiver's nonce, and its other datagrams must be tagged
  // with the key bound to it (boundKey); unbound ones are refused (`unbound`)
  // unless this is set (for keyed senders that cannot receive, whose
  // captured sessions could then be replayed to a receiver that never saw them).
  bool allowUnbound = false;
};

class ReceiverCore {
 public:
  // Items go to `sink` in order; with a blocking sink (a Block HandoffQueue)
  // nothing is ever dropped between here and processing.
  using Sink = std::function<void(StreamItem)>;
  // An answer (a datagram) to send to the session's sender at `to`.
  using AnswerSink = std::function<void(std::vector<std::uint8_t> datagram, const PeerAddress& to)>;
  ReceiverCore(ReceiverCoreConfig config, Sink sink, AnswerSink answers = {});

  void onDatagram(std::span<const std::uint8_t> datagram, const PeerAddress& from,
                  const Arrival& at);
  // Sends the Nacks due at mono_ns (see AnswerParams).
  void poll(std::int64_t mono_ns);
  // When poll() next has something to send, if anything is waiting.
  [[nodiscard]] std::optional<std::int64_t> nextPoll_ns() const;
  // Drops frames not complete within the timeout, by the receiver's clock.
  // Call it only when no datagram is waiting to be processed: one waiting may
  // complete a frame in time.
  void expire(std::int64_t mono_ns);
  // The stream stops here: what is in flight is dropped, and an EndItem
  // ("stopped") goes out unless the stream already ended.  Idempotent.
  void stop();

  // The counts so far (frames_unseen and the reassembler's counts brought up to date).
  [[nodiscard]] ReceiverStats stats() const;
  // Where the current session's datagrams come from (none before a session).
  [[nodiscard]] std::optional<PeerAddress> senderAddress() const { return senderAddress_; }
  // The arrival time of the current session's last accepted datagram.
  [[nodiscard]] std::optional<std::int64_t> lastAccepted_ns() const;
  // Bytes held for frames in flight (bounded, whatever the fragments claim).
  [[nodiscard]] std::size_t bytesInFlight() const { return reassembler_.bytesInFlight(); }
  [[nodiscard]] std::size_t framesInFlight() const { return reassembler_.inFlight(); }

 private:
  void onHello(const Header& header, const Hello& h, const PeerAddress& from, const Arrival& at);
  void onGyro(const GyroBatch& g, const Arrival& at);
  void acceptGyro(const GyroBatch& g, std::size_t from, std::uint64_t& stale);
  void onBye(const Header& header, const Bye& b, const Arrival& at);
  [[nodiscard]] bool plausibleBye(const Header& header, const Bye& b, const Arrival& at) const;
  void onFragment(const Fragment& f, const Arrival& at);
  void onParity(const Parity& p, const Arrival& at);
  template <typename P>
  bool frameAllowed(const P& p);
  void handReady(std::int64_t mono_ns, std::vector<FrameItem> ready);
  void measure(const Header& header, const Arrival& at);
  void report(std::int64_t mono_ns);
  void startSession(const Header& header, const PeerAddress& from, const Arrival& at);
  [[nodiscard]] bool silent(const Arrival& at) const;
  [[nodiscard]] bool takesOver(const Hello& h, const Arrival& at) const;
  [[nodiscard]] bool freshHello(const Hello& h, const Arrival& at);
  bool notReplayed(const Header& header);
  void carryCounts();
  void hand(StreamItem item);
  void splice(std::int64_t& t_ns);
  void refuse(const Decoded& d, const PeerAddress& from);

  [[nodiscard]] std::int64_t answerDeadline_ns() const;
  // Whether a frame after `frameId` has begun to arrive (so its sender is past it).
  [[nodiscard]] bool newerBegun(std::uint32_t frameId) const {
    return reassembler_.framesSeen() > std::uint64_t{frameId} + 1;
  }
  // When the frame's next Nack is due (nullopt: none will be).
  [[nodiscard]] std::optional<std::int64_t> nackDue(const Reassembler::Incomplete& f) const;

  // How far ahead of the session's highest a sequence number may plausibly be
  // (the highest follows no bigger step; a bye may be no farther ahead): the
  // datagrams lost before it, a second of which at the design point is 2700.
  static constexpr std::int32_t kSequenceAhead = 1 << 20;

  ReceiverCoreConfig config_;
  Sink sink_;
  AnswerSink answers_;
  // The Nacks sent per frame id of the session: rounds, the last one's time,
  // and when the frame was first noticed missing (an unseen one's deadline).
  struct Asked {
    int rounds = 0;
    std::int64_t last_ns = 0, noticed_ns = 0;
  };
  std::map<std::uint32_t, Asked> asked_;
  std::uint32_t answerSequence_ = 0;
  // Keyed: the current session's nonce (0: none) and the key bound to it.
  [[nodiscard]] bool binding() const {
    return !config_.key.empty() && config_.answers.enabled && answers_ != nullptr;
  }
  void acknowledge(const Header& header);
  std::uint64_t nonce_ = 0;
  Key boundKey_;
  bool bound_ = false;  // a datagram of the session came bound: answers are signed so too
  std::optional<PeerAddress> senderAddress_;  // where the session's datagrams come from
  Reassembler reassembler_;
  ReceiverStats stats_;
  std::optional<Hello> hello_;  // of the session followed; none before a hello and after a bye
  FrameGate frameGate_;
  GyroGate gyroGate_;
  std::uint64_t nextGyroIndex_ = 0;          // the next gyro index expected
  std::optional<std::int64_t> lastGyro_ns_;  // the last reading handed on
  std::uint32_t highestSequence_ = 0;        // of the session's accepted datagrams
  // What the reports say (Report): the session's first sequence number and
  // the gaps seen; the least (arrival - sent) and those of the interval; the
  // frames complete in it and their bytes; when the last report went.
  std::uint32_t firstSequence_ = 0;
  std::uint64_t gaps_ = 0;
  std::optional<std::int64_t> leastDelay_ns_;
  std::vector<std::int64_t> intervalDelays_ns_;
  std::uint64_t intervalFrames_ = 0, intervalFrameBytes_ = 0;
  std::uint64_t lastReportExpected_ = 0, lastReportGaps_ = 0;
  struct Interval {
    std::uint64_t datagrams = 0, gaps = 0, frames = 0, frameBytes = 0;
    double seconds = 0;
  };
  static constexpr std::size_t kShownIntervals = 5;
  std::deque<Interval> shown_;  // the last reports' intervals, for the stats' link figures
  std::int64_t lastReport_ns_ = 0;
  // Arrival of the session's start or last frame handed on, and last reading:
  // how far a bye's counts may plausibly be ahead of what arrived.
  std::int64_t frameProgress_ns_ = 0, gyroProgress_ns_ = 0;
  std::optional<std::int64_t> firstDatagram_ns_, lastDatagram_ns_, lastAccepted_ns_;
  bool ended_ = false;
  bool hadSession_ = false;
  // Keyed: the anti-replay windows of the current and recent sessions (so a
  // session that ended cannot be replayed to this receiver either).
  std::map<std::uint32_t, ReplayWindow> windows_;
  std::deque<std::uint32_t> windowOrder_;
  // What the sessions before the current one counted (their reassemblers are gone).
  ReceiverStats carried_;
  // The stream's clock across sessions: a followed session's times move by
  // offset_ns_, fixed at its first timed item so that it starts just after
  // the last time handed on (a restarted sender's clock may begin anywhere).
  std::optional<std::int64_t> lastOut_ns_;
  std::int64_t offset_ns_ = 0;
  bool offsetPending_ = false;
  std::int64_t spliceGap_ns_ = 1'000'000;
};

}  // namespace microsnap::net
