// Reassembly of fragmented frames: fragments may come duplicated, reordered
// or not at all.  A frame is handed on only when every fragment arrived and
// the whole JPEG matches its CRC-32; anything else is dropped and counted by
// cause, never passed on half-made.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <vector>

#include "net/protocol.h"
#include "net/stream.h"

namespace microsnap::net {

enum class FrameDrop : std::uint8_t {
  Timeout,       // not complete within the timeout
  Evicted,       // incomplete when a newer frame completed or too many were in flight
  BadCrc,        // complete, but the bytes do not match the frame's CRC-32
  Inconsistent,  // fragments disagree on count, size, CRC or capture time
  kCount
};
const char* frameDropName(FrameDrop d);

struct ReassemblyParams {
  std::size_t maxInFlight = 8;
  std::int64_t timeout_ns = 250'000'000;
  // How long a complete frame may wait for older ones still in flight (being
  // asked for again) so that frames go on in order: 0, the older ones are
  // given up (Evicted) at once.
  std::int64_t hold_ns = 0;
};

class Reassembler {
 public:
  explicit Reassembler(ReassemblyParams params = {});

  // Adds a fragment received at now_ns; returns the frames ready to be handed
  // on now, in frame id order.  A frame it completes is ready at once when no
  // older frame is in flight, else once they are complete or given up (at
  // most hold_ns later: expire()).
  std::vector<FrameItem> add(const Fragment& f, std::int64_t now_ns);
  // Adds a parity shard: with enough of its block, the block's lost fragments
  // are rebuilt (fec.h) and the frame may complete, as add(Fragment).
  std::vector<FrameItem> add(const Parity& p, std::int64_t now_ns);
  // The complete frames expire() and flush() made ready, in frame id order.
  std::vector<FrameItem> takeReady();
  // Complete frames waiting for older ones (at most maxInFlight).
  [[nodiscard]] std::size_t held() const { return held_.size(); }
  void setHold(std::int64_t hold_ns) { params_.hold_ns = hold_ns; }
  // The lowest frame id not yet handed on or given up in order (0 before any).
  [[nodiscard]] std::uint64_t nextExpected() const {
    return lastHandedOn_ ? std::uint64_t{*lastHandedOn_} + 1 : 0;
  }
  // Drops incomplete frames older than the timeout, and those a complete
  // newer frame has waited hold_ns for.
  void expire(std::int64_t now_ns);
  // Forgets everything in flight (counted as Timeout): the stream ended.  The
  // complete frames that waited for them are ready.
  void flush();

  [[nodiscard]] std::uint64_t dropped(FrameDrop d) const {
    return dropped_[static_cast<std::size_t>(d)];
  }
  [[nodiscard]] std::uint64_t droppedTotal() const;
  [[nodiscard]] std::uint64_t completed() const { return completed_; }
  [[nodiscard]] std::uint64_t duplicateFragments() const { return duplicates_; }
  [[nodiscard]] std::uint64_t parityShards() const { return parityShards_; }
  // Parity shards of frames already complete or given up: not needed.
  [[nodiscard]] std::uint64_t parityUnneeded() const { return parityUnneeded_; }
  [[nodiscard]] std::uint64_t fragmentsRebuilt() const { return rebuilt_; }
  // Fragments of frames already handed on or dropped.
  [[nodiscard]] std::uint64_t staleFragments() const { return stale_; }
  [[nodiscard]] std::size_t inFlight() const { return frames_.size(); }
  // Bytes held for the frames in flight, fragments and parity, and for the
  // complete frames waiting: at most maxInFlight x (3 kMaxFrameBytes +
  // kMaxFragmentData) (a block has at most one parity shard per fragment).
  [[nodiscard]] std::size_t bytesInFlight() const;
  // One more than the highest frame id seen (0 before any).
  [[nodiscard]] std::uint64_t framesSeen() const { return highestSeen_; }

  // What a receiver may ask the sender for again: a frame in flight and the
  // fragments it lacks, or (none listed, known false) a frame id below the
  // highest seen of which no fragment came.
  struct Incomplete {
    std::uint32_t frameId = 0;
    bool known = true;                   // a fragment of it came
    std::int64_t firstSeen_ns = 0, lastSeen_ns = 0;  // its fragments' arrivals, when known
    // When known: the fragments to ask for.  With parity, per block only as
    // many of those lost as the parity that came cannot rebuild.
    std::vector<std::uint16_t> missing;
    std::uint16_t highestIndex = 0;  // of the fragments that came (the last, once parity came)
    bool parity = false;             // parity of it came: every fragment was sent before
  };
  // Every such frame, oldest first; at most maxInFlight unseen ids.
  [[nodiscard]] std::vector<Incomplete> incomplete() const;

 private:
  // A frame in flight holds only the fragments that came (never what their
  // header claims: a forged fragment of a "4 MiB frame" costs its own size).
  struct Piece {
    std::uint16_t index = 0;
    std::uint32_t offset = 0;
    std::vector<std::uint8_t> bytes;
  };
  struct Partial {
    std::uint16_t count = 0;
    std::uint32_t totalBytes = 0, crc = 0;
    std::int64_t capture_ns = 0, firstSeen_ns = 0, lastSeen_ns = 0;
    std::vector<Piece> pieces;
    std::vector<bool> have;
    std::size_t bytes = 0;  // in pieces
    // Parity: the blocks' size (0 before any came) and, per block that has
    // some, its shards by index (empty: not come).
    std::uint8_t blockSize = 0;
    std::map<std::uint16_t, std::vector<std::vector<std::uint8_t>>> parity;
    std::size_t parityBytes = 0, parityShards = 0;
    [[nodiscard]] std::size_t shown() const { return pieces.size() + parityShards; }
  };
  // The frame's entry for a fragment or a parity shard of it (made when new);
  // frames_.end() when it is stale, has no room, or disagrees (dropped).
  template <typename P>
  std::map<std::uint32_t, Partial>::iterator entry(const P& p, std::int64_t now_ns);
  // Rebuilds what the block lacks when parity allows; false: the shards
  // disagree (the frame is dropped).
  bool rebuild(Partial& p, std::size_t block);
  // Holds the frame for handing on when every fragment is in and the CRC agrees.
  void completeIfWhole(std::map<std::uint32_t, Partial>::iterator it, std::int64_t now_ns);
  // Moves held frames with no older one in flight to ready_.
  void release();
  // Makes room for a new frame `frameId`; false when it is the one to go.
  bool makeRoom(std::uint32_t frameId);
  static std::vector<std::uint8_t> assemble(Partial& p);
  static std::vector<std::uint16_t> askable(const Partial& p, const std::vector<std::uint16_t>& lost);
  void drop(std::map<std::uint32_t, Partial>::iterator it, FrameDrop why);
  void finish(std::uint32_t frameId);  // remembered so its stragglers are stale
  [[nodiscard]] bool finished(std::uint32_t frameId) const;

  ReassemblyParams params_;
  std::map<std::uint32_t, Partial> frames_;  // in flight, by frame id
  struct Held {
    FrameItem frame;
    std::int64_t since_ns = 0;
  };
  std::map<std::uint32_t, Held> held_;  // complete, waiting for older frames in flight
  std::vector<FrameItem> ready_;
  std::deque<std::uint32_t> finished_;       // recent ids handed on or dropped
  std::optional<std::uint32_t> lastHandedOn_;
  std::uint64_t highestSeen_ = 0;
  std::array<std::uint64_t, static_cast<std::size_t>(FrameDrop::kCount)> dropped_{};
  std::uint64_t completed_ = 0, duplicates_ = 0, stale_ = 0, parityShards_ = 0, rebuilt_ = 0,
                parityUnneeded_ = 0;
};

}  // namespace microsnap::net
