#include "net/reassembler.h"

#include <algorithm>
#include <cstring>
#include <numeric>

namespace microsnap::net {

namespace {
constexpr std::size_t kRememberFinished = 256;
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
  for (const auto& [id, p] : frames_) n += p.bytes;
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
      if (it->second.pieces.size() == 1) victim = it;  // ascending ids: the highest wins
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

std::optional<FrameItem> Reassembler::add(const Fragment& f, std::int64_t now_ns) {
  expire(now_ns);
  if (finished(f.frameId)) {
    ++stale_;
    return {};
  }
  highestSeen_ = std::max<std::uint64_t>(highestSeen_, std::uint64_t{f.frameId} + 1);
  auto it = frames_.find(f.frameId);
  if (it == frames_.end()) {
    if (!makeRoom(f.frameId)) return {};
    Partial p;
    p.count = f.count;
    p.totalBytes = f.totalBytes;
    p.crc = f.frameCrc;
    p.capture_ns = f.capture_ns;
    p.firstSeen_ns = p.lastSeen_ns = now_ns;
    p.have.assign(f.count, false);
    it = frames_.emplace(f.frameId, std::move(p)).first;
  }
  Partial& p = it->second;
  if (p.count != f.count || p.totalBytes != f.totalBytes || p.crc != f.frameCrc ||
      p.capture_ns != f.capture_ns) {
    drop(it, FrameDrop::Inconsistent);
    return {};
  }
  if (p.have[f.index]) {
    ++duplicates_;
    return {};
  }
  // A frame's fragments partition it: more bytes than it has are overlaps no
  // sender makes (and would let one frame hold count x 1308 bytes).
  if (p.bytes + f.data.size() > p.totalBytes) {
    drop(it, FrameDrop::Inconsistent);
    return {};
  }
  p.lastSeen_ns = now_ns;
  p.pieces.push_back({f.offset, std::vector<std::uint8_t>(f.data.begin(), f.data.end())});
  p.bytes += f.data.size();
  p.have[f.index] = true;
  if (p.pieces.size() < p.count) return {};

  // Every fragment is in: the CRC decides.  Overlapping or short fragments
  // leave a hole the CRC sees.
  std::vector<std::uint8_t> bytes = assemble(p);
  if (crc32(bytes) != p.crc) {
    drop(it, FrameDrop::BadCrc);
    return {};
  }
  FrameItem out{f.frameId, p.capture_ns, std::move(bytes), {}};
  finish(f.frameId);
  frames_.erase(it);
  lastHandedOn_ = f.frameId;
  ++completed_;
  // Older frames still in flight can no longer be handed on in order (and
  // with a newer one complete, they are most likely missing a fragment).
  while (!frames_.empty() && frames_.begin()->first < f.frameId) {
    drop(frames_.begin(), FrameDrop::Evicted);
  }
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
      for (std::size_t k = 0; k < it->second.have.size(); ++k) {
        if (!it->second.have[k]) {
          i.missing.push_back(static_cast<std::uint16_t>(k));
        } else {
          i.highestIndex = static_cast<std::uint16_t>(k);
        }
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
}

void Reassembler::flush() {
  while (!frames_.empty()) drop(frames_.begin(), FrameDrop::Timeout);
}

}  // namespace microsnap::net
