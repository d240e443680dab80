// A processed frame's JSON members, written once for every mode's frame
// lines (`microsnap live|replay` and `microsnap headless`, which adds the
// script's truth beside them).
#pragma once

#include <functional>
#include <ostream>

#include "app/pipeline/pipeline.h"

namespace microsnap::app {

// "raw": ..., "persistent", "considered", "nodes", "arcs", "new", "continued",
// "refound", "closures_accepted", "closures_rejected" (of them "closures_unconfirmed"),
// "closures_pending", "closures_implausible",
// and "vision" (what it measured of the turn) and, with a gyro,
// "gyro_calibration".
void reportMembers(std::ostream& o, const PipelineFrame& f);

// ', "gyro_calibration": {"applied", "intervals", "bias_deg_s": [x, y, z],
// "scale": [x, y, z]}' (camera axes: x right, y down, z forward).
void gyroCalibrationMember(std::ostream& o, const graph::GyroCalibrationState& c);
// ", \"clock_offset\": {...}": the gyro's clock against the camera's, as
// estimated ("ok", "offset_ms", "residual_deg", "intervals", and the shift
// "applied_ms" to the readings' times) or why not.
void clockOffsetMember(std::ostream& o, const graph::ClockOffset& c, double applied_ms);

// "route": null, or the route to the frame's target: reachable or why not,
// length, net rotation, hops, settled.  `across` adds "across_gap";
// `truth` (may be empty) writes members after the net rotation.
void routeMember(std::ostream& o, const PipelineFrame& f, bool across,
                 const std::function<void(std::ostream&)>& truth = {});

// "ms": {"decode", "features", "vision", "persistence", "matching", "insertion", "route"}.
void stageTimesMember(std::ostream& o, const StageTimes& ms);

}  // namespace microsnap::app
