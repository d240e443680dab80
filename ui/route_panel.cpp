// The Route panel: hops and length, which way to turn (words and an arrow,
// both from routeGuidance), and the route length over the recent frames with
// its scale in degrees.
#include <cmath>
#include <cstdio>

#include "ui/panels.h"
#include "ui/plot_scale.h"

namespace microsnap::ui {

namespace {

constexpr ImU32 kArrowColour = IM_COL32(255, 120, 40, 255);

// The arrow in a circle, pointing along `g`'s unit vector (screen: +x right, +y down).
void turnArrow(const RouteGuidance& g) {
  constexpr float kRadius_px = 36, kShaft_px = 32, kHead_px = 10;
  const ImVec2 c = ImGui::GetCursorScreenPos();
  const ImVec2 centre(c.x + 40, c.y + 40);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddCircle(centre, kRadius_px, IM_COL32(90, 90, 100, 255), 32);
  if (g.arrowX != 0 || g.arrowY != 0) {
    const float angle = std::atan2(g.arrowY, g.arrowX);
    const ImVec2 tip(centre.x + kShaft_px * g.arrowX, centre.y + kShaft_px * g.arrowY);
    dl->AddLine(centre, tip, kArrowColour, 4.0f);
    dl->AddTriangleFilled(tip,
                          ImVec2(tip.x - kHead_px * std::cos(angle - 0.5f),
                                 tip.y - kHead_px * std::sin(angle - 0.5f)),
                          ImVec2(tip.x - kHead_px * std::cos(angle + 0.5f),
                                 tip.y - kHead_px * std::sin(angle + 0.5f)),
                          kArrowColour);
  }
  ImGui::Dummy(ImVec2(80, 80));
}

// The route length over the recent frames, its y range written beside it.
float lengthPlot(const std::vector<float>& length_deg) {
  const float top_deg = plotTop(length_deg, 10.0f);
  const ImVec2 size = plotSize(70);
  ImGui::PlotLines("##route length", length_deg.data(), static_cast<int>(length_deg.size()), 0,
                   "route length, last 300 frames", 0.0f, top_deg, size);
  const ImVec2 plotMin = ImGui::GetItemRectMin(), plotMax = ImGui::GetItemRectMax();
  const float x = plotMax.x + 6, line = ImGui::GetTextLineHeight();
  char top[32];
  std::snprintf(top, sizeof top, "%.0f deg", top_deg);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImU32 text = ImGui::GetColorU32(ImGuiCol_Text);
  dl->AddText(ImVec2(x, plotMin.y), text, top);
  dl->AddText(ImVec2(x, plotMax.y - line), text, "0 deg");
  return top_deg;
}

}  // namespace

void routePanel(const ViewSnapshot& s, UiState& ui) {
  ImGui::SetNextWindowPos(ImVec2(10, 490), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(520, 250), ImGuiCond_FirstUseEver);
  ImGui::Begin("Route");
  const RouteView& r = s.route;
  ui.routeShown = {};
  // Where the view stands in the map, wrapped: the reason a camera is lost is long.
  ImGui::PushStyleColor(ImGuiCol_Text, s.localization == "localized" ? ImVec4(0.45f, 0.9f, 0.45f, 1)
                                                                     : ImVec4(1, 0.78f, 0.16f, 1));
  ImGui::TextWrapped("%s", s.localizationLine.c_str());
  ImGui::PopStyleColor();
  if (!r.targetSet) {
    ImGui::TextWrapped("No target: click a node in the Graph panel.");
  } else if (!r.reachable) {
    ImGui::TextColored(ImVec4(1, 0.35f, 0.35f, 1), "Target %d is UNREACHABLE from this view.",
                       r.target);
    if (!r.why.empty()) ImGui::TextWrapped("Why: %s.", r.why.c_str());
  } else {
    const RouteGuidance g = routeGuidance(r.dyaw_deg, r.dpitch_deg);
    ImGui::Text("to node %d: %zu hops, length %.1f deg", r.target, r.path.size() - 1, r.length_deg);
    ImGui::TextUnformatted(g.text.c_str());
    if (r.acrossGap) {
      ImGui::SameLine();
      ImGui::TextColored(ImVec4(1, 0.78f, 0.16f, 1), "(no node in view: from the last seen, by the gyro)");
    }
    ui.routeShown.doors = doorsLine(r.doors);
    if (!ui.routeShown.doors.empty()) ImGui::TextUnformatted(ui.routeShown.doors.c_str());
    turnArrow(g);
    ui.routeShown.guidance = true;
    ui.routeShown.words = g;
  }
  if (!s.routeLength_deg.empty()) ui.routeShown.plotTop_deg = lengthPlot(s.routeLength_deg);
  ImGui::End();
}

}  // namespace microsnap::ui
