// The state JSON of `--state FILE`: the numbers of the snapshot on show and,
// beside them, what the panels drew for them (the route's words and arrow,
// the plot's scale, the graph's segments at the seam), and a script's truth,
// so a test can hold the one to the other.
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "ui/panels.h"

namespace microsnap::ui {

namespace {

// A JSON string literal (bytes that are not UTF-8 become U+FFFD).
std::string quoted(const std::string& text) {
  return nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void routeMembers(std::ostream& out, const ViewSnapshot& s, const UiState& ui) {
  const RouteView& r = s.route;
  out << ", \"target\": " << r.target
      << ", \"route_reachable\": " << (r.reachable ? "true" : "false")
      << ", \"route_hops\": " << (r.path.empty() ? 0 : r.path.size() - 1)
      << ", \"route_length_deg\": " << r.length_deg << ", \"route_dyaw_deg\": " << r.dyaw_deg
      << ", \"route_dpitch_deg\": " << r.dpitch_deg
      << ", \"route_across_gap\": " << (r.acrossGap ? "true" : "false")
      << ", \"route_doors\": " << r.doors << ", \"route_why\": " << quoted(r.why)
      << ", \"localization\": " << quoted(s.localization)
      << ", \"localization_line\": " << quoted(s.localizationLine);
  const RouteShown& shown = ui.routeShown;
  if (shown.guidance) {
    out << ", \"route_text\": " << quoted(shown.words.text) << ", \"route_turn\": \""
        << shown.words.turn << "\", \"route_tilt\": \"" << shown.words.tilt
        << "\", \"route_arrow\": [" << shown.words.arrowX << ", " << shown.words.arrowY << "]"
        << ", \"route_doors_text\": " << quoted(shown.doors);
  } else {
    out << ", \"route_text\": null";
  }
  out << ", \"route_plot_range_deg\": [0, " << shown.plotTop_deg << "]";
}

void graphMembers(std::ostream& out, const ViewSnapshot& s, const UiState& ui) {
  const GraphDrawn& d = ui.graphDrawn;
  out << ", \"route_drawn\": " << (d.routeSegments > 0 ? "true" : "false")
      << ", \"route_segments_drawn\": " << d.routeSegments
      << ", \"route_segments_across_seam\": " << d.routeSegmentsAcrossSeam
      << ", \"outline_copies_drawn\": " << d.outlineCopies
      << ", \"in_view_nodes\": " << s.inView.size()
      << ", \"in_view_highlighted\": " << d.inViewHighlighted << ", \"graph_span_deg\": ["
      << d.span.lo_deg << ", " << d.span.hi_deg << "], \"view_deg\": [" << s.viewAzimuth_deg << ", "
      << s.viewElevation_deg << "], \"azimuth_labels\": [";
  for (std::size_t i = 0; i < d.azimuthLabels.size(); ++i) {
    out << (i ? ", " : "") << quoted(d.azimuthLabels[i]);
  }
  out << "]";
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

// What the Benchmark panel showed: its state, the figures' lines, an error.
void benchmarkMembers(std::ostream& out, const UiState& ui) {
  const BenchmarkShown& b = ui.benchmark.shown;
  out << ", \"benchmark\": {\"state\": " << quoted(b.state) << ", \"lines\": [";
  for (std::size_t i = 0; i < b.lines.size(); ++i) out << (i ? ", " : "") << quoted(b.lines[i]);
  out << "], \"error\": " << quoted(b.error) << ", \"plots_shown\": " << b.plotsShown << "}";
}

}  // namespace

void writeState(const std::string& path, const ViewSnapshot& s, const UiState& ui,
                const WindowOptions& o, const std::string& screenshot) {
  std::ofstream out(path);
  out.precision(7);
  out << "{\"frame\": " << s.frame << ", \"processed\": " << s.processed
      << ", \"sequence\": " << s.sequence << ", \"nodes\": " << s.liveNodes
      << ", \"inactive_nodes\": " << inactiveNodes(s.nodes) << ", \"place\": " << s.place
      << ", \"places\": " << s.places << ", \"place_text\": " << quoted(ui.graphDrawn.placeText)
      << ", \"clicked_node\": " << ui.clickedNode;
  routeMembers(out, s, ui);
  graphMembers(out, s, ui);
  truthMembers(out, s);
  benchmarkMembers(out, ui);
  if (o.clickBearing_deg) {
    out << ", \"click_bearing_deg\": [" << o.clickBearing_deg->first << ", "
        << o.clickBearing_deg->second << "]";
  }
  out << ", \"screenshot\": " << quoted(screenshot) << "}\n";
}

}  // namespace microsnap::ui
