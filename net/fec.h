// Forward error correction of frames: Reed-Solomon parity per block of a
// frame's fragments (a Cauchy code over GF(2^8), Intel's ISA-L), so that a
// receiver rebuilds lost fragments without a round trip.  A block of k
// fragments with m parity shards survives the loss of any m of its k + m
// datagrams.  The receiver asks (Nack) only for what parity cannot rebuild.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "net/protocol.h"

namespace microsnap::net {

// Parity shards per block of k fragments at `ratio` (0..1): none at 0, else
// ceil(ratio x k), at least 1 and at most k.
std::size_t parityCountFor(std::size_t k, double ratio);

// One parity shard: its fields, and the bytes its data points to.
struct ParityShard {
  Parity fields;  // data empty; view() points it at bytes
  std::vector<std::uint8_t> bytes;
  [[nodiscard]] Parity view() const {
    Parity p = fields;
    p.data = bytes;
    return p;
  }
};

// The parity of a frame's fragments (all of them, as fragment() made them):
// blocks of `blockSize` (1..kMaxFecBlock) fragments, parityCountFor(k, ratio)
// shards each.
std::vector<ParityShard> makeParity(std::span<const Fragment> fragments, double ratio,
                                    std::size_t blockSize = kMaxFecBlock / 2);
// The same from the frame's bytes (fragmented first).
std::vector<ParityShard> makeParity(std::span<const std::uint8_t> jpeg, std::uint32_t frameId,
                                    std::int64_t capture_ns, double ratio,
                                    std::size_t blockSize = kMaxFecBlock / 2);

// Rebuilds a block's missing fragments.  `data` has the block's k shards (an
// empty one is missing; the others are `length` bytes, a short last fragment
// zero-padded); `parity` its parity shards by index (empty: missing).  Fills
// the missing data shards (each `length` bytes) and returns true when at
// least k shards are present; else changes nothing and returns false.
bool rebuildBlock(std::vector<std::vector<std::uint8_t>>& data,
                  const std::vector<std::vector<std::uint8_t>>& parity, std::size_t length);

}  // namespace microsnap::net
