#include "app/cli/link_options.h"

#include <cmath>
#include <cstdio>

namespace microsnap::app {

net::RateControl::Params fecOption(const Options& o, const std::string& command) {
  net::RateControl::Params p;
  const std::string fec = o.text("fec", "auto");
  if (fec == "auto") return p;
  if (fec == "off") {
    p.fec = net::RateControl::Fec::Off;
    return p;
  }
  // At most three digits and a '%': no longer text reaches the number's parser.
  int percent = 0;
  char sign = 0, extra = 0;
  if (fec.size() < 2 || fec.size() > 4 || fec.find_first_not_of("0123456789%") != std::string::npos ||
      std::sscanf(fec.c_str(), "%d%c%c", &percent, &sign, &extra) != 2 || sign != '%' ||
      percent < 1 || percent > 100) {
    std::string shown = fec.substr(0, 20);
    if (fec.size() > 20) shown += "...";
    throw UsageError(command + ": --fec expects auto, off or a share of each block's fragments "
                     "N% (1..100), got '" + shown + "'");
  }
  p.fec = net::RateControl::Fec::Fixed;
  p.fixedParity = percent / 100.0;
  return p;
}

std::string fecText(const net::RateControl::Params& p) {
  switch (p.fec) {
    case net::RateControl::Fec::Adaptive:
      return "auto";
    case net::RateControl::Fec::Off:
      return "off";
    case net::RateControl::Fec::Fixed:
      break;
  }
  return std::to_string(static_cast<int>(std::lround(p.fixedParity * 100))) + "%";
}

}  // namespace microsnap::app
