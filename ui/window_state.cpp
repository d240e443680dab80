// The state JSON of `--state FILE`: the numbers of the snapshot on show and,
// beside them, what the panels drew for them (the route's words and arrow),
// and a script's truth, so a test can hold the one to the other.
#include <fstream>
#include <ostream>
#include <string>

#include "ui/panels.h"

namespace microsnap::ui {

namespace {

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (static_cast<unsigned char>(ch) >= 0x20) out += ch;
  }
  return out + "\"";
}

void routeMembers(std::ostream& out, const ViewSnapshot& s, const UiState& ui) {
  const RouteView& r = s.route;
  out << ", \"target\": " << r.target << ", \"route_reachable\": " << (r.reachable ? "true" : "false")
      << ", \"route_hops\": " << (r.path.empty() ? 0 : r.path.size() - 1)
      << ", \"route_length_deg\": " << r.length_deg << ", \"route_dyaw_deg\": " << r.dyaw_deg
      << ", \"route_dpitch_deg\": " << r.dpitch_deg;
  const RouteShown& shown = ui.routeShown;
  if (shown.guidance) {
    out << ", \"route_text\": " << quoted(shown.words.text) << ", \"route_turn\": \""
        << shown.words.turn << "\", \"route_tilt\": \"" << shown.words.tilt
        << "\", \"route_arrow\": [" << shown.words.arrowX << ", " << shown.words.arrowY << "]";
  } else {
    out << ", \"route_text\": null";
  }
}

void truthMembers(std::ostream& out, const ViewSnapshot& s) {
  if (!s.truth) {
    out << ", \"truth\": null";
    return;
  }
  const ViewTruth& t = *s.truth;
  out << ", \"truth\": {\"true_view_deg\": [" << t.viewAzimuth_deg << ", " << t.viewElevation_deg
      << "], \"true_yaw_turned_deg\": " << t.yawTurned_deg << ", \"true_target_deg\": ";
  if (t.targetKnown) {
    out << "[" << t.targetAzimuth_deg << ", " << t.targetElevation_deg << "]}";
  } else {
    out << "null}";
  }
}

}  // namespace

void writeState(const std::string& path, const ViewSnapshot& s, const UiState& ui,
                const WindowOptions& o, const std::string& screenshot) {
  std::ofstream out(path);
  out.precision(7);
  out << "{\"frame\": " << s.frame << ", \"processed\": " << s.processed
      << ", \"sequence\": " << s.sequence << ", \"nodes\": " << s.nodes.size()
      << ", \"clicked_node\": " << ui.clickedNode;
  routeMembers(out, s, ui);
  out << ", \"route_drawn\": " << (ui.routeDrawn ? "true" : "false");
  truthMembers(out, s);
  if (o.clickBearing_deg) {
    out << ", \"click_bearing_deg\": [" << o.clickBearing_deg->first << ", "
        << o.clickBearing_deg->second << "]";
  }
  out << ", \"screenshot\": " << quoted(screenshot) << "}\n";
}

}  // namespace microsnap::ui
