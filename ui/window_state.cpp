// The state JSON of `--state FILE`: the numbers of the snapshot on show and
// what the window did with them.
#include <fstream>
#include <string>

#include "ui/panels.h"

namespace microsnap::ui {

void writeState(const std::string& path, const ViewSnapshot& s, const UiState& ui,
                const WindowOptions& o, const std::string& screenshot) {
  std::ofstream out(path);
  out << "{\"frame\": " << s.frame << ", \"nodes\": " << s.nodes.size()
      << ", \"clicked_node\": " << ui.clickedNode << ", \"target\": " << s.route.target
      << ", \"route_reachable\": " << (s.route.reachable ? "true" : "false")
      << ", \"route_hops\": " << (s.route.path.empty() ? 0 : s.route.path.size() - 1)
      << ", \"route_drawn\": " << (ui.routeDrawn ? "true" : "false")
      << ", \"route_dyaw_deg\": " << s.route.dyaw_deg
      << ", \"route_dpitch_deg\": " << s.route.dpitch_deg;
  if (o.clickBearing_deg) {
    out << ", \"click_bearing_deg\": [" << o.clickBearing_deg->first << ", "
        << o.clickBearing_deg->second << "]";
  }
  out << ", \"screenshot\": \"" << screenshot << "\"}\n";
}

}  // namespace microsnap::ui
