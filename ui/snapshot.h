// What the window shows, as one immutable value: the processing thread builds
// a ViewSnapshot after a frame and publishes it with a pointer swap
// (SnapshotSlot); the UI thread draws whatever snapshot is newest and never
// waits for processing.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

namespace microsnap::ui {

// A keypoint of the current frame by what the stage made of it.
// Raw: detected only; Persistent: seen in enough frames in a row but not
// made a node or matched (over the per-frame cap, or refused); the others are
// what the stage made of a considered feature.
enum class FeatureState : std::uint8_t { Raw, Persistent, Continued, Refound, New };

struct FeatureView {
  float x = 0, y = 0;  // pixels
  float size = 0;      // U-SURF's scale, pixels
  FeatureState state = FeatureState::Raw;
};

struct NodeView {
  int id = 0;
  float azimuth_deg = 0, elevation_deg = 0;  // bearing estimate; azimuth in (-180, 180]
  int observations = 0;
  int degree = 0;         // outgoing arcs
  bool merged = false;    // found to be another node's point: not drawn, its id stands for that one
  bool inactive = false;  // weighting: the view kept missing it; drawn dim, not matched or routed
  int place = 0;          // places: the sub-graph it belongs to (others than the current drawn dim)
};

// Nodes neither merged nor active (weighting), as the Graph panel's header says.
inline std::size_t inactiveNodes(const std::vector<NodeView>& nodes) {
  std::size_t n = 0;
  for (const NodeView& v : nodes) n += v.inactive ? 1 : 0;
  return n;
}

// Places (the stage's `places`): the Graph panel's line, "in place 1, one of
// 2 places" (numbered as the frame lines number them, from 0), and the Route
// panel's, "through 1 door, into another place"; empty when there is one
// place or no door.
inline std::string placeLine(int place, int places) {
  if (places <= 1) return {};
  return "in place " + std::to_string(place) + ", one of " + std::to_string(places) + " places";
}
inline std::string doorsLine(int doors) {
  if (doors <= 0) return {};
  return "through " + std::to_string(doors) + (doors == 1 ? " door" : " doors") +
         ", into another place";
}

struct RouteView {
  bool targetSet = false;
  int target = -1;
  bool reachable = false;
  double length_deg = 0, dyaw_deg = 0, dpitch_deg = 0;
  std::vector<int> path;   // node ids from a visible node to the target
  bool acrossGap = false;  // starts from the last nodes seen, turned by the gyro (no node in view)
  std::string why;         // when unreachable: why, in words
  int doors = 0;           // places: arcs of the path between two places
};

// A headless script's ground truth at the snapshot's frame (recordings and
// live streams have none), for tests to hold the window's words to.
struct ViewTruth {
  double viewAzimuth_deg = 0, viewElevation_deg = 0;  // the true optical axis
  double yawTurned_deg = 0;                           // the script's motion so far
  // The target node's true bearing where it was first seen, when it was
  // first seen with the truth known.
  bool targetKnown = false;
  double targetAzimuth_deg = 0, targetElevation_deg = 0;
};

struct StageMs {
  float decode = 0, features = 0, persistence = 0, matching = 0, insertion = 0, route = 0;
};

// Each node's look where it was first seen: a small gray patch of the frame
// around the feature, kSize x kSize.  Append-only, in chunks: a chunk, once
// published, never changes, so every snapshot shares them instead of copying
// (the processing copies only the last, growing chunk).
struct Thumbnails {
  static constexpr int kSize = 16;       // pixels square
  static constexpr int kPerChunk = 256;  // nodes per chunk
  struct Chunk {
    std::vector<std::uint8_t> pixels = std::vector<std::uint8_t>(kPerChunk * kSize * kSize);
    std::vector<std::uint8_t> stored = std::vector<std::uint8_t>(kPerChunk);  // 1: a patch
  };
  std::vector<std::shared_ptr<const Chunk>> chunks;  // node id / kPerChunk

  // Node `id`'s patch (kSize rows of kSize bytes), or nullptr when none is stored.
  [[nodiscard]] const std::uint8_t* patch(int id) const {
    if (id < 0) return nullptr;
    const auto c = static_cast<std::size_t>(id / kPerChunk);
    const auto i = static_cast<std::size_t>(id % kPerChunk);
    if (c >= chunks.size() || !chunks[c]->stored[i]) return nullptr;
    return chunks[c]->pixels.data() + i * kSize * kSize;
  }
};

// A parameter the Settings panel can change: a row of the stage's parameter
// table, copied (the processing judges what is posted by the same row).
struct Setting {
  std::string name, help;
  std::string values;  // what the processing accepts, in words: "a number in [0, 360] deg"
  double value = 0, defaultValue = 0;
  double min = 0, max = 1;              // what the processing accepts (a typed value)
  double sliderMin = 0, sliderMax = 1;  // where a drag goes, within [min, max]
  bool integer = false;
};

struct ViewSnapshot {
  std::uint64_t sequence = 0;  // +1 per published snapshot
  // Frames processed when it was made: a click re-routes the last frame and
  // publishes again (a new sequence) without processing one.
  std::uint64_t processed = 0;
  std::string source;                    // "replay DIR", "headless SCRIPT", "live :5600"
  std::vector<std::string> sourceLines;  // rates, losses, progress as text
  double progress = -1;                  // 0..1 for replay and headless; -1 live
  std::size_t sourceFrames = 0;          // frames the source lists (0 live: no seek)
  std::size_t sourcePosition = 0;        // frames of it passed so far (the current one's index + 1)

  // The current frame.
  std::int64_t frame = 0;
  double t_s = 0;
  cv::Mat image;  // 8-bit gray, owned by the snapshot
  std::vector<FeatureView> features;
  int raw = 0, persistent = 0, considered = 0;
  bool gyroGap = false;

  // The graph.
  std::vector<NodeView> nodes;            // index = node id
  std::size_t liveNodes = 0;              // of them, not merged: the graph's node count
  std::vector<std::pair<int, int>> arcs;  // node ids; one entry per arc pair (a < b)
  std::size_t arcCount = 0;               // directed arcs in the graph
  int place = 0, places = 1;              // places: the current one, and how many
  float viewAzimuth_deg = 0, viewElevation_deg = 0;
  std::vector<std::pair<float, float>> footprint;  // the view's outline (az, el), degrees
  std::vector<int> inView;  // node ids observed in this frame: the route starts from them
  Thumbnails thumbnails;    // shared, see Thumbnails

  RouteView route;
  // Where the view stands in the map: "localized", "relocalizing" or "lost",
  // and the line the Route panel shows for it.
  std::string localization = "localized";
  std::string localizationLine;
  std::optional<ViewTruth> truth;
  std::int64_t closuresAccepted = 0, closuresRejected = 0, closuresImplausible = 0;

  // Recent history, oldest first (a few hundred frames).
  std::vector<float> routeLength_deg;  // NaN where no route
  std::vector<float> framesPerSecond;
  std::vector<StageMs> stageMs;

  std::vector<Setting> settings;  // the stage's parameters now
  std::string settingsError;      // the last change the processing refused
};

// One snapshot handed from the processing thread to the UI: publish() and
// latest() are a pointer swap and a pointer copy, nothing else is shared.
class SnapshotSlot {
 public:
  void publish(std::shared_ptr<const ViewSnapshot> s) { slot_.store(std::move(s)); }
  [[nodiscard]] std::shared_ptr<const ViewSnapshot> latest() const { return slot_.load(); }

 private:
  std::atomic<std::shared_ptr<const ViewSnapshot>> slot_;
};

}  // namespace microsnap::ui
