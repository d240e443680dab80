// The Route panel: hops and length, which way to turn, and the route length
// over the recent frames.
#include <cmath>

#include "ui/panels.h"
#include "ui/plot_scale.h"

namespace microsnap::ui {

void routePanel(const ViewSnapshot& s) {
  ImGui::SetNextWindowPos(ImVec2(10, 490), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(520, 250), ImGuiCond_FirstUseEver);
  ImGui::Begin("Route");
  const RouteView& r = s.route;
  if (!r.targetSet) {
    ImGui::TextWrapped("No target: click a node in the Graph panel.");
  } else if (!r.reachable) {
    ImGui::TextColored(ImVec4(1, 0.35f, 0.35f, 1), "Target %d is UNREACHABLE from this view.",
                       r.target);
  } else {
    ImGui::Text("to node %d: %zu hops, length %.1f deg", r.target, r.path.size() - 1, r.length_deg);
    ImGui::Text("turn %s %.1f deg, %s %.1f deg", r.dyaw_deg >= 0 ? "left" : "right",
                std::abs(r.dyaw_deg), r.dpitch_deg >= 0 ? "up" : "down", std::abs(r.dpitch_deg));
    // The arrow: which way to turn, on screen (yaw left is -x, pitch up is -y).
    const ImVec2 c = ImGui::GetCursorScreenPos();
    const ImVec2 centre(c.x + 40, c.y + 40);
    const float angle =
        std::atan2(static_cast<float>(-r.dpitch_deg), static_cast<float>(-r.dyaw_deg));
    const ImVec2 tip(centre.x + 32 * std::cos(angle), centre.y + 32 * std::sin(angle));
    ImDrawList* dl = ImGui::GetWindowDrawList();
    dl->AddCircle(centre, 36, IM_COL32(90, 90, 100, 255), 32);
    dl->AddLine(centre, tip, IM_COL32(255, 120, 40, 255), 4.0f);
    const float head = 10;
    dl->AddTriangleFilled(
        tip, ImVec2(tip.x - head * std::cos(angle - 0.5f), tip.y - head * std::sin(angle - 0.5f)),
        ImVec2(tip.x - head * std::cos(angle + 0.5f), tip.y - head * std::sin(angle + 0.5f)),
        IM_COL32(255, 120, 40, 255));
    ImGui::Dummy(ImVec2(80, 80));
  }
  if (!s.routeLength_deg.empty()) {
    ImGui::PlotLines("route length", s.routeLength_deg.data(),
                     static_cast<int>(s.routeLength_deg.size()), 0, "deg, last 300 frames", 0.0f,
                     plotTop(s.routeLength_deg, 10.0f), plotSize(70));
  }
  ImGui::End();
}

}  // namespace microsnap::ui
