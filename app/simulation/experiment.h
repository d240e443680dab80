// A headless experiment: the virtual camera follows a script's motion, a
// simulated gyro feeds the orientation tracker, every frame goes through the
// real JPEG decode, U-SURF, the microsnapshot stage and the route; ground truth
// from the panorama scores closures and routes.  Used by `microsnap headless`,
// the pivot demo and `microsnap bench pipeline`.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "app/pipeline/pipeline.h"
#include "app/simulation/script.h"
#include "app/pipeline/target_plan.h"

namespace microsnap::app {

struct RouteRecord {
  bool targetSet = false;
  int target = -1;
  graph::Route route;
  double trueYaw_deg = 0, truePitch_deg = 0;  // on the route's branch (yaw +-360 k)
  double error_deg = 0;                       // |net - true| as a 2-D rotation
};

struct FrameRecord {
  int frame = 0;
  double t_s = 0;
  double yawTurned_deg = 0;  // by the true motion
  double trueYaw_deg = 0, truePitch_deg = 0;
  double orientationError_deg = 0;  // the orientation estimate (gyro or vision) against the truth
  PipelineFrame pipeline;           // what the shared pipeline made of the frame
  graph::FrameReport report;        // = pipeline.report
  int nodes = 0, arcs = 0;
  int falseClosures = 0;  // in this frame: closures merging places > 1 deg apart
  int wrongTracks = 0;    // continued observations > 1 deg from their node's place
  int wrongRefinds = 0;   // short-gap re-finds > 1 deg from their node's place
  int loopClosures = 0;   // accepted closures of nodes first seen >= 180 deg of turning ago
  RouteRecord route;
  StageTimes ms;
};

struct ExpectationResult {
  Expectation expectation;
  bool passed = false;
  std::string detail;
};

struct ExperimentSummary {
  int frames = 0, droppedFrames = 0, gyroSamples = 0;
  int nodes = 0, arcs = 0;
  int closuresAccepted = 0, closuresRejected = 0, closuresImplausible = 0;
  int falseClosures = 0, loopClosures = 0, wrongTracks = 0, wrongRefinds = 0;
  double firstLoopClosureAt_deg = -1;  // yaw turned when the first loop closed
  double routeSwitchAt_deg = -1;       // yaw turned when the route jumped to the short way
  double routeErrorMean_deg = 0, routeErrorMax_deg = 0;
  int routeFrames = 0;
  // The orientation estimate (gyro or vision) against the truth, over the frames.
  double orientationErrorMean_deg = 0, orientationErrorMax_deg = 0;
  // With a gyro: its bias and scale as estimated from vision by the end.
  std::optional<graph::GyroCalibrationState> gyroCalibration;
  double heuristicScale = 1.0;
  std::string graphDigest;  // equal for equal graphs (see app/pipeline.h)
  StageTimes medianMs;
  std::vector<ExpectationResult> expectations;
  [[nodiscard]] bool passed() const;
};

// The pipeline's parameters a script sets: its seed and its `param` lines.
// Throws ScriptError (naming the line) for a param it cannot apply.
PipelineParams pipelineParamsOf(const HeadlessScript& script);

// The script's `target` lines, each from its time on.
TargetPlan targetPlanOf(const HeadlessScript& script);

// Runs the script; calls onFrame after every delivered frame.  Throws
// ScriptError for a param line it cannot apply; std::runtime_error when the
// panorama cannot be read.
ExperimentSummary runExperiment(const HeadlessScript& script,
                                const std::function<void(const FrameRecord&)>& onFrame = {});

// One JSON object on one line.
std::string frameJson(const FrameRecord& f);
std::string summaryJson(const HeadlessScript& script, const ExperimentSummary& s);

}  // namespace microsnap::app
