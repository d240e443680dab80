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
#include "app/simulation/truth_scorer.h"
#include "app/pipeline/target_plan.h"

namespace microsnap::app {

// The pipeline's parameters a script sets: its seed and its `param` lines.
// Throws ScriptError (naming the line) for a param it cannot apply.
PipelineParams pipelineParamsOf(const HeadlessScript& script);

// The script's `target` lines, each from its time on.
TargetPlan targetPlanOf(const HeadlessScript& script);
TargetPlan targetPlanOf(const std::vector<TargetSelection>& targets);

// Runs the script; calls onFrame after every delivered frame.  Throws
// ScriptError for a param line it cannot apply; std::runtime_error when the
// panorama cannot be read.
// With `recordDir`, the stream is also written there as a recording in the
// EuRoC layout, with the virtual camera's truth at every frame as its ground
// truth (RecordingError when it cannot be written, or the folder holds one).
// `atEnd` sees the pipeline as the run leaves it (its graph and keyframes, to save them as a map).
ExperimentSummary runExperiment(const HeadlessScript& script,
                                const std::function<void(const FrameRecord&)>& onFrame = {},
                                const std::string& recordDir = {},
                                const std::function<void(const Pipeline&)>& atEnd = {});

// One JSON object on one line.
std::string frameJson(const FrameRecord& f);
std::string summaryJson(const HeadlessScript& script, const ExperimentSummary& s);

}  // namespace microsnap::app
