// The offset between a gyroscope's clock and a camera's, from what both saw:
// the gyro's rates integrated over each frame interval, shifted by a
// candidate offset, against the turn vision measured over that interval
// (the rotation between the two frames).  Per axis the integrals are fitted
// as scale * vision's turn + bias * dt (a gyro not yet calibrated); the offset
// whose fit leaves least wins, and a parabola through its neighbours refines
// it below the search step.  Two streams from separate devices (a phone's gyro
// app beside an IP camera app) have clocks that differ by tens of ms, which
// at 100 deg/s is degrees of error in every frame's orientation.
//
// Only a turn whose rate changes shows an offset: at a constant rate every
// shift integrates to the same turn.  Such input is refused, as is one that
// turned too little or whose best offset lies at the edge of the range.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "graph/orientation_tracker.h"

namespace microsnap::graph {

struct VisionInterval {
  std::int64_t from_ns = 0, to_ns = 0;  // the two frames' times, the camera's clock
  // The turn from the later frame to the earlier one as a rotation vector in
  // the camera frame (rotationVectorOf(VisionRotation::previousFromCurrent)):
  // to first order the gyro's rates integrated over the interval.
  Eigen::Vector3d turn_rad = Eigen::Vector3d::Zero();
};

struct ClockOffsetParams {
  double maxOffset_ms = 250.0;  // searched in [-max, max], at most 2000
  double step_ms = 1.0;         // the search's step, in [0.1, 50]
  double minTurn_deg = 30.0;    // vision's turn over the intervals used, summed, at least
  // The offset must show: the cost 10 steps either side of the best is at
  // least this much above it (relative), else the rate hardly changed.
  double minContrast = 0.2;
};

struct ClockOffset {
  bool ok = false;
  // The gyro's clock minus the camera's: a reading stamped t on the gyro's
  // clock was taken at t - offset on the camera's.
  double offset_ms = 0;
  // RMS per interval of what is left at the offset once each axis's
  // integral is fitted as scale * vision's turn + bias * dt.
  double residual_deg = 0;
  int intervals = 0;    // vision intervals compared (inside the gyro's span at every shift)
  double contrast = 0;  // the cost 10 steps away over the best's, less 1
  std::string why;      // when not ok
};

// At most this many vision intervals are compared (the latest): 100 s at 24
// fps, which bounds the work (about 0.2 s at the finest step).
inline constexpr std::size_t kMaxClockOffsetIntervals = 2400;

// `gyro` in time order on its own clock (non-finite or non-increasing
// samples are left out); `vision` on the camera's.  std::invalid_argument
// for parameters out of their ranges.
[[nodiscard]] ClockOffset estimateClockOffset(const std::vector<GyroSample>& gyro,
                                              const std::vector<VisionInterval>& vision,
                                              const ClockOffsetParams& p = {});

}  // namespace microsnap::graph
