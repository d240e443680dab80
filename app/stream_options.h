// Options shared by `microsnap live` and `microsnap replay`: the pipeline's
// parameters and the route's target.
#pragma once

#include <set>
#include <string>

#include "app/cli.h"
#include "app/pipeline.h"
#include "app/script.h"
#include "app/stream_processor.h"

namespace microsnap::app {

// --params-from SCRIPT (a headless script's seed and param lines), --param
// NAME=VALUE[,NAME=VALUE...], --seed N, --target AZ,EL, --target-node ID.
extern const std::set<std::string> kStreamOptions;
PipelineParams streamParamsFrom(const Options& o);
TargetPlan targetFrom(const Options& o);

// The help text of those options.
extern const char* const kStreamOptionsHelp;

}  // namespace microsnap::app
