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

std::optional<FrameItem> Reassembler::add(const Fragment& f, std::int64_t now_ns) {
  expire(now_ns);
  if (finished(f.frameId)) {
    ++stale_;
    return {};
  }
  highestSeen_ = std::max<std::uint64_t>(highestSeen_, std::uint64_t{f.frameId} + 1);
  auto it = frames_.find(f.frameId);
  if (it == frames_.end()) {
    // Room for a new frame: the oldest incomplete one makes way.
    while (frames_.size() >= params_.maxInFlight) drop(frames_.begin(), FrameDrop::Evicted);
    Partial p;
    p.count = f.count;
    p.totalBytes = f.totalBytes;
    p.crc = f.frameCrc;
    p.capture_ns = f.capture_ns;
    p.firstSeen_ns = now_ns;
    p.bytes.assign(f.totalBytes, 0);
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
  // decode() has checked offset + size <= totalBytes.
  std::memcpy(p.bytes.data() + f.offset, f.data.data(), f.data.size());
  p.have[f.index] = true;
  if (++p.fragments < p.count) return {};

  // Every fragment is in: the CRC decides.  Overlapping or short fragments
  // leave a hole the CRC sees.
  if (crc32(p.bytes) != p.crc) {
    drop(it, FrameDrop::BadCrc);
    return {};
  }
  FrameItem out{f.frameId, p.capture_ns, std::move(p.bytes), {}};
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
