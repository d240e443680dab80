#include "net/replay_window.h"

namespace microsnap::net {

bool ReplayWindow::accept(std::uint32_t sequence) {
  if (!any_) {
    any_ = true;
    top_ = sequence;
    seen_.reset();
    seen_[0] = true;
    return true;
  }
  if (sequence > top_) {
    const std::uint32_t ahead = sequence - top_;
    if (ahead >= kBits) {
      seen_.reset();
    } else {
      seen_ <<= ahead;
    }
    seen_[0] = true;
    top_ = sequence;
    return true;
  }
  const std::uint32_t behind = top_ - sequence;
  if (behind >= kBits || seen_[behind]) return false;
  seen_[behind] = true;
  return true;
}

}  // namespace microsnap::net
