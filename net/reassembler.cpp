#include "net/reassembler.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <type_traits>

#include "net/fec.h"

namespace microsnap::net {

namespace {
constexpr std::size_t kRememberFinished = 256;
}

// Of a frame's lost fragments, those parity that came cannot rebuild: per
// block, all but as many as it has parity shards (the first ones are asked
// for; with them, the parity rebuilds the rest).
std::vector<std::uint16_t> Reassembler::askable(const Partial& p,
                                                const std::vector<std::uint16_t>& lost) {
  std::vector<std::uint16_t> out;
  std::size_t block = SIZE_MAX, left = 0;
  for (const std::uint16_t index : lost) {
    if (index / p.blockSize != block) {
      block = index / p.blockSize;
      const auto parity = p.parity.find(static_cast<std::uint16_t>(block));
      std::size_t shards = 0;
      if (parity != p.parity.end()) {
        for (const auto& s : parity->second) shards += s.empty() ? 0 : 1;
      }
      const std::size_t first = block * p.blockSize;
      const std::size_t k = std::min<std::size_t>(p.blockSize, p.count - first);
      std::size_t lostHere = 0;
      for (std::size_t i = first; i < first + k; ++i) lostHere += p.have[i] ? 0 : 1;
      left = lostHere > shards ? lostHere - shards : 0;
    }
    if (left > 0) {
      out.push_back(index);
      --left;
    }
  }
  return out;
}

const char* frameDropName(FrameDrop d) {
  switch (d) {
    case FrameDrop::Timeout:
      return "timeout";
    case FrameDrop::Evicted:
      return "evicted";
    case FrameDrop::BadCrc:
      return "bad_crc";
    case FrameDrop::Inconsistent:
      return "inconsistent";
    case FrameDrop::kCount:
      break;
  }
  return "?";
}

Reassembler::Reassembler(ReassemblyParams params) : params_(params) {
  params_.maxInFlight = std::max<std::size_t>(1, params_.maxInFlight);
}

std::uint64_t Reassembler::droppedTotal() const {
  return std::accumulate(dropped_.begin(), dropped_.end(), std::uint64_t{0});
}

std::size_t Reassembler::bytesInFlight() const {
  std::size_t n = 0;
  for (const auto& [id, p] : frames_) n += p.bytes + p.parityBytes;
  for (const auto& [id, h] : held_) n += h.frame.bytes.size();
  return n;
}

bool Reassembler::finished(std::uint32_t frameId) const {
  if (lastHandedOn_ && frameId <= *lastHandedOn_ && !frames_.count(frameId)) return true;
  return std::find(finished_.begin(), finished_.end(), frameId) != finished_.end();
}

void Reassembler::finish(std::uint32_t frameId) {
  finished_.push_back(frameId);
  if (finished_.size() > kRememberFinished) finished_.pop_front();
}

void Reassembler::drop(std::map<std::uint32_t, Partial>::iterator it, FrameDrop why) {
  ++dropped_[static_cast<std::size_t>(why)];
  finish(it->first);
  frames_.erase(it);
}

// When the table is full, a frame that has shown only one fragment (as a
// forged claim does) goes before one that has shown more (the session's frame
// in progress), and among those the one farthest ahead of the stream (the
// highest id, possibly the newcomer itself).  With none unproven, the oldest
// goes: it has waited longest and most likely lost a fragment.
bool Reassembler::makeRoom(std::uint32_t frameId) {
  while (frames_.size() >= params_.maxInFlight) {
    auto victim = frames_.end();
    for (auto it = frames_.begin(); it != frames_.end(); ++it) {
      if (it->second.shown() == 1) victim = it;  // ascending ids: the highest wins
    }
    if (victim != frames_.end() && frameId > victim->first) {
      ++dropped_[static_cast<std::size_t>(FrameDrop::Evicted)];
      finish(frameId);
      return false;
    }
    drop(victim != frames_.end() ? victim : frames_.begin(), FrameDrop::Evicted);
  }
  return true;
}

std::vector<std::uint8_t> Reassembler::assemble(Partial& p) {
  std::vector<std::uint8_t> out(p.totalBytes, 0);
  for (const Piece& piece : p.pieces) {  // decode() has checked offset + size <= totalBytes
    std::memcpy(out.data() + piece.offset, piece.bytes.data(), piece.bytes.size());
  }
  return out;
}

template <typename P>
std::map<std::uint32_t, Reassembler::Partial>::iterator Reassembler::entry(const P& f,
                                                                           std::int64_t now_ns) {
  expire(now_ns);
  if (finished(f.frameId)) {
    ++(std::is_same_v<P, Parity> ? parityUnneeded_ : stale_);
    return frames_.end();
  }
  highestSeen_ = std::max<std::uint64_t>(highestSeen_, std::uint64_t{f.frameId} + 1);
  auto it = frames_.find(f.frameId);
  if (it == frames_.end()) {
    if (!makeRoom(f.frameId)) return frames_.end();
    Partial p;
    p.count = f.count;
    p.totalBytes = f.totalBytes;
    p.crc = f.frameCrc;
    p.capture_ns = f.capture_ns;
    p.firstSeen_ns = p.lastSeen_ns = now_ns;
    p.have.assign(f.count, false);
    it = frames_.emplace(f.frameId, std::move(p)).first;
  }
  const Partial& p = it->second;
  if (p.count != f.count || p.totalBytes != f.totalBytes || p.crc != f.frameCrc ||
      p.capture_ns != f.capture_ns) {
    drop(it, FrameDrop::Inconsistent);
    return frames_.end();
  }
  return it;
}

std::vector<FrameItem> Reassembler::add(const Fragment& f, std::int64_t now_ns) {
  auto it = entry(f, now_ns);
  if (it == frames_.end()) return takeReady();
  Partial& p = it->second;
  if (p.have[f.index]) {
    ++duplicates_;
    return takeReady();
  }
  // A frame's fragments partition it: more bytes than it has are overlaps no
  // sender makes (and would let one frame hold count x 1308 bytes).
  if (p.bytes + f.data.size() > p.totalBytes) {
    drop(it, FrameDrop::Inconsistent);
    return takeReady();
  }
  p.lastSeen_ns = now_ns;
  p.pieces.push_back({f.index, f.offset, std::vector<std::uint8_t>(f.data.begin(), f.data.end())});
  p.bytes += f.data.size();
  p.have[f.index] = true;
  if (p.blockSize != 0 && !rebuild(p, f.index / p.blockSize)) {
    drop(it, FrameDrop::Inconsistent);
    return takeReady();
  }
  completeIfWhole(it, now_ns);
  return takeReady();
}

std::vector<FrameItem> Reassembler::add(const Parity& q, std::int64_t now_ns) {
  auto it = entry(q, now_ns);
  if (it == frames_.end()) return takeReady();
  Partial& p = it->second;
  // decode() has checked the shard against the frame; the frame's shards must
  // agree on the blocks and on each block's parity count.
  auto block = p.parity.find(q.block);
  if ((p.blockSize != 0 && p.blockSize != q.blockSize) ||
      (block != p.parity.end() && block->second.size() != q.parityCount)) {
    drop(it, FrameDrop::Inconsistent);
    return takeReady();
  }
  p.blockSize = q.blockSize;
  if (block == p.parity.end()) {
    block = p.parity.emplace(q.block, std::vector<std::vector<std::uint8_t>>(q.parityCount)).first;
  }
  std::vector<std::uint8_t>& shard = block->second[q.index];
  if (!shard.empty()) {
    ++duplicates_;
    return takeReady();
  }
  p.lastSeen_ns = now_ns;
  shard.assign(q.data.begin(), q.data.end());
  p.parityBytes += shard.size();
  ++p.parityShards;
  ++parityShards_;
  if (!rebuild(p, q.block)) {
    drop(it, FrameDrop::Inconsistent);
    return takeReady();
  }
  completeIfWhole(it, now_ns);
  return takeReady();
}

bool Reassembler::rebuild(Partial& p, std::size_t block) {
  const auto parity = p.parity.find(static_cast<std::uint16_t>(block));
  if (parity == p.parity.end()) return true;
  const std::size_t first = block * p.blockSize;
  const std::size_t k = std::min<std::size_t>(p.blockSize, p.count - first);
  std::size_t present = 0, lost = 0;
  for (std::size_t i = 0; i < k; ++i) (p.have[first + i] ? present : lost) += 1;
  for (const auto& shard : parity->second) present += shard.empty() ? 0 : 1;
  if (lost == 0 || present < k) return true;
  const std::size_t length = shardBytes(p.totalBytes, p.blockSize, block);
  std::vector<std::vector<std::uint8_t>> data(k);
  for (const Piece& piece : p.pieces) {
    if (piece.index < first || piece.index >= first + k) continue;
    // A fragment longer than its block's shards is not of this layout.
    if (piece.bytes.size() > length) return false;
    std::vector<std::uint8_t>& d = data[piece.index - first];
    d.assign(length, 0);
    std::copy(piece.bytes.begin(), piece.bytes.end(), d.begin());
  }
  if (!rebuildBlock(data, parity->second, length)) return false;
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t index = first + i;
    if (p.have[index]) continue;
    const std::size_t offset = index * kMaxFragmentData;
    const std::size_t size = std::min<std::size_t>(kMaxFragmentData, p.totalBytes - offset);
    if (offset >= p.totalBytes || p.bytes + size > p.totalBytes) return false;
    data[i].resize(size);
    p.pieces.push_back({static_cast<std::uint16_t>(index), static_cast<std::uint32_t>(offset),
                        std::move(data[i])});
    p.bytes += size;
    p.have[index] = true;
    ++rebuilt_;
  }
  return true;
}

void Reassembler::completeIfWhole(std::map<std::uint32_t, Partial>::iterator it,
                                  std::int64_t now_ns) {
  Partial& p = it->second;
  if (p.pieces.size() < p.count) return;
  // Every fragment is in: the CRC decides.  Overlapping or short fragments
  // leave a hole the CRC sees.
  std::vector<std::uint8_t> bytes = assemble(p);
  if (crc32(bytes) != p.crc) {
    drop(it, FrameDrop::BadCrc);
    return;
  }
  const std::uint32_t frameId = it->first;
  held_[frameId] = Held{FrameItem{frameId, p.capture_ns, std::move(bytes), {}}, now_ns};
  finish(frameId);
  frames_.erase(it);
  // Without a hold, older frames still in flight are given up at once (with a
  // newer one complete, they most likely lack a fragment).
  if (params_.hold_ns <= 0 || held_.size() >= params_.maxInFlight) {
    while (!frames_.empty() && frames_.begin()->first < frameId) {
      drop(frames_.begin(), FrameDrop::Evicted);
    }
  }
  release();
}

void Reassembler::release() {
  while (!held_.empty() &&
         (frames_.empty() || frames_.begin()->first > held_.begin()->first)) {
    auto first = held_.begin();
    lastHandedOn_ = first->first;
    ++completed_;
    ready_.push_back(std::move(first->second.frame));
    held_.erase(first);
    // In flight and older than what was handed on: it can no longer go on in order.
    while (!frames_.empty() && frames_.begin()->first < *lastHandedOn_) {
      drop(frames_.begin(), FrameDrop::Evicted);
    }
  }
}

std::vector<FrameItem> Reassembler::takeReady() {
  std::vector<FrameItem> out;
  out.swap(ready_);
  return out;
}

std::vector<Reassembler::Incomplete> Reassembler::incomplete() const {
  std::vector<Incomplete> out;
  std::size_t unseen = 0;
  // Ids from the next expected up to the highest seen: in flight, or unseen.
  const std::uint64_t from = std::max<std::uint64_t>(
      nextExpected(), highestSeen_ > 2 * params_.maxInFlight ? highestSeen_ - 2 * params_.maxInFlight
                                                             : 0);
  for (std::uint64_t id = from; id < highestSeen_; ++id) {
    const auto frameId = static_cast<std::uint32_t>(id);
    const auto it = frames_.find(frameId);
    if (it != frames_.end()) {
      Incomplete i;
      i.frameId = frameId;
      i.firstSeen_ns = it->second.firstSeen_ns;
      i.lastSeen_ns = it->second.lastSeen_ns;
      const Partial& p = it->second;
      for (std::size_t k = 0; k < p.have.size(); ++k) {
        if (!p.have[k]) {
          i.missing.push_back(static_cast<std::uint16_t>(k));
        } else {
          i.highestIndex = static_cast<std::uint16_t>(k);
        }
      }
      if (p.blockSize != 0) {  // parity comes after all the fragments
        i.parity = true;
        i.highestIndex = static_cast<std::uint16_t>(p.count - 1);
        i.missing = askable(p, i.missing);
      }
      out.push_back(std::move(i));
    } else if (!finished(frameId) && unseen < params_.maxInFlight) {
      ++unseen;
      Incomplete i;
      i.frameId = frameId;
      i.known = false;
      out.push_back(std::move(i));
    }
  }
  return out;
}

void Reassembler::expire(std::int64_t now_ns) {
  for (auto it = frames_.begin(); it != frames_.end();) {
    auto next = std::next(it);
    if (now_ns - it->second.firstSeen_ns > params_.timeout_ns) drop(it, FrameDrop::Timeout);
    it = next;
  }
  // A complete frame that has waited long enough: what is older goes.
  if (!held_.empty() && now_ns - held_.begin()->second.since_ns >= params_.hold_ns) {
    const std::uint32_t waiting = held_.begin()->first;
    while (!frames_.empty() && frames_.begin()->first < waiting) {
      drop(frames_.begin(), FrameDrop::Evicted);
    }
  }
  release();
}

void Reassembler::flush() {
  while (!frames_.empty()) drop(frames_.begin(), FrameDrop::Timeout);
  release();
}

}  // namespace microsnap::net
