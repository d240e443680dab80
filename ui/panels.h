// Inside ui/: the window's panels, each in its own file, and the state they
// share across frames (UiState).  Every panel draws from one ViewSnapshot and
// asks the processing for things only through Controls.  What a panel drew
// that a test must check (the route's words and arrow, the segments drawn at
// the seam) is kept in UiState and exported by writeState.
#pragma once

#define GL_SILENCE_DEPRECATION
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ui/controls.h"
#include "ui/graph_geometry.h"
#include "ui/route_guidance.h"
#include "ui/snapshot.h"
#include "ui/window.h"

namespace microsnap::ui {

// The gray frame as an RGBA texture, re-uploaded when the snapshot changes.
class FrameTexture {
 public:
  FrameTexture() = default;
  FrameTexture(const FrameTexture&) = delete;
  FrameTexture& operator=(const FrameTexture&) = delete;
  ~FrameTexture();
  // `nearest`: magnified pixels stay square (a thumbnail), else smooth.
  // A 3-channel image is taken as BGR (OpenCV's order).
  void upload(const cv::Mat& gray, bool nearest = false);
  [[nodiscard]] ImTextureID id() const {
    return reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(id_));
  }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }

 private:
  GLuint id_ = 0;
  int width_ = 0, height_ = 0;
};

// The colour a feature is drawn in, by state (the Camera panel's legend too).
ImU32 colourOf(FeatureState s);

// The graph canvas: azimuth to the right, elevation up; canvas azimuths run
// on past +-180 (see graph_geometry.h).
struct GraphView {
  float centreAz_deg = 0, centreEl_deg = 0;
  float pxPerDeg = 4.0f;
  bool fitted = false;  // false: fit the whole circle on the next frame
  bool follow = false;  // the centre follows the current view

  [[nodiscard]] ImVec2 toScreen(const ImVec2& origin, const ImVec2& size, float az,
                                float el) const {
    return {origin.x + size.x * 0.5f + (az - centreAz_deg) * pxPerDeg,
            origin.y + size.y * 0.5f - (el - centreEl_deg) * pxPerDeg};
  }
  [[nodiscard]] ImVec2 toScreen(const ImVec2& origin, const ImVec2& size, const AzEl& p) const {
    return toScreen(origin, size, p.az_deg, p.el_deg);
  }
  // The canvas azimuths a canvas `width_px` wide shows.
  [[nodiscard]] AzSpan span(float width_px) const {
    const float half = 0.5f * width_px / pxPerDeg;
    return {centreAz_deg - half, centreAz_deg + half};
  }
};

// What the Graph panel drew in its last frame.
struct GraphDrawn {
  std::size_t arcs = 0;                    // the arc budget shows
  int routeSegments = 0;                   // route segment copies drawn
  int routeSegmentsAcrossSeam = 0;         // route segments (not copies) that cross +-180
  int outlineCopies = 0;                   // copies of the view's outline drawn
  int inViewHighlighted = 0;               // in-view node copies drawn in their own colour
  AzSpan span;                             // the canvas azimuths shown
  std::vector<std::string> azimuthLabels;  // left to right
  std::string placeText;                   // the header's placeLine(), "" with one place
};

// What the Route panel showed in its last frame.
struct RouteShown {
  bool guidance = false;  // a reachable route: the words and arrow below
  RouteGuidance words;
  float plotTop_deg = 0;  // the route-length plot's y range is [0, this]
  std::string doors;      // doorsLine() as shown, "" without a door
};

// The Source panel's browser: one folder's sub-folders (recordings marked),
// script files and map files, read when the folder changes, not every frame.
struct FolderListing {
  struct Entry {
    std::string name;
    enum class Kind { Folder, Recording, Script, Map } kind = Kind::Folder;
  };
  std::filesystem::path dir;
  std::vector<Entry> entries;
  std::string error;

  void read(const std::filesystem::path& to);
};

// What the Benchmark panel showed in its last frame.
struct BenchmarkShown {
  std::string state;               // stateName() of the view shown
  std::vector<std::string> lines;  // the figures, as printed (benchmarkLines)
  std::string error;               // a failed run's message
  int plotsShown = 0;
  bool finished = false;  // the run --benchmark posted has ended
};

// The Benchmark panel's fields and textures, kept across frames.
struct BenchmarkPanelState {
  bool open = false;  // the Source panel's Benchmark button, or --benchmark
  bool initialised = false;
  char set[1024] = "";
  int method = 0;  // index into BenchmarkView::methods
  int sequenceLength = 1;
  bool scriptedPosted = false;  // --benchmark's run has been posted
  std::uint64_t awaited = 0;    // the view sequence it was posted at
  std::uint64_t uploaded = 0;   // the view sequence last drawn
  FrameTexture plots[3];        // PR curve, similarity, along the route
  BenchmarkShown shown;
};

struct UiState {
  GraphView graph;
  GraphDrawn graphDrawn;
  RouteShown routeShown;
  int hoveredNode = -1;
  int clickedNode = -1;
  std::int64_t clickedAtFrame = -1;  // frames processed when it was clicked
  bool clickDone = false;
  bool showHelp = false;
  bool screenshotRequested = false;  // the button or F12
  std::string lastScreenshot;        // what the last one was saved as, or why not
  bool seeking = false;              // the frame slider is being dragged
  int seekFrame = 0;
  char openPath[1024] = "";
  FrameTexture thumbnail;                        // the hovered node's patch
  const std::uint8_t* thumbnailPatch = nullptr;  // what it shows
  bool browsing = false;
  FolderListing folder;
  BenchmarkPanelState benchmark;
};

void cameraPanel(const ViewSnapshot& s, FrameTexture& tex);
// `scriptedClick_deg`: a click at this bearing (tests and documents).
void graphPanel(const ViewSnapshot& s, UiState& ui, Controls& controls,
                const std::optional<ImVec2>& scriptedClick_deg);
void routePanel(const ViewSnapshot& s, UiState& ui);
void statsPanel(const ViewSnapshot& s);
void sourcePanel(const ViewSnapshot& s, Controls& c, UiState& ui);
void settingsPanel(const ViewSnapshot& s, Controls& c);
void benchmarkPanel(BenchmarkChannel& channel, UiState& ui, const WindowOptions& o);

// A plot as wide as the panel leaves room for its label.
ImVec2 plotSize(float height);

// The state JSON (`--state FILE`): what the window shows, beside the numbers
// it shows them for, and the script's truth.
void writeState(const std::string& path, const ViewSnapshot& s, const UiState& ui,
                const WindowOptions& o, const std::string& screenshot);

}  // namespace microsnap::ui
