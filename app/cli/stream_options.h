// Options shared by `microsnap live` and `microsnap replay`: the pipeline's
// parameters and the route's target.
#pragma once

#include <set>
#include <string>

#include "app/cli/cli.h"
#include "ui/window.h"
#include "app/pipeline/pipeline.h"
#include "app/simulation/script.h"
#include "app/stream/stream_processor.h"

namespace microsnap::app {

// --params-from SCRIPT (a headless script's seed and param lines), --param
// NAME=VALUE[,NAME=VALUE...], --seed N, --target AZ,EL, --target-node ID.
extern const std::set<std::string> kStreamOptions;
PipelineParams streamParamsFrom(const Options& o);
TargetPlan targetFrom(const Options& o);

// The help text of those options.
extern const char* const kStreamOptionsHelp;

// The window options of `--screenshot FILE --after-frames N --click-bearing AZ,EL
// --state FILE` (and their names, for Options).
extern const std::vector<std::string> kUiOptionNames;
ui::WindowOptions windowOptionsFrom(const Options& o);

}  // namespace microsnap::app
