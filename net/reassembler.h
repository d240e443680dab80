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
};

class Reassembler {
 public:
  explicit Reassembler(ReassemblyParams params = {});

  // Adds a fragment received at now_ns; returns the frame it completes, if any.
  std::optional<FrameItem> add(const Fragment& f, std::int64_t now_ns);
  // The lowest frame id not yet handed on or given up in order (0 before any).
  [[nodiscard]] std::uint64_t nextExpected() const {
    return lastHandedOn_ ? std::uint64_t{*lastHandedOn_} + 1 : 0;
  }
  // Drops incomplete frames older than the timeout.
  void expire(std::int64_t now_ns);
  // Forgets everything in flight (counted as Timeout): the stream ended.
  void flush();

  [[nodiscard]] std::uint64_t dropped(FrameDrop d) const {
    return dropped_[static_cast<std::size_t>(d)];
  }
  [[nodiscard]] std::uint64_t droppedTotal() const;
  [[nodiscard]] std::uint64_t completed() const { return completed_; }
  [[nodiscard]] std::uint64_t duplicateFragments() const { return duplicates_; }
  // Fragments of frames already handed on or dropped.
  [[nodiscard]] std::uint64_t staleFragments() const { return stale_; }
  [[nodiscard]] std::size_t inFlight() const { return frames_.size(); }
  // Bytes held for the frames in flight: at most maxInFlight x kMaxFrameBytes.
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
    std::vector<std::uint16_t> missing;  // when known
    std::uint16_t highestIndex = 0;      // of the fragments that came, when known
  };
  // Every such frame, oldest first; at most maxInFlight unseen ids.
  [[nodiscard]] std::vector<Incomplete> incomplete() const;

 private:
  // A frame in flight holds only the fragments that came (never what their
  // header claims: a forged fragment of a "4 MiB frame" costs its own size).
  struct Piece {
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
  };
  // Makes room for a new frame `frameId`; false when it is the one to go.
  bool makeRoom(std::uint32_t frameId);
  static std::vector<std::uint8_t> assemble(Partial& p);
  void drop(std::map<std::uint32_t, Partial>::iterator it, FrameDrop why);
  void finish(std::uint32_t frameId);  // remembered so its stragglers are stale
  [[nodiscard]] bool finished(std::uint32_t frameId) const;

  ReassemblyParams params_;
  std::map<std::uint32_t, Partial> frames_;  // in flight, by frame id
  std::deque<std::uint32_t> finished_;       // recent ids handed on or dropped
  std::optional<std::uint32_t> lastHandedOn_;
  std::uint64_t highestSeen_ = 0;
  std::array<std::uint64_t, static_cast<std::size_t>(FrameDrop::kCount)> dropped_{};
  std::uint64_t completed_ = 0, duplicates_ = 0, stale_ = 0;
};

}  // namespace microsnap::net
