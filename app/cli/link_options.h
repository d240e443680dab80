// Options of the stream's link, shared by microsnap-send and bench net:
// --fec auto|off|N% (the parity sent with each frame) and what it means.
#pragma once

#include <string>

#include "app/cli/cli.h"
#include "net/rate_control.h"

namespace microsnap::app {

// --fec: "auto" (the default: parity follows the receiver's reports), "off",
// or a fixed share of each block's fragments "N%" (1..100).  A UsageError
// naming `command` for anything else.
net::RateControl::Params fecOption(const Options& o, const std::string& command);
// The setting as --fec writes it.
std::string fecText(const net::RateControl::Params& p);

}  // namespace microsnap::app
