#include "ui/window.h"

#define GL_SILENCE_DEPRECATION
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include "ui/redraw_pacer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

namespace microsnap::ui {

namespace {

constexpr float kPi = 3.14159265358979f;

// The gray frame as an RGBA texture, re-uploaded when the snapshot changes.
class FrameTexture {
 public:
  ~FrameTexture() {
    if (id_ != 0) glDeleteTextures(1, &id_);
  }
  // `nearest`: magnified pixels stay square (a thumbnail), else smooth.
  void upload(const cv::Mat& gray, bool nearest = false) {
    if (gray.empty()) return;
    cv::Mat rgba;
    cv::cvtColor(gray, rgba, cv::COLOR_GRAY2RGBA);
    if (id_ == 0) glGenTextures(1, &id_);
    glBindTexture(GL_TEXTURE_2D, id_);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, nearest ? GL_NEAREST : GL_LINEAR);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, rgba.cols, rgba.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 rgba.data);
    width_ = rgba.cols;
    height_ = rgba.rows;
  }
  [[nodiscard]] ImTextureID id() const {
    return reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(id_));
  }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }

 private:
  GLuint id_ = 0;
  int width_ = 0, height_ = 0;
};

ImU32 colourOf(FeatureState s) {
  switch (s) {
    case FeatureState::Raw:
      return IM_COL32(150, 150, 150, 160);
    case FeatureState::Persistent:
      return IM_COL32(200, 120, 255, 230);
    case FeatureState::Continued:
      return IM_COL32(80, 200, 255, 255);
    case FeatureState::Refound:
      return IM_COL32(255, 200, 40, 255);
    case FeatureState::New:
      return IM_COL32(90, 255, 120, 255);
  }
  return IM_COL32_WHITE;
}

// The graph canvas: azimuth to the right, elevation up, wrapping at +-180.
struct GraphView {
  float centreAz_deg = 0, centreEl_deg = 0;
  float pxPerDeg = 4.0f;
  bool fitted = false;

  [[nodiscard]] ImVec2 toScreen(const ImVec2& origin, const ImVec2& size, float az,
                                float el) const {
    return {origin.x + size.x * 0.5f + (az - centreAz_deg) * pxPerDeg,
            origin.y + size.y * 0.5f - (el - centreEl_deg) * pxPerDeg};
  }
  // The copy of azimuth `az` (az + 360 k) nearest the view's centre.
  [[nodiscard]] float nearestCopy(float az) const {
    return az + 360.0f * std::round((centreAz_deg - az) / 360.0f);
  }
};

// The Source panel's browser: one folder's sub-folders (recordings marked)
// and script files, read when the folder changes, not every frame.
struct FolderListing {
  struct Entry {
    std::string name;
    enum class Kind { Folder, Recording, Script } kind = Kind::Folder;
  };
  std::filesystem::path dir;
  std::vector<Entry> entries;
  std::string error;

  void read(const std::filesystem::path& to) {
    namespace fs = std::filesystem;
    std::error_code ec;
    dir = fs::absolute(to, ec).lexically_normal();
    if (!dir.has_filename() && dir.has_parent_path() && dir != dir.root_path()) {
      dir = dir.parent_path();  // "/a/b/" -> "/a/b", so ".." goes up
    }
    entries.clear();
    error.clear();
    fs::directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec);
    if (ec) {
      error = "cannot list " + dir.string() + ": " + ec.message();
      return;
    }
    for (const fs::directory_entry& e : it) {
      const std::string name = e.path().filename().string();
      if (name.empty() || name[0] == '.') continue;
      if (e.is_directory(ec)) {
        const bool recording = fs::exists(e.path() / "cam0" / "data.csv", ec) ||
                               fs::exists(e.path() / "mav0" / "cam0" / "data.csv", ec);
        entries.push_back({name, recording ? Entry::Kind::Recording : Entry::Kind::Folder});
      } else if (e.path().extension() == ".msnap") {
        entries.push_back({name, Entry::Kind::Script});
      }
    }
    std::sort(entries.begin(), entries.end(),
              [](const Entry& a, const Entry& b) { return a.name < b.name; });
  }
};

struct UiState {
  GraphView graph;
  int hoveredNode = -1;
  int clickedNode = -1;
  bool routeDrawn = false;
  std::int64_t clickedAtFrame = -1;  // frames processed when it was clicked
  bool clickDone = false;
  bool showHelp = false;
  std::size_t arcsDrawn = 0;         // in the last frame (the budget shows)
  bool screenshotRequested = false;  // the button or F12
  std::string lastScreenshot;        // what the last one was saved as, or why not
  bool seeking = false;              // the frame slider is being dragged
  int seekFrame = 0;
  char openPath[1024] = "";
  FrameTexture thumbnail;  // the hovered node's patch
  const std::uint8_t* thumbnailPatch = nullptr;  // what it shows
  bool browsing = false;
  FolderListing folder;
};

// microsnap-YYYYMMDD-HHMMSS.png in the working folder.
std::string screenshotName() {
  const std::time_t now = std::time(nullptr);
  char name[64];
  std::strftime(name, sizeof name, "microsnap-%Y%m%d-%H%M%S.png", std::localtime(&now));
  return name;
}

// The largest finite value (NaN marks "none"), for a plot's scale; at least `floor`.
float finiteMax(const std::vector<float>& v, float floor) {
  float m = floor;
  for (float x : v) {
    if (std::isfinite(x)) m = std::max(m, x);
  }
  return m * 1.1f;
}

// A plot as wide as the panel leaves room for its label.
ImVec2 plotSize(float height) {
  return ImVec2(std::max(50.0f, ImGui::GetContentRegionAvail().x - 130.0f), height);
}

void cameraPanel(const ViewSnapshot& s, FrameTexture& tex) {
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(520, 470), ImGuiCond_FirstUseEver);
  ImGui::Begin("Camera");
  if (tex.width() > 0) {
    const float avail = ImGui::GetContentRegionAvail().x;
    const float scale = avail / static_cast<float>(tex.width());
    const ImVec2 size(avail, static_cast<float>(tex.height()) * scale);
    const ImVec2 p = ImGui::GetCursorScreenPos();
    ImGui::Image(tex.id(), size);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    for (const FeatureView& f : s.features) {
      const ImVec2 c(p.x + f.x * scale, p.y + f.y * scale);
      const float r = std::max(2.0f, 1.2f * f.size * scale);
      dl->AddCircle(c, r, colourOf(f.state), 12, f.state == FeatureState::Raw ? 1.0f : 2.0f);
    }
  }
  ImGui::Text("frame %lld  t %.2f s  raw %d  persistent %d  considered %d",
              static_cast<long long>(s.frame), s.t_s, s.raw, s.persistent, s.considered);
  ImGui::TextColored(ImVec4(0.35f, 1, 0.47f, 1), "new %d", s.added);
  ImGui::SameLine();
  ImGui::TextColored(ImVec4(0.31f, 0.78f, 1, 1), "continued %d", s.continued);
  ImGui::SameLine();
  ImGui::TextColored(ImVec4(1, 0.78f, 0.16f, 1), "re-found %d", s.refound);
  if (s.gyroGap) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "gyro gap");
  }
  ImGui::End();
}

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
                     finiteMax(s.routeLength_deg, 10.0f), plotSize(70));
  }
  ImGui::End();
}

void statsPanel(const ViewSnapshot& s) {
  ImGui::SetNextWindowPos(ImVec2(540, 580), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(780, 300), ImGuiCond_FirstUseEver);
  ImGui::Begin("Stats");
  const float fps = s.framesPerSecond.empty() ? 0.0f : s.framesPerSecond.back();
  ImGui::Text(
      "%.1f frames/s   %zu nodes   %zu arcs   closures accepted %lld, refused by the "
      "guard %lld, implausible %lld",
      fps, s.nodes.size(), s.arcCount, static_cast<long long>(s.closuresAccepted),
      static_cast<long long>(s.closuresRejected), static_cast<long long>(s.closuresImplausible));
  if (!s.framesPerSecond.empty()) {
    ImGui::PlotLines("frames/s", s.framesPerSecond.data(),
                     static_cast<int>(s.framesPerSecond.size()), 0, nullptr, 0.0f,
                     finiteMax(s.framesPerSecond, 30.0f), plotSize(50));
  }
  static constexpr const char* kNames[] = {"decode ms",   "features ms",  "persistence ms",
                                           "matching ms", "insertion ms", "route ms"};
  std::vector<float> v(s.stageMs.size());
  for (int k = 0; k < 6; ++k) {
    for (std::size_t i = 0; i < s.stageMs.size(); ++i) {
      const StageMs& m = s.stageMs[i];
      const float all[] = {m.decode, m.features, m.persistence, m.matching, m.insertion, m.route};
      v[i] = all[k];
    }
    char overlay[32];
    std::snprintf(overlay, sizeof overlay, "%.2f", v.empty() ? 0.0f : v.back());
    ImGui::PlotLines(kNames[k], v.data(), static_cast<int>(v.size()), 0, overlay, 0.0f,
                     finiteMax(v, 1.0f), plotSize(28));
  }
  ImGui::End();
}

// Open a recording folder or a script: a path, or picked in the browser.
void openControls(Controls& c, UiState& ui) {
  ImGui::SetNextItemWidth(-60);
  const bool enter = ImGui::InputTextWithHint("##open", "recording folder or .msnap script",
                                              ui.openPath, sizeof ui.openPath,
                                              ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  if ((ImGui::Button("Open") || enter) && ui.openPath[0] != 0) c.postOpen(ui.openPath);
  if (ImGui::Button(ui.browsing ? "Close browser" : "Browse ...")) {
    ui.browsing = !ui.browsing;
    if (ui.browsing) ui.folder.read(ui.folder.dir.empty() ? "." : ui.folder.dir);
  }
  if (!ui.browsing) return;
  ImGui::TextWrapped("%s", ui.folder.dir.c_str());
  ImGui::BeginChild("browser", ImVec2(0, 120), true);
  std::optional<std::filesystem::path> go;
  if (ImGui::Selectable("..")) go = ui.folder.dir.parent_path();
  if (!ui.folder.error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s",
                                                   ui.folder.error.c_str());
  using Kind = FolderListing::Entry::Kind;
  for (const FolderListing::Entry& e : ui.folder.entries) {
    const std::string label = e.kind == Kind::Recording ? "[recording] " + e.name
                              : e.kind == Kind::Script  ? "[script] " + e.name
                                                        : e.name + "/";
    if (!ImGui::Selectable(label.c_str())) continue;
    const std::filesystem::path p = ui.folder.dir / e.name;
    if (e.kind == Kind::Folder) {
      go = p;
    } else {
      std::snprintf(ui.openPath, sizeof ui.openPath, "%s", p.c_str());
      c.postOpen(p.string());
    }
  }
  ImGui::EndChild();
  if (go) ui.folder.read(*go);
}

void recordControls(Controls& c, const Controls::Status& st) {
  ImGui::BeginDisabled(!st.canRecord && !st.recording);
  if (ImGui::Button(st.recording ? "Stop recording (R)" : "Record (R)")) c.record = !st.recording;
  ImGui::EndDisabled();
  if (st.recording) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "REC %lld frames",
                       static_cast<long long>(st.recordedFrames));
    ImGui::TextWrapped("to %s", st.recordingDir.c_str());
  }
}

void sourcePanel(const ViewSnapshot& s, Controls& c, UiState& ui) {
  ImGui::SetNextWindowPos(ImVec2(1330, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(260, 450), ImGuiCond_FirstUseEver);
  ImGui::Begin("Source");
  ImGui::TextWrapped("%s", s.source.c_str());
  const bool seekable = s.sourceFrames > 0;  // a live stream runs at the sender's pace
  if (seekable) {
    // Dragging seeks on release: the source replays from its start, as fast
    // as it goes, up to the chosen frame.
    int k = ui.seeking ? ui.seekFrame : std::max(0, static_cast<int>(s.sourcePosition) - 1);
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderInt("##seek", &k, 0, static_cast<int>(s.sourceFrames) - 1, "frame %d")) {
      ui.seeking = true;
      ui.seekFrame = k;
    }
    if (ImGui::IsItemDeactivated() && ui.seeking) {
      c.seekTo = static_cast<double>(ui.seekFrame) / static_cast<double>(s.sourceFrames);
      ui.seeking = false;
    }
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("drag to seek (the map is rebuilt up to there)");
  } else if (s.progress >= 0) {
    ImGui::ProgressBar(static_cast<float>(s.progress), ImVec2(-1, 0));
  }
  bool paused = c.paused;
  if (ImGui::Button(paused ? "Play (space)" : "Pause (space)")) c.paused = !paused;
  ImGui::SameLine();
  if (ImGui::Button("Step (.)")) {
    c.paused = true;
    ++c.steps;
  }
  float speed = static_cast<float>(c.speed.load());
  if (seekable &&
      ImGui::SliderFloat("speed", &speed, 0.0f, 8.0f, speed == 0 ? "fastest" : "%.2fx")) {
    c.speed = speed;
  }
  // Controls first, text after: the buttons stay where they are as lines come and go.
  const Controls::Status st = c.status();
  recordControls(c, st);
  if (seekable) openControls(c, ui);
  if (!st.message.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text,
                          st.error ? ImVec4(1, 0.4f, 0.4f, 1) : ImVec4(0.6f, 1, 0.6f, 1));
    ImGui::TextWrapped("%s", st.message.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::Separator();
  for (const std::string& line : s.sourceLines) ImGui::TextWrapped("%s", line.c_str());
  if (c.finished) ImGui::TextColored(ImVec4(0.6f, 1, 0.6f, 1), "end of source");
  ImGui::Separator();
  if (ImGui::Button("Help (F1)")) ui.showHelp = !ui.showHelp;
  ImGui::SameLine();
  if (ImGui::Button("Screenshot (F12)")) ui.screenshotRequested = true;
  if (!ui.lastScreenshot.empty()) ImGui::TextWrapped("%s", ui.lastScreenshot.c_str());
  ImGui::End();
}

void settingsPanel(const ViewSnapshot& s, Controls& c) {
  ImGui::SetNextWindowPos(ImVec2(1330, 470), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(260, 420), ImGuiCond_FirstUseEver);
  ImGui::Begin("Settings");
  ImGui::TextWrapped("The stage's parameters; a change applies from the next frame.");
  for (const Setting& p : s.settings) {
    bool changed = false;
    double v = p.value;
    ImGui::PushID(p.name.c_str());
    ImGui::SetNextItemWidth(95);
    if (p.integer) {
      int i = static_cast<int>(std::lround(v));
      changed = ImGui::DragInt(p.name.c_str(), &i, 0.2f, static_cast<int>(p.min),
                               static_cast<int>(p.max));
      v = i;
    } else {
      float f = static_cast<float>(v);
      changed = ImGui::DragFloat(p.name.c_str(), &f, static_cast<float>((p.max - p.min) / 500),
                                 static_cast<float>(p.min), static_cast<float>(p.max), "%.3f");
      v = f;
    }
    if (ImGui::IsItemHovered()) {
      ImGui::SetTooltip("%s\ndefault %g", p.help.c_str(), p.defaultValue);
    }
    if (changed) {
      char text[32];
      std::snprintf(text, sizeof text, "%.9g", std::clamp(v, p.min, p.max));
      c.postSetting(p.name, text);
    }
    ImGui::PopID();
  }
  if (ImGui::Button("Reset to the thesis's defaults")) {
    for (const Setting& p : s.settings) {
      char text[32];
      std::snprintf(text, sizeof text, "%.9g", p.defaultValue);
      c.postSetting(p.name, text);
    }
  }
  if (!s.settingsError.empty())
    ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", s.settingsError.c_str());
  ImGui::End();
}

void helpOverlay(UiState& ui) {
  if (!ui.showHelp) return;
  ImGui::SetNextWindowPos(ImVec2(400, 200), ImGuiCond_Appearing);
  ImGui::Begin("Help", &ui.showHelp, ImGuiWindowFlags_AlwaysAutoResize);
  ImGui::Text("microsnap: a view graph of microsnapshots");
  ImGui::Separator();
  ImGui::BulletText("Graph: drag to pan, mouse wheel to zoom, click a node to route to it");
  ImGui::BulletText(
      "Space: play / pause    .: one frame    R: record    F1: this help    F12: screenshot    "
      "Esc: quit");
  ImGui::BulletText("Source: drag the frame slider to seek; open a recording or a script");
  ImGui::BulletText(
      "Camera: grey raw, violet persistent but not used (over the cap, or refused), green new, "
      "blue continued, yellow re-found features");
  ImGui::BulletText("Graph: white outline is the current view, orange the route, red the target");
  ImGui::End();
}

bool writeScreenshot(const std::string& path, int width, int height) {
  std::vector<unsigned char> pixels(static_cast<std::size_t>(width) * height * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, pixels.data());
  cv::Mat rgb(height, width, CV_8UC3, pixels.data()), bgr;
  cv::flip(rgb, bgr, 0);  // OpenGL's rows go bottom up
  cv::cvtColor(bgr, bgr, cv::COLOR_RGB2BGR);
  return cv::imwrite(path, bgr);
}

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

// Input wakes the window's pacer.  Installed before ImGui's backend, whose
// own callbacks call these after theirs.
void wake(GLFWwindow* w) { static_cast<RedrawPacer*>(glfwGetWindowUserPointer(w))->input(); }

void installWakeCallbacks(GLFWwindow* window, RedrawPacer& pacer) {
  glfwSetWindowUserPointer(window, &pacer);
  glfwSetCursorPosCallback(window, [](GLFWwindow* w, double, double) { wake(w); });
  glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int, int, int) { wake(w); });
  glfwSetScrollCallback(window, [](GLFWwindow* w, double, double) { wake(w); });
  glfwSetKeyCallback(window, [](GLFWwindow* w, int, int, int, int) { wake(w); });
  glfwSetCharCallback(window, [](GLFWwindow* w, unsigned) { wake(w); });
  glfwSetCursorEnterCallback(window, [](GLFWwindow* w, int) { wake(w); });
  glfwSetWindowFocusCallback(window, [](GLFWwindow* w, int) { wake(w); });
  glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) { wake(w); });
  glfwSetWindowRefreshCallback(window, [](GLFWwindow* w) { wake(w); });
}

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

bool displayAvailable() {
  if (!glfwInit()) return false;
  glfwTerminate();
  return true;
}

int runWindow(SnapshotSlot& slot, Controls& controls, const WindowOptions& options) {
  glfwSetErrorCallback([](int code, const char* text) {
    std::cerr << "glfw error " << code << ": " << text << "\n";
  });
  if (!glfwInit()) {
    std::cerr << "error: cannot open a window (no display?)\n";
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
  GLFWwindow* window =
      glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
  if (!window) {
    std::cerr << "error: cannot create an OpenGL 3.0 window\n";
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(options.benchmarkFrames > 0 ? 0 : 1);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename =
      nullptr;  // the layout is ours; no imgui.ini next to the user's files
  ImGui::StyleColorsDark();
  RedrawPacer pacer;
  const auto epoch = std::chrono::steady_clock::now();
  installWakeCallbacks(window, pacer);
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 130");

  UiState ui;
  FrameTexture texture;
  std::uint64_t shownSequence = 0;
  bool done = false;
  int result = 0;
  {
    FrameTexture& tex = texture;
    int drawn = 0;
    while (!glfwWindowShouldClose(window) && !done) {
      if (options.benchmarkFrames > 0) {
        glfwPollEvents();  // a benchmark draws every frame
      } else {
        // Sleep until input, or until a frame is due (see RedrawPacer); a
        // new snapshot does not wake the wait, so it is looked for at 60 Hz.
        const std::shared_ptr<const ViewSnapshot> peek = slot.latest();
        const bool fresh = peek && peek->sequence != shownSequence;
        const double wait = pacer.wait_s(secondsSince(epoch), fresh);
        if (wait > 0) {
          glfwWaitEventsTimeout(std::min(wait, RedrawPacer::kMinInterval_s));
        } else {
          glfwPollEvents();
        }
        const bool stop = (options.closeWhenFinished && controls.finished) || controls.quit;
        if (!stop && !pacer.due(secondsSince(epoch), fresh)) continue;
      }
      const auto frameStart = std::chrono::steady_clock::now();
      const std::shared_ptr<const ViewSnapshot> s = slot.latest();
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space)) &&
          !ImGui::GetIO().WantTextInput) {
        controls.paused = !controls.paused;
      }
      if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) done = true;
      if (ImGui::IsKeyPressed(GLFW_KEY_F1)) ui.showHelp = !ui.showHelp;
      if (ImGui::IsKeyPressed(GLFW_KEY_F12)) ui.screenshotRequested = true;
      if (ImGui::IsKeyPressed(GLFW_KEY_R) && !ImGui::GetIO().WantTextInput) {
        const Controls::Status st = controls.status();
        if (st.canRecord || st.recording) controls.record = !st.recording;
      }
      if (ImGui::IsKeyPressed(GLFW_KEY_PERIOD) && !ImGui::GetIO().WantTextInput) {
        controls.paused = true;
        ++controls.steps;
      }
      std::optional<ImVec2> scripted;
      if (s) {
        if (s->sequence != shownSequence) {
          tex.upload(s->image);
          shownSequence = s->sequence;
        }
        // Counted in frames processed, whatever the stream's own frame
        // numbers are (a re-routed snapshot is not a frame).
        const auto processed = static_cast<std::int64_t>(s->processed);
        if (options.clickBearing_deg && !ui.clickDone && processed >= options.clickAfterFrames) {
          scripted = ImVec2(options.clickBearing_deg->first, options.clickBearing_deg->second);
          ui.clickDone = true;
          ui.clickedAtFrame = processed;
        }
        cameraPanel(*s, tex);
        graphPanel(*s, ui, controls, scripted);
        if (scripted && ui.clickedNode < 0) ui.clickDone = false;  // no node yet: next frame
        routePanel(*s);
        statsPanel(*s);
        sourcePanel(*s, controls, ui);
        settingsPanel(*s, controls);
      } else {
        ImGui::Begin("Source");
        ImGui::Text("waiting for the first frame ...");
        ImGui::End();
      }
      helpOverlay(ui);
      ImGui::Render();
      int w = 0, h = 0;
      glfwGetFramebufferSize(window, &w, &h);
      glViewport(0, 0, w, h);
      glClearColor(0.08f, 0.08f, 0.1f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      if (ui.screenshotRequested) {  // the user's: the frame just drawn, before the swap
        ui.screenshotRequested = false;
        const std::string name = screenshotName();
        ui.lastScreenshot = writeScreenshot(name, w, h) ? "saved " + name : "cannot write " + name;
      }
      // The scripted screenshot: after the click has had time to become a route.
      const bool clickSettled =
          !options.clickBearing_deg ||
          (ui.clickDone && s &&
           static_cast<std::int64_t>(s->processed) >= ui.clickedAtFrame + options.settleFrames);
      const bool sourceDone = controls.finished.load();
      if (!options.screenshotPath.empty() && s &&
          ((static_cast<std::int64_t>(s->processed) >= options.screenshotAfterFrames &&
            clickSettled) ||
           sourceDone)) {
        if (!writeScreenshot(options.screenshotPath, w, h)) {
          std::cerr << "error: cannot write screenshot '" << options.screenshotPath << "'\n";
          result = 1;
        } else {
          std::cerr << "wrote " << options.screenshotPath << " (" << w << "x" << h << ")\n";
        }
        if (!options.statePath.empty()) {
          writeState(options.statePath, *s, ui, options, options.screenshotPath);
        }
        done = true;
      }
      glfwSwapBuffers(window);
      if (options.framesDrawn) ++*options.framesDrawn;
      pacer.drawn(std::chrono::duration<double>(frameStart - epoch).count(),
                  secondsSince(frameStart));
      if (options.frameTimes_ms && s) {
        glFinish();
        options.frameTimes_ms->push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - frameStart)
                .count());
      }
      if (s && options.benchmarkFrames > 0 && ++drawn >= options.benchmarkFrames) done = true;
      if (options.closeWhenFinished && controls.finished) done = true;
      if (controls.quit) done = true;  // the processing side stopped (a signal, an error)
    }
  }
  controls.quit = true;
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return result;
}

}  // namespace microsnap::ui
