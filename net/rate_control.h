// The sender's answer to the receiver's reports (Report): how much parity to
// send with each frame, and how far below its configured JPEG quality and
// frame rate the stream goes while the link loses or queues.  Pure: fed the
// reports and their arrival times, it keeps no clock and no thread.
//
// Loss is the reports' loss before repair (sequence gaps over datagrams
// expected, between two reports), smoothed; delay is their queueing delay.
// - Parity (adaptive): none below 0.5% loss, else 2 x loss + 5% of a block's
//   fragments, 10% to 60%: a block then survives its own loss with margin,
//   and what it cannot rebuild the Nacks fetch.  Before the first measure,
//   kStartParity.
// - Quality, then rate: a second of loss above 10% or delay above 100 ms
//   lowers the JPEG quality one step (15 points, down to 4 steps); at the
//   lowest quality, delay above 100 ms or loss above 25% halves, then thirds,
//   the frame rate.  Three seconds below 3% loss and 25 ms undo one step.
#pragma once

#include <cstdint>
#include <optional>

#include "net/protocol.h"

namespace microsnap::net {

struct RateState {
  double loss = 0;       // smoothed fraction of datagrams lost before repair
  double delay_ms = 0;   // smoothed queueing delay
  double parity = 0;     // parity shards per fragment sent now (0: none)
  int qualityStep = 0;   // 0: the configured JPEG quality; see qualityAt
  int rateDivisor = 1;   // every rateDivisor-th frame is sent
  std::uint64_t reports = 0, changes = 0;
};

class RateControl {
 public:
  enum class Fec { Adaptive, Off, Fixed };
  struct Params {
    Fec fec = Fec::Adaptive;
    double fixedParity = 0;  // Fec::Fixed: 0..1
    bool adaptRate = true;   // quality and frame rate follow the reports
  };
  static constexpr int kQualitySteps = 4;
  static constexpr int kMaxRateDivisor = 3;
  static constexpr double kStartParity = 0.10;
  // The JPEG quality `step` steps below `base` (15 points a step, at least 20).
  static int qualityAt(int base, int step);

  RateControl() : RateControl(Params()) {}
  explicit RateControl(Params p);
  void onReport(const Report& r, std::int64_t now_ns);
  [[nodiscard]] const RateState& state() const { return state_; }
  [[nodiscard]] const Params& params() const { return params_; }

 private:
  void adapt(std::int64_t now_ns);
  Params params_;
  RateState state_;
  std::optional<Report> last_;  // the report loss is measured from
  bool measured_ = false;
  std::int64_t lastChange_ns_ = 0, goodSince_ns_ = -1;
};

}  // namespace microsnap::net
