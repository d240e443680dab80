// The Graph panel: nodes at their bearings on an azimuth/elevation canvas,
// the arcs, the current view's outline and its nodes, the route and its
// target.  Everything is drawn at every copy (az + 360 k) the canvas shows,
// segments the short way round (graph_geometry.h), so nothing is cut at the
// +-180 seam however the canvas is panned or zoomed.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "ui/panels.h"

namespace microsnap::ui {

namespace {

constexpr ImU32 kNodeColour = IM_COL32(200, 200, 210, 220);
constexpr ImU32 kInactiveColour = IM_COL32(110, 110, 120, 140);
constexpr ImU32 kInViewColour = IM_COL32(120, 255, 230, 255);
constexpr ImU32 kRouteColour = IM_COL32(255, 120, 40, 255);
constexpr ImU32 kTargetColour = IM_COL32(255, 60, 60, 255);
constexpr ImU32 kOutlineColour = IM_COL32(255, 255, 255, 200);
constexpr ImU32 kArcColour = IM_COL32(90, 110, 140, 60);
constexpr ImU32 kLabelColour = IM_COL32(120, 125, 140, 255);

// The canvas of one frame: where it is on screen and what it shows.
struct Canvas {
  ImDrawList* dl;
  const GraphView& g;
  ImVec2 origin, size, end;
  AzSpan span;
  float elLo_deg, elHi_deg;  // the elevations shown, bottom to top

  Canvas(ImDrawList* list, const GraphView& view, ImVec2 o, ImVec2 sz)
      : dl(list), g(view), origin(o), size(sz), end(o.x + sz.x, o.y + sz.y), span(view.span(sz.x)) {
    const float half = 0.5f * sz.y / view.pxPerDeg;
    elLo_deg = view.centreEl_deg - half;
    elHi_deg = view.centreEl_deg + half;
  }
  [[nodiscard]] ImVec2 at(const AzEl& p) const { return g.toScreen(origin, size, p); }
  [[nodiscard]] float azimuthAt(float x_px) const {
    return g.centreAz_deg + (x_px - origin.x - 0.5f * size.x) / g.pxPerDeg;
  }
  // Whether anything between these elevations can show (a margin for the marks).
  [[nodiscard]] bool elevationsShow(float a_deg, float b_deg) const {
    const float margin = 6.0f / g.pxPerDeg;
    return std::max(a_deg, b_deg) >= elLo_deg - margin &&
           std::min(a_deg, b_deg) <= elHi_deg + margin;
  }
};

AzEl bearingOf(const NodeView& n) {
  return {n.azimuth_deg, n.elevation_deg};
}

// Calls f(canvas position) for every copy of a bearing the canvas shows.
template <typename F>
void forEachPointCopy(const Canvas& c, const AzEl& p, F&& f) {
  if (!c.elevationsShow(p.el_deg, p.el_deg)) return;
  forEachCopy(p.az_deg, p.az_deg, c.span, [&](float k) { f(c.at({p.az_deg + k, p.el_deg})); });
}

// Grid every 30 degrees, the seam drawn stronger; labels and axis titles.
void drawGrid(const Canvas& c, GraphDrawn& drawn) {
  drawn.azimuthLabels.clear();
  const int first = static_cast<int>(std::ceil(c.span.lo_deg / 30.0f)) * 30;
  const int last = static_cast<int>(std::floor(c.span.hi_deg / 30.0f)) * 30;
  for (int az = first; az <= last; az += 30) {
    const float x = c.at({static_cast<float>(az), 0}).x;
    const bool seam = az % 360 == 180 || az % 360 == -180;
    c.dl->AddLine(ImVec2(x, c.origin.y), ImVec2(x, c.end.y),
                  seam ? IM_COL32(120, 60, 60, 255) : IM_COL32(45, 48, 58, 255));
    const std::string label = azimuthLabel(az);
    const float w = ImGui::CalcTextSize(label.c_str()).x;
    const float left = x + 3 + w > c.end.x ? x - 3 - w : x + 3;  // the right edge's stays in
    c.dl->AddText(ImVec2(left, c.end.y - 16), kLabelColour, label.c_str());
    drawn.azimuthLabels.push_back(label);
  }
  for (int el = -90; el <= 90; el += 30) {
    const float y = c.at({0, static_cast<float>(el)}).y;
    c.dl->AddLine(ImVec2(c.origin.x, y), ImVec2(c.end.x, y),
                  el == 0 ? IM_COL32(70, 74, 90, 255) : IM_COL32(45, 48, 58, 255));
    char label[16];
    std::snprintf(label, sizeof label, "%+d", el);
    c.dl->AddText(ImVec2(c.origin.x + 3, y - 15), kLabelColour, label);
  }
  const char* azimuthTitle = "azimuth, deg";
  const float w = ImGui::CalcTextSize(azimuthTitle).x;
  c.dl->AddText(ImVec2(c.origin.x + 0.5f * (c.size.x - w), c.end.y - 32),
                IM_COL32(170, 175, 190, 255), azimuthTitle);
  c.dl->AddText(ImVec2(c.origin.x + 3, c.origin.y + 3), IM_COL32(170, 175, 190, 255),
                "elevation, deg");
}

// Arcs: without anti-aliasing (hairlines by the thousand: AA triples the
// triangles for nothing), and at most kArcBudget of them, sampled evenly:
// zoomed out, a denser web shows nothing more and costs llvmpipe ~4 ms per
// thousand lines.
std::size_t drawArcs(const Canvas& c, const ViewSnapshot& s) {
  constexpr std::size_t kArcBudget = 3000;
  const std::size_t stride =
      std::max<std::size_t>(1, (s.arcs.size() + kArcBudget - 1) / kArcBudget);
  std::size_t drawn = 0;
  for (std::size_t i = 0; i < s.arcs.size() && drawn < kArcBudget; i += stride) {
    const AzEl a = bearingOf(s.nodes[static_cast<std::size_t>(s.arcs[i].first)]);
    const AzEl b = bearingOf(s.nodes[static_cast<std::size_t>(s.arcs[i].second)]);
    if (!c.elevationsShow(a.el_deg, b.el_deg)) continue;
    bool any = false;
    forEachSegmentCopy(a, b, c.span, [&](const AzEl& p, const AzEl& q) {
      c.dl->AddLine(c.at(p), c.at(q), kArcColour);
      any = true;
    });
    drawn += any;
  }
  return drawn;
}

// An occupancy grid of 2-px cells drawn as one rectangle per horizontal run,
// so the cost is bounded by the canvas, not by the graph (100k nodes).
void drawNodeCells(const Canvas& c, const ViewSnapshot& s) {
  constexpr float kCell = 2.0f;
  const int cols = static_cast<int>(c.size.x / kCell) + 1,
            rows = static_cast<int>(c.size.y / kCell) + 1;
  std::vector<std::uint8_t> cells(static_cast<std::size_t>(cols) * rows, 0);
  for (const NodeView& n : s.nodes) {
    if (n.merged) continue;
    forEachPointCopy(c, bearingOf(n), [&](const ImVec2& p) {
      const int cx = static_cast<int>((p.x - c.origin.x) / kCell),
                cy = static_cast<int>((p.y - c.origin.y) / kCell);
      if (cx >= 0 && cx < cols && cy >= 0 && cy < rows)
        cells[static_cast<std::size_t>(cy) * cols + cx] = 1;
    });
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
      c.dl->AddRectFilled(ImVec2(c.origin.x + start * kCell, c.origin.y + y * kCell),
                          ImVec2(c.origin.x + x * kCell, c.origin.y + (y + 1) * kCell),
                          kNodeColour);
    }
  }
}

void square(ImDrawList* dl, const ImVec2& p, float half, ImU32 colour) {
  dl->AddRectFilled(ImVec2(p.x - half, p.y - half), ImVec2(p.x + half, p.y + half), colour);
}

// Nodes: one square each while few are in the graph, else the grid; the
// nodes the current view observes on top, larger, in their own colour.
// Returns how many in-view node copies were drawn.
int drawNodes(const Canvas& c, const ViewSnapshot& s) {
  constexpr std::size_t kDirectNodes = 6000;
  const float r = std::clamp(c.g.pxPerDeg * 0.35f, 1.5f, 5.0f);
  if (s.nodes.size() <= kDirectNodes) {
    for (const NodeView& n : s.nodes) {
      if (n.merged) continue;
      // Another place's nodes share the bearings of this one's: drawn dim.
      const bool elsewhere = s.places > 1 && n.place != s.place;
      const ImU32 colour = n.inactive || elsewhere ? kInactiveColour : kNodeColour;
      forEachPointCopy(c, bearingOf(n),
                       [&](const ImVec2& p) { square(c.dl, p, r * 0.7f, colour); });
    }
  } else {
    drawNodeCells(c, s);
  }
  int highlighted = 0;
  for (const int id : s.inView) {
    if (id < 0 || static_cast<std::size_t>(id) >= s.nodes.size()) continue;
    forEachPointCopy(c, bearingOf(s.nodes[static_cast<std::size_t>(id)]), [&](const ImVec2& p) {
      square(c.dl, p, std::max(2.5f, r), kInViewColour);
      ++highlighted;
    });
  }
  return highlighted;
}

// The view's outline at every copy; returns how many were drawn.
int drawOutline(const Canvas& c, const ViewSnapshot& s) {
  if (s.footprint.size() < 3) return 0;
  std::vector<AzEl> outline;
  outline.reserve(s.footprint.size());
  for (const auto& [az, el] : s.footprint) outline.push_back({az, el});
  int copies = 0;
  forEachOutlineCopy(outline, c.span, [&](const std::vector<AzEl>& copy) {
    std::vector<ImVec2> pts;
    pts.reserve(copy.size());
    for (const AzEl& p : copy) pts.push_back(c.at(p));
    c.dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), kOutlineColour, ImDrawFlags_Closed,
                      1.5f);
    ++copies;
  });
  return copies;
}

// The route's segments at every copy, and the target's ring.
void drawRoute(const Canvas& c, const ViewSnapshot& s, GraphDrawn& drawn) {
  drawn.routeSegments = drawn.routeSegmentsAcrossSeam = 0;
  const std::vector<int>& path = s.route.path;
  if (s.route.reachable && path.size() >= 2) {
    for (std::size_t i = 1; i < path.size(); ++i) {
      const AzEl a = bearingOf(s.nodes[static_cast<std::size_t>(path[i - 1])]);
      const AzEl b = bearingOf(s.nodes[static_cast<std::size_t>(path[i])]);
      drawn.routeSegmentsAcrossSeam += std::abs(a.az_deg - b.az_deg) > 180.0f;
      forEachSegmentCopy(a, b, c.span, [&](const AzEl& p, const AzEl& q) {
        c.dl->AddLine(c.at(p), c.at(q), kRouteColour, 3.0f);
        ++drawn.routeSegments;
      });
    }
  }
  const int t = s.route.target;
  if (s.route.targetSet && t >= 0 && static_cast<std::size_t>(t) < s.nodes.size()) {
    forEachPointCopy(c, bearingOf(s.nodes[static_cast<std::size_t>(t)]),
                     [&](const ImVec2& p) { c.dl->AddCircle(p, 9.0f, kTargetColour, 16, 2.5f); });
  }
}

// The node nearest `at` (screen) within `radius_px`, its copy nearest there; -1 none.
int nodeNear(const ViewSnapshot& s, const Canvas& c, const ImVec2& at, float radius_px) {
  const float az = c.azimuthAt(at.x);
  int best = -1;
  float bestD2 = radius_px * radius_px;
  for (const NodeView& n : s.nodes) {
    if (n.merged) continue;
    const ImVec2 p = c.at({unwrapNear(n.azimuth_deg, az), n.elevation_deg});
    const float dx = p.x - at.x, dy = p.y - at.y, d2 = dx * dx + dy * dy;
    if (d2 < bestD2) {
      bestD2 = d2;
      best = n.id;
    }
  }
  return best;
}

void nodeTooltip(const ViewSnapshot& s, UiState& ui) {
  const NodeView& n = s.nodes[static_cast<std::size_t>(ui.hoveredNode)];
  ImGui::BeginTooltip();
  ImGui::Text("node %d", n.id);
  ImGui::Text("azimuth %.1f, elevation %.1f deg", n.azimuth_deg, n.elevation_deg);
  ImGui::Text("%d observation%s, %d arc%s", n.observations, n.observations == 1 ? "" : "s",
              n.degree, n.degree == 1 ? "" : "s");
  if (n.inactive) ImGui::TextDisabled("inactive: the view kept missing it (weighting)");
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

// The line above the canvas: counts, Fit, Follow.
void header(const ViewSnapshot& s, UiState& ui) {
  GraphView& g = ui.graph;
  const std::size_t inactive = inactiveNodes(s.nodes);
  if (inactive > 0) {
    ImGui::Text("%zu nodes (%zu inactive), %zu arcs (%zu drawn), %zu in view.", s.liveNodes,
                inactive, s.arcCount, ui.graphDrawn.arcs, s.inView.size());
  } else {
    ImGui::Text("%zu nodes, %zu arcs (%zu drawn), %zu in view.", s.liveNodes, s.arcCount,
                ui.graphDrawn.arcs, s.inView.size());
  }
  ui.graphDrawn.placeText = placeLine(s.place, s.places);
  if (!ui.graphDrawn.placeText.empty()) {
    ImGui::SameLine();
    ImGui::TextUnformatted(ui.graphDrawn.placeText.c_str());
    if (ImGui::IsItemHovered()) {
      ImGui::SetTooltip("a sub-graph per place (param places 1); the other places' nodes dim");
    }
  }
  ImGui::SameLine();
  if (ImGui::Button("Fit")) {
    g.fitted = false;
    g.follow = false;
  }
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("the whole circle, centred at azimuth 0");
  ImGui::SameLine();
  ImGui::Checkbox("Follow the camera", &g.follow);
  ImGui::TextDisabled("Drag to pan, wheel to zoom, click a node to route to it.");
}

// Pan, zoom, fit and follow, before anything is drawn.
void steer(const ViewSnapshot& s, GraphView& g, const ImVec2& size, bool hovered) {
  if (!g.fitted && size.x > 50) {
    g.pxPerDeg = size.x / 380.0f;  // the whole circle and a little
    g.centreAz_deg = g.centreEl_deg = 0;
    g.fitted = true;
  }
  ImGuiIO& io = ImGui::GetIO();
  if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 2.0f)) {
    g.follow = false;  // the user takes the canvas over
    g.centreAz_deg -= io.MouseDelta.x / g.pxPerDeg;
    g.centreEl_deg += io.MouseDelta.y / g.pxPerDeg;
  }
  if (hovered && io.MouseWheel != 0) {
    g.pxPerDeg = std::clamp(g.pxPerDeg * std::pow(1.2f, io.MouseWheel), 0.5f, 200.0f);
  }
  if (g.follow) {
    g.centreAz_deg = s.viewAzimuth_deg;
    g.centreEl_deg = s.viewElevation_deg;
  }
  g.centreAz_deg = std::remainder(g.centreAz_deg, 360.0f);
  g.centreEl_deg = std::clamp(g.centreEl_deg, -90.0f, 90.0f);
}

// A click without a drag, or the scripted one, picks the nearest node as the target.
void pick(const ViewSnapshot& s, const Canvas& c, UiState& ui, Controls& controls,
          const std::optional<ImVec2>& scriptedClick_deg) {
  std::optional<ImVec2> click;
  const ImVec2 drag = ImGui::GetMouseDragDelta(ImGuiMouseButton_Left);
  if (ImGui::IsItemDeactivated() && drag.x == 0 && drag.y == 0) click = ImGui::GetIO().MousePos;
  if (scriptedClick_deg) {
    click = c.at({unwrapNear(scriptedClick_deg->x, c.g.centreAz_deg), scriptedClick_deg->y});
  }
  if (!click) return;
  const int picked = nodeNear(s, c, *click, scriptedClick_deg ? 1e6f : 10.0f);
  if (picked < 0) return;
  ui.clickedNode = picked;
  controls.requestedTarget = picked;
}

}  // namespace

void graphPanel(const ViewSnapshot& s, UiState& ui, Controls& controls,
                const std::optional<ImVec2>& scriptedClick_deg) {
  ImGui::SetNextWindowPos(ImVec2(540, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(780, 560), ImGuiCond_FirstUseEver);
  ImGui::Begin("Graph");
  header(s, ui);
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImVec2 size = ImGui::GetContentRegionAvail();
  size.x = std::max(size.x, 50.0f);
  size.y = std::max(size.y, 50.0f);
  ImGui::InvisibleButton("canvas", size, ImGuiButtonFlags_MouseButtonLeft);
  const bool hovered = ImGui::IsItemHovered();
  steer(s, ui.graph, size, hovered);

  const Canvas c(ImGui::GetWindowDrawList(), ui.graph, origin, size);
  GraphDrawn& drawn = ui.graphDrawn;
  drawn.span = c.span;
  c.dl->PushClipRect(c.origin, c.end, true);
  c.dl->AddRectFilled(c.origin, c.end, IM_COL32(20, 22, 28, 255));
  drawGrid(c, drawn);
  const ImDrawListFlags flags = c.dl->Flags;
  c.dl->Flags &= ~(ImDrawListFlags_AntiAliasedLines | ImDrawListFlags_AntiAliasedFill);
  drawn.arcs = drawArcs(c, s);
  drawn.inViewHighlighted = drawNodes(c, s);
  c.dl->Flags = flags;
  drawn.outlineCopies = drawOutline(c, s);
  drawRoute(c, s, drawn);
  c.dl->PopClipRect();

  ui.hoveredNode = hovered ? nodeNear(s, c, ImGui::GetIO().MousePos, 8.0f) : -1;
  if (ui.hoveredNode >= 0) nodeTooltip(s, ui);
  pick(s, c, ui, controls, scriptedClick_deg);
  ImGui::End();
}

}  // namespace microsnap::ui
