// The text of `microsnap help`: the commands and their options, and the
// parameters, generated from the parameter tables.
#pragma once

#include <string>

namespace microsnap::app {

// The commands and options; with `parameters`, every parameter after them
// (PipelineParams::set's names, values, defaults and help).  A mistake prints
// it without: the list is long, and `microsnap help params` prints it alone.
std::string usage(bool parameters);

}  // namespace microsnap::app
