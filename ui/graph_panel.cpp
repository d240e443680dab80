// The Graph panel: nodes at their bearings on an azimuth/elevation canvas,
// the arcs, the current view's outline, the route and its target.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "ui/panels.h"

namespace microsnap::ui {

namespace {

// Draws the graph; returns the node under `click` (screen) if one is near.
int nodeNear(const ViewSnapshot& s, const GraphView& g, const ImVec2& origin, const ImVec2& size,
             const ImVec2& at, float radius_px) {
  int best = -1;
  float bestD2 = radius_px * radius_px;
  for (const NodeView& n : s.nodes) {
    const ImVec2 p = g.toScreen(origin, size, g.nearestCopy(n.azimuth_deg), n.elevation_deg);
    const float dx = p.x - at.x, dy = p.y - at.y, d2 = dx * dx + dy * dy;
    if (d2 < bestD2) {
      bestD2 = d2;
      best = n.id;
    }
  }
  return best;
}

}  // namespace

void graphPanel(const ViewSnapshot& s, UiState& ui, Controls& controls,
                const std::optional<ImVec2>& scriptedClick_deg) {
  ImGui::SetNextWindowPos(ImVec2(540, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(780, 560), ImGuiCond_FirstUseEver);
  ImGui::Begin("Graph");
  GraphView& g = ui.graph;
  ImGui::Text(
      "%zu nodes, %zu arcs (%zu drawn).  Drag to pan, wheel to zoom, click a node to "
      "route to it.",
      s.nodes.size(), s.arcCount, ui.arcsDrawn);
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImVec2 size = ImGui::GetContentRegionAvail();
  size.x = std::max(size.x, 50.0f);
  size.y = std::max(size.y, 50.0f);
  if (!g.fitted && size.x > 50) {
    g.pxPerDeg = size.x / 380.0f;  // the whole circle and a little
    g.centreEl_deg = 0;
    g.fitted = true;
  }
  ImGui::InvisibleButton("canvas", size, ImGuiButtonFlags_MouseButtonLeft);
  const bool hovered = ImGui::IsItemHovered();
  ImGuiIO& io = ImGui::GetIO();
  if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 2.0f)) {
    g.centreAz_deg -= io.MouseDelta.x / g.pxPerDeg;
    g.centreEl_deg += io.MouseDelta.y / g.pxPerDeg;
  }
  if (hovered && io.MouseWheel != 0) {
    g.pxPerDeg = std::clamp(g.pxPerDeg * std::pow(1.2f, io.MouseWheel), 0.5f, 200.0f);
  }
  g.centreAz_deg = std::remainder(g.centreAz_deg, 360.0f);
  g.centreEl_deg = std::clamp(g.centreEl_deg, -90.0f, 90.0f);

  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 end(origin.x + size.x, origin.y + size.y);
  dl->PushClipRect(origin, end, true);
  dl->AddRectFilled(origin, end, IM_COL32(20, 22, 28, 255));
  // Grid every 30 degrees; the +-180 seam drawn stronger.
  for (int az = -540; az <= 540; az += 30) {
    const ImVec2 a = g.toScreen(origin, size, static_cast<float>(az), 90);
    if (a.x < origin.x || a.x > end.x) continue;
    const bool seam = (az % 360 == 180) || (az % 360 == -180);
    dl->AddLine(ImVec2(a.x, origin.y), ImVec2(a.x, end.y),
                seam ? IM_COL32(120, 60, 60, 255) : IM_COL32(45, 48, 58, 255));
    char label[16];
    const int wrapped = ((az + 540) % 360 + 360) % 360 - 180;  // in [-180, 180)
    std::snprintf(label, sizeof label, "%d", wrapped == -180 ? 180 : wrapped);
    dl->AddText(ImVec2(a.x + 3, end.y - 16), IM_COL32(120, 125, 140, 255), label);
  }
  for (int el = -90; el <= 90; el += 30) {
    const ImVec2 a = g.toScreen(origin, size, 0, static_cast<float>(el));
    dl->AddLine(ImVec2(origin.x, a.y), ImVec2(end.x, a.y),
                el == 0 ? IM_COL32(70, 74, 90, 255) : IM_COL32(45, 48, 58, 255));
    char label[16];
    std::snprintf(label, sizeof label, "%+d", el);
    dl->AddText(ImVec2(origin.x + 3, a.y - 15), IM_COL32(120, 125, 140, 255), label);
  }
  // Visible azimuth span, for culling.
  const float halfSpan = 0.5f * size.x / g.pxPerDeg + 2.0f;
  auto visible = [&](const ImVec2& p) {
    return p.x >= origin.x - 4 && p.x <= end.x + 4 && p.y >= origin.y - 4 && p.y <= end.y + 4;
  };
  auto pos = [&](int id) {
    const NodeView& n = s.nodes[static_cast<std::size_t>(id)];
    return g.toScreen(origin, size, g.nearestCopy(n.azimuth_deg), n.elevation_deg);
  };
  // Arcs: without anti-aliasing (hairlines by the thousand: AA triples the
  // triangles for nothing), and at most kArcBudget of them, sampled evenly:
  // zoomed out, a denser web shows nothing more and costs llvmpipe ~4 ms per
  // thousand lines.
  constexpr std::size_t kArcBudget = 3000;
  const ImDrawListFlags flags = dl->Flags;
  dl->Flags &= ~(ImDrawListFlags_AntiAliasedLines | ImDrawListFlags_AntiAliasedFill);
  const std::size_t stride = (s.arcs.size() + kArcBudget - 1) / kArcBudget;  // spans them all
  std::size_t drawn = 0;
  for (std::size_t i = 0; i < s.arcs.size() && drawn < kArcBudget;
       i += std::max<std::size_t>(1, stride)) {
    const ImVec2 pa = pos(s.arcs[i].first), pb = pos(s.arcs[i].second);
    if (!visible(pa) && !visible(pb)) continue;
    if (std::abs(pa.x - pb.x) > 180.0f * g.pxPerDeg) continue;  // across the seam: skip
    dl->AddLine(pa, pb, IM_COL32(90, 110, 140, 60));
    ++drawn;
  }
  ui.arcsDrawn = drawn;
  // Nodes: one square each while few are in view; beyond, an occupancy grid
  // of 2-px cells drawn as one rectangle per horizontal run, so the cost is
  // bounded by the canvas, not by the graph (100k nodes stay interactive).
  const float r = std::clamp(g.pxPerDeg * 0.35f, 1.5f, 5.0f);
  constexpr std::size_t kDirectNodes = 6000;
  const ImU32 nodeColour = IM_COL32(200, 200, 210, 220);
  if (s.nodes.size() <= kDirectNodes) {
    for (const NodeView& n : s.nodes) {
      const float az = g.nearestCopy(n.azimuth_deg);
      if (std::abs(az - g.centreAz_deg) > halfSpan) continue;
      const ImVec2 p = g.toScreen(origin, size, az, n.elevation_deg);
      if (!visible(p)) continue;
      dl->AddRectFilled(ImVec2(p.x - r * 0.7f, p.y - r * 0.7f),
                        ImVec2(p.x + r * 0.7f, p.y + r * 0.7f), nodeColour);
    }
  } else {
    constexpr float kCell = 2.0f;
    const int cols = static_cast<int>(size.x / kCell) + 1,
              rows = static_cast<int>(size.y / kCell) + 1;
    std::vector<std::uint8_t> cells(static_cast<std::size_t>(cols) * rows, 0);
    for (const NodeView& n : s.nodes) {
      const float az = g.nearestCopy(n.azimuth_deg);
      const ImVec2 p = g.toScreen(origin, size, az, n.elevation_deg);
      const int cx = static_cast<int>((p.x - origin.x) / kCell),
                cy = static_cast<int>((p.y - origin.y) / kCell);
      if (cx >= 0 && cx < cols && cy >= 0 && cy < rows)
        cells[static_cast<std::size_t>(cy) * cols + cx] = 1;
    }
    for (int y = 0; y < rows; ++y) {
      const std::uint8_t* row = &cells[static_cast<std::size_t>(y) * cols];
      for (int x = 0; x < cols;) {
        if (!row[x]) {
          ++x;
          continue;
        }
        const int start = x;
        while (x < cols && row[x]) ++x;
        dl->AddRectFilled(ImVec2(origin.x + start * kCell, origin.y + y * kCell),
                          ImVec2(origin.x + x * kCell, origin.y + (y + 1) * kCell), nodeColour);
      }
    }
  }
  dl->Flags = flags;
  // The view's footprint.
  if (s.footprint.size() >= 3) {
    std::vector<ImVec2> pts;
    const float az0 = g.nearestCopy(s.footprint.front().first);
    for (const auto& [az, el] : s.footprint) {
      const float a = az + 360.0f * std::round((az0 - az) / 360.0f);
      pts.push_back(g.toScreen(origin, size, a, el));
    }
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(255, 255, 255, 200),
                    ImDrawFlags_Closed, 1.5f);
  }
  // The route and its target.
  ui.routeDrawn = false;
  if (s.route.reachable && s.route.path.size() >= 2) {
    for (std::size_t i = 1; i < s.route.path.size(); ++i) {
      const ImVec2 a = pos(s.route.path[i - 1]), b = pos(s.route.path[i]);
      if (std::abs(a.x - b.x) > 180.0f * g.pxPerDeg) continue;
      dl->AddLine(a, b, IM_COL32(255, 120, 40, 255), 3.0f);
      ui.routeDrawn = true;
    }
  }
  if (s.route.targetSet && s.route.target >= 0 &&
      static_cast<std::size_t>(s.route.target) < s.nodes.size()) {
    dl->AddCircle(pos(s.route.target), 9.0f, IM_COL32(255, 60, 60, 255), 16, 2.5f);
  }
  dl->PopClipRect();

  ui.hoveredNode = hovered ? nodeNear(s, g, origin, size, io.MousePos, 8.0f) : -1;
  if (ui.hoveredNode >= 0) {
    const NodeView& n = s.nodes[static_cast<std::size_t>(ui.hoveredNode)];
    ImGui::BeginTooltip();
    ImGui::Text("node %d", n.id);
    ImGui::Text("azimuth %.1f, elevation %.1f deg", n.azimuth_deg, n.elevation_deg);
    ImGui::Text("%d observation%s, %d arc%s", n.observations, n.observations == 1 ? "" : "s",
                n.degree, n.degree == 1 ? "" : "s");
    if (const std::uint8_t* patch = s.thumbnails.patch(n.id)) {
      if (ui.thumbnailPatch != patch) {  // patches never change: one upload per node hovered
        const cv::Mat m(Thumbnails::kSize, Thumbnails::kSize, CV_8UC1,
                        const_cast<std::uint8_t*>(patch));
        ui.thumbnail.upload(m, true);
        ui.thumbnailPatch = patch;
      }
      ImGui::Image(ui.thumbnail.id(), ImVec2(96, 96));
      ImGui::TextDisabled("where it was first seen");
    }
    ImGui::EndTooltip();
  }
  // A click without a drag picks the nearest node as the target.
  std::optional<ImVec2> click;
  if (ImGui::IsItemDeactivated() && ImGui::GetMouseDragDelta(ImGuiMouseButton_Left).x == 0 &&
      ImGui::GetMouseDragDelta(ImGuiMouseButton_Left).y == 0) {
    click = io.MousePos;
  }
  if (scriptedClick_deg) {
    click = g.toScreen(origin, size, g.nearestCopy(scriptedClick_deg->x), scriptedClick_deg->y);
  }
  if (click) {
    const int picked = nodeNear(s, g, origin, size, *click, scriptedClick_deg ? 1e6f : 10.0f);
    if (picked >= 0) {
      ui.clickedNode = picked;
      controls.requestedTarget = picked;
    }
  }
  ImGui::End();
}

}  // namespace microsnap::ui
