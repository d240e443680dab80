#include "net/sequence_gate.h"

#include <algorithm>

namespace microsnap::net {

FrameGate::Verdict FrameGate::check(std::uint32_t frameId, std::uint64_t next) {
  const std::uint64_t from = std::max(next, base_);
  if (frameId < from + kFrameWindow) {
    candidate_.reset();
    agreeing_ = 0;
    return Verdict::Accept;
  }
  if (candidate_ && frameId >= *candidate_ && frameId < std::uint64_t{*candidate_} + kFrameWindow) {
    if (++agreeing_ >= kFrameConfirm) {
      base_ = *candidate_;
      candidate_.reset();
      agreeing_ = 0;
      return Verdict::Rebase;
    }
    return Verdict::Refuse;
  }
  candidate_ = frameId;
  agreeing_ = 1;
  return Verdict::Refuse;
}

namespace {

// Whether a reading at (index, t) follows one expected next at `next` whose
// predecessor was at `last_ns` (none: anything follows).
bool follows(std::uint64_t index, std::int64_t t_ns, std::uint64_t next,
             std::optional<std::int64_t> last_ns) {
  if (index < next || index - next > kGyroWindow) return false;
  if (!last_ns) return true;
  // Unsigned: no overflow for any two i64 times.
  return t_ns > *last_ns &&
         static_cast<std::uint64_t>(t_ns) - static_cast<std::uint64_t>(*last_ns) <=
             static_cast<std::uint64_t>(kGyroStep_ns);
}

}  // namespace

GyroGate::Verdict GyroGate::check(std::uint32_t index, std::int64_t t_ns, std::uint32_t lastIndex,
                                  std::int64_t last_ns, std::uint64_t next,
                                  std::optional<std::int64_t> lastTime_ns) {
  if (follows(index, t_ns, next, lastTime_ns)) {
    candidate_.reset();
    agreeing_ = 0;
    return Verdict::Accept;
  }
  const bool agrees =
      candidate_ && follows(index, t_ns, candidate_->nextIndex, candidate_->last_ns);
  agreeing_ = agrees ? agreeing_ + 1 : 1;
  candidate_ = Candidate{std::uint64_t{lastIndex} + 1, last_ns};
  if (agreeing_ < kGyroConfirm) return Verdict::Refuse;
  candidate_.reset();
  agreeing_ = 0;
  return Verdict::Rebase;
}

}  // namespace microsnap::net
