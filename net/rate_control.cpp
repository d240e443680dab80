#include "net/rate_control.h"

#include <algorithm>

namespace microsnap::net {

namespace {
constexpr std::uint32_t kMinDatagramsMeasured = 20;  // fewer: wait for the next report
constexpr double kSmoothing = 0.5;                   // weight of the newest interval
constexpr double kLossy = 0.10, kVeryLossy = 0.25, kClear = 0.03;
constexpr double kQueued_ms = 100, kClear_ms = 25;
constexpr std::int64_t kStepDown_ns = 1'000'000'000, kStepUp_ns = 3'000'000'000;
}  // namespace

int RateControl::qualityAt(int base, int step) {
  return std::max(std::min(base, 20), base - 15 * std::clamp(step, 0, kQualitySteps));
}

RateControl::RateControl(Params p) : params_(p) {
  params_.fixedParity = std::clamp(params_.fixedParity, 0.0, 1.0);
  if (params_.fec == Fec::Fixed) state_.parity = params_.fixedParity;
  // Adaptive: the first frames, before any report has measured the link, go
  // with a little parity (on a clean link the first measure, 0.2 s in, removes it).
  if (params_.fec == Fec::Adaptive) state_.parity = kStartParity;
}

void RateControl::onReport(const Report& r, std::int64_t now_ns) {
  ++state_.reports;
  // Counts run from the session's start; a report behind the last (reordered,
  // or of a receiver that restarted) starts the measure over.
  if (!last_ || r.expected < last_->expected || r.gaps < last_->gaps) {
    last_ = r;
    return;
  }
  const std::uint32_t expected = r.expected - last_->expected;
  if (expected < kMinDatagramsMeasured) return;
  const double loss =
      std::min(1.0, static_cast<double>(r.gaps - last_->gaps) / static_cast<double>(expected));
  const double delay_ms = static_cast<double>(r.delay_us) * 1e-3;
  last_ = r;
  state_.loss = measured_ ? (1 - kSmoothing) * state_.loss + kSmoothing * loss : loss;
  state_.delay_ms = measured_ ? (1 - kSmoothing) * state_.delay_ms + kSmoothing * delay_ms : delay_ms;
  measured_ = true;
  adapt(now_ns);
}

void RateControl::adapt(std::int64_t now_ns) {
  // The reports' clock is the receiver's: one that went back (a receiver that
  // restarted) restarts the waits instead of making them negative.
  if (now_ns < lastChange_ns_ || (goodSince_ns_ >= 0 && now_ns < goodSince_ns_)) {
    lastChange_ns_ = now_ns;
    goodSince_ns_ = -1;
  }
  if (params_.fec == Fec::Adaptive) {
    state_.parity = state_.loss < 0.005 ? 0.0 : std::clamp(2 * state_.loss + 0.05, 0.10, 0.60);
  }
  if (!params_.adaptRate) return;
  const bool lossy = state_.loss > kLossy, queued = state_.delay_ms > kQueued_ms;
  const bool clear = state_.loss < kClear && state_.delay_ms < kClear_ms;
  if (!clear) {
    goodSince_ns_ = -1;
  } else if (goodSince_ns_ < 0) {
    goodSince_ns_ = now_ns;
  }
  const auto changed = [&] {
    ++state_.changes;
    lastChange_ns_ = now_ns;
  };
  if ((lossy || queued) && (state_.changes == 0 || now_ns - lastChange_ns_ >= kStepDown_ns)) {
    if (state_.qualityStep < kQualitySteps) {
      ++state_.qualityStep;
      changed();
    } else if ((queued || state_.loss > kVeryLossy) && state_.rateDivisor < kMaxRateDivisor) {
      ++state_.rateDivisor;
      changed();
    }
  } else if (clear && now_ns - goodSince_ns_ >= kStepUp_ns && now_ns - lastChange_ns_ >= kStepUp_ns &&
             (state_.rateDivisor > 1 || state_.qualityStep > 0)) {
    if (state_.rateDivisor > 1) {
      --state_.rateDivisor;
    } else {
      --state_.qualityStep;
    }
    changed();
    goodSince_ns_ = now_ns;
  }
}

}  // namespace microsnap::net
