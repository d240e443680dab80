// The microsnapshot stage (thesis section 4): persistent U-SURF features become
// nodes of the view graph, joined by the rotations between them, with guarded
// loop closure.  Deterministic given its inputs and seed.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "features/camera_model.h"
#include "graph/bearing_index.h"
#include "graph/match_index.h"
#include "graph/param_table.h"
#include "graph/route.h"
#include "graph/view_graph.h"

namespace microsnap::graph {

// Every parameter of the stage, with the thesis's values where it gives them.
struct MicrosnapshotParams {
  int persistenceFrames = 3;          // a feature counts once seen in this many frames in a row
  double persistenceGate_px = 8.0;    // frame-to-frame search radius around the gyro prediction
  double persistenceDistance = 0.30;  // L2 descriptor distance for the same feature, frame to frame
  int maxPerFrame = 50;               // hard cap on persistent features per frame (strongest)
  double matchDistance = 0.30;        // L2 descriptor distance for "same feature" against the graph
  double matchRatio = 0.8;            // best must beat the second best by this ratio
  double samePlace_deg = 0.3;         // nodes this close are one place: not rivals in the ratio
                                      // test, and a point has one node per frame
  int connections = 7;                // arcs per feature to features that left the view
  double guardThreshold = 0.5;        // context agreement needed to accept a re-found feature
  int guardMinExpected = 3;           // fewer neighbours expected in view: not enough context
  double guardRadius_px = 2.0;        // a neighbour is seen if a detection matches this close
  double localMargin_deg = 15.0;      // nodes this far beyond the view are matched every frame
  int wideSlice = 2000;               // nodes of the whole graph checked per wide pass
  int wideEvery = 4;                  // a wide pass every this many frames
  double refindRadius_deg = 1.0;      // a re-found node may sit this far from its new bearing,
  double gyroDrift_deg_s = 0.5;       // plus this much per second since it was last seen,
  double closureSlack_deg = 10.0;     // plus this much when it closes a loop
  // A closure that moves the estimate further than the drift allows (into the
  // slack above) is not taken on one feature's word: this many re-found nodes
  // must imply one correction, within guardJointTol_deg, in each of
  // guardConfirmFrames consecutive frames.
  int guardJointMin = 3;
  double guardJointTol_deg = 2.0;
  int guardConfirmFrames = 3;
  double gapBridge_s = 5.0;  // featureless views up to this long are crossed by the
                             // gyro: the last nodes seen stand for the view
  std::uint64_t seed = 1;    // for the random choice of connections
  // Weighting and deactivation (thesis 6.4, ViewGraph::weaken): 1 turns it
  // on.  A node the view shows well inside the image, in a frame that
  // re-finds at least weighMinTracked nodes (the place is being seen), is
  // missed when no detection within missRadius_px of where it should be
  // looks like it; a miss takes 1 from the weight of each of its arcs (made
  // at 1, each observation adds 1, up to weightCap), at most once in
  // missInterval_s.  An inactive node that such a check finds again is
  // reactivated.
  int weighting = 0;
  double weightCap = 3.0;
  double missRadius_px = 4.0;
  double missInterval_s = 4.0;
  int weighMinTracked = 10;
  // Places as sub-graphs (thesis 6.4's rooms): 1 turns them on.  Each node
  // belongs to the place it was made in; matching (the view's nodes and the
  // wide pass) and the misses of weighting see only the current place's.
  // Every placeCheckEvery frames the view's features are also matched
  // against the other places' nodes near the view: when placeMergeMin of
  // them re-find one other place (within the drift, its context agreeing),
  // the current place is that one (see MicrosnapshotStage::beginPlace).
  int places = 0;
  int placeCheckEvery = 60;
  int placeMergeMin = 8;

  // Sets a parameter by name from text (stageParamTable()'s rules); throws
  // std::invalid_argument naming it.
  void set(const std::string& name, const std::string& value);
  [[nodiscard]] std::string toString() const;
};

// Every parameter of the stage: its range, unit, help and Settings slider
// (graph/microsnapshot_params.cpp).  Defaults are the struct's.
std::span<const ParamRow<MicrosnapshotParams>> stageParamTable();

// What the stage is given per frame.
struct FrameInput {
  FrameIndex frame = 0;
  std::int64_t t_ns = 0;
  std::vector<cv::KeyPoint> keypoints;  // raw U-SURF detections; class_id = Laplacian sign
  cv::Mat descriptors;                  // CV_32F, one 64-d row per keypoint
  cv::Matx33d cameraToWorld;            // the orientation estimate at t_ns
};

enum class Association { Continued, Refound, New };

struct Observation {
  int keypoint = -1;  // index into FrameInput::keypoints
  int node = -1;
  Association kind = Association::New;
  features::Bearing bearing;  // estimated, from the orientation
  Rotation2 offset;           // from the optical axis to this observation
  bool loopClosure = false;   // Refound a node not seen for a while: a loop was closed
};

struct FrameReport {
  FrameIndex frame = 0;
  int raw = 0;
  int persistent = 0;  // seen in persistenceFrames frames in a row
  int considered = 0;  // after the cap
  int continued = 0, refound = 0, added = 0;
  // Weighting: nodes missed by this frame, left inactive, and found again.
  int missed = 0, deactivated = 0, reactivated = 0;
  int closuresAccepted = 0;     // re-found nodes not visible in the preceding frame
  int closuresRejected = 0;     // matches the context guard refused
  int closuresUnconfirmed = 0;  // of those, beyond the drift with too little joint support
  int closuresPending = 0;      // beyond the drift, jointly supported, not yet in enough frames
                                // in a row: the feature waits, without a node, for the next
  int closuresImplausible = 0;  // matches too far from the bearing the gyro allows
  int arcsAdded = 0, arcsUpdated = 0;
  // Nodes the map has well inside this view (within the image's inscribed
  // circle at the estimated orientation), seen before this frame: what the
  // frame should re-find if the estimate is right.
  int inView = 0;
  int arcsAcrossGap = 0;  // of those, joining nodes across a featureless stretch (gyro only)
  // Duplicates: nodes found to be one point with the node a feature re-found
  // (merged into it: {gone, keep} ids), and features left without a node
  // because a node of this frame already stands for their point.
  std::vector<std::pair<int, int>> merges;
  int duplicatesSkipped = 0;
  std::vector<Observation> observations;
  // Every persistent keypoint, considered or over the cap (ascending indices
  // into FrameInput::keypoints); those without an observation were not used.
  std::vector<int> persistentKeypoints;
  double persistence_ms = 0.0, matching_ms = 0.0, insertion_ms = 0.0;
};

class MicrosnapshotStage {
 public:
  MicrosnapshotStage(const features::PinholeCamera& camera, const MicrosnapshotParams& params);

  // Processes one frame (frames in time order; dropped frames simply missing).
  FrameReport process(const FrameInput& frame);

  [[nodiscard]] const ViewGraph& graph() const { return graph_; }
  // The graph's arc log (ViewGraph::takeArcChanges), for a route kept up to
  // date rather than searched each frame (graph/route_tree.h).
  void logArcChanges(bool on) { graph_.logArcChanges(on); }
  ViewGraph::ArcChanges takeArcChanges() { return graph_.takeArcChanges(); }
  [[nodiscard]] const MicrosnapshotParams& params() const { return params_; }
  // New parameters from the next frame on (the window's Settings).  The seed
  // stays: the random choices already made keep their sequence.
  void setParams(const MicrosnapshotParams& params);
  // The nodes visible in the last frame with their offsets from its optical
  // axis.  When the last frame saw none (a featureless view: a ceiling, a
  // blur), the nodes of the last frame that saw some, within gapBridge_s,
  // with their offsets through the gyro's rotation since.
  [[nodiscard]] std::vector<RouteSource> routeSources() const;
  // Frames in a row, up to the last, that saw no node (0 when the last saw some).
  [[nodiscard]] int framesWithoutNodes() const { return framesWithoutNodes_; }
  // Whether routeSources() comes from an earlier frame than the last (a gap bridged).
  [[nodiscard]] bool sourcesAcrossGap() const;
  // For benchmarks of scale: adds `count` nodes at random bearings (elevation
  // within +-60 degrees) with random descriptors, as if seen long ago, without
  // arcs.  They cost what real nodes cost to match against but never match.
  void addPriorNodes(int count, std::uint64_t seed);
  // Forgets the frames before (their tracks, the featureless bridge, the
  // closures waiting for confirmation): the next frame starts new tracks.
  // For an orientation that jumped (relocalized), where the old tracks'
  // predictions no longer hold.
  void resetTracks();
  // Fills the graph, which must still be empty (std::logic_error
  // otherwise), with what `load` makes of it (a map file), and places its
  // nodes in the bearing index.
  template <typename Load>
  void restoreGraph(Load load) {
    if (graph_.nodeCount() != 0 || framesProcessed_ != 0) {
      throw std::logic_error("MicrosnapshotStage: a map is restored into a new stage only");
    }
    load(graph_);
    reindex();
  }
  // The node, neither merged nor inactive nor a prior node (addPriorNodes),
  // whose bearing estimate is nearest `b` (INVALID when there is none).
  [[nodiscard]] Node nearestNode(const features::Bearing& b) const;

  // Places (params().places): the place the stage maps into, the place node
  // `id` belongs to (0 for nodes from before places, a map's or a
  // benchmark's), and how many places there are (merged ones not counted).
  [[nodiscard]] int currentPlace() const { return currentPlace_; }
  [[nodiscard]] int placeOf(int id) const {
    return static_cast<std::size_t>(id) < placeOf_.size() ? placeOf_[static_cast<std::size_t>(id)]
                                                          : 0;
  }
  [[nodiscard]] int placeCount() const { return livePlaces_; }
  // The place a place stands for now: itself, or the one it was found to be.
  [[nodiscard]] int placeRepresentative(int place) const;
  // A new place begins (the view left every known one: a door was walked
  // through): the nodes the current place made since frame `since` (the
  // first frame of the new place's view, mapped before the change was
  // noticed) move into it, and the stage maps into it.  Returns its number.
  int beginPlace(FrameIndex since);
  // The camera is in `place` again (a relocalization found it there); the
  // nodes made since frame `since` move into it as above.
  void enterPlace(int place, FrameIndex since);
  // Place changes: begun, entered and found by the whole-graph check.
  [[nodiscard]] int placeChanges() const { return placeChanges_; }

 private:
  struct Detection {  // one raw feature of a frame
    cv::Point2f pt;
    float response;
    int laplacian;
    int age = 1;    // frames in a row it has been seen
    int node = -1;  // its node, when it was associated in its frame
    Descriptor descriptor;
  };
  struct Frame {
    FrameIndex index = -1;
    std::int64_t t_ns = 0;
    cv::Matx33d cameraToWorld;
    std::vector<Detection> detections;
    std::vector<std::vector<int>> grid;  // detection indices by 32-px cell
    int gridCols = 0, gridRows = 0;
    std::vector<Observation> observations;
  };

  void reindex();
  // Moves the current place's nodes made since `since` into `place`.
  void relabelSince(FrameIndex since, int place);
  // The whole-graph loop check of places: the frame's persistent features
  // against the other places' nodes in `near` (the view's, every place's);
  // may change the current place.
  void checkOtherPlaces(const Frame& f, const std::vector<int>& persistent,
                        const std::vector<int>& near, const std::vector<int>& cells,
                        const features::Bearing& axis);
  void weigh(const Frame& f, const std::vector<int>& local, const std::vector<char>& claimed,
             FrameReport& report);
  void loadDetections(const FrameInput& in, Frame& f) const;
  void trackFromPrevious(Frame& f) const;
  std::vector<int> selectPersistent(const Frame& f, FrameReport& report) const;
  struct GraphMatch {
    int node = -1;               // -1: no node, the detection becomes a new one
    bool closure = false;        // a node not seen for a while: a loop closes
    bool beyondDrift = false;    // a closure the joint test must confirm first
    std::vector<int> samePlace;  // other nodes of the same point (duplicates), to merge
  };
  // What one frame matches against: the nodes near its view, as listed and
  // as the match index reads them, and, for the wide pass, whether a node is
  // near the view (by id; -1: not yet measured).
  struct LocalCandidates {
    const std::vector<int>& ids;
    MatchIndex::Local near;
    mutable std::vector<signed char> nearAxis;
  };
  // The rule of matchDistance, matchRatio and samePlace_deg.
  [[nodiscard]] MatchRule matchRule() const;
  // `open`: d's open local candidates (MatchIndex::openCandidates()), when
  // the rule allows a bound.
  GraphMatch matchGraph(const Frame& f, const Detection& d, const features::Bearing& b,
                        const LocalCandidates& local, std::span<const MatchIndex::Open> open,
                        const std::vector<char>& claimed, FrameReport& report,
                        bool wide = true) const;
  struct FarClosure {  // a closure beyond the drift, waiting for the joint test
    int detection;
    int node;
    features::Bearing bearing;
  };
  enum class Verdict { Refused, Pending, Confirmed };
  std::vector<Verdict> confirmFarClosures(const std::vector<FarClosure>& far, FrameIndex frame);
  bool staysWithItsNode(const features::Bearing& b, int node, std::int64_t t_ns) const;
  bool contextAgrees(const Frame& f, const features::Bearing& b, Node candidate) const;
  // The same for a given correction (world to world) of the estimate.
  bool contextAgrees(const Frame& f, Node candidate, const cv::Matx33d& correction) const;
  void connectToPrevious(const Frame& f, FrameReport& report);
  [[nodiscard]] bool bridgeable(std::int64_t t_ns) const;
  features::Bearing bearingOf(const Frame& f, const cv::Point2f& p) const;
  Rotation2 offsetOf(const Frame& f, const features::Bearing& b) const;
  template <typename Visit>
  void forDetectionsNear(const Frame& f, const cv::Point2f& p, double radius, Visit visit) const;

  features::PinholeCamera camera_;
  MicrosnapshotParams params_;
  double localRadius_deg_;  // nodes this close to the optical axis are matched every frame
  ViewGraph graph_;
  MatchIndex index_;  // the nodes by bearing, with their descriptors' heads
  std::mt19937_64 rng_;
  Frame previous_;
  Frame current_;
  // While the frames since have seen no node, the last frame that did: what a
  // featureless stretch is bridged from (kept only once such a stretch begins).
  struct Seen {
    FrameIndex index = -1;
    std::int64_t t_ns = 0;
    std::vector<Observation> observations;
  } lastSeen_;
  std::vector<std::int64_t> lastMiss_ns_;  // weighting: by node id
  int framesWithoutNodes_ = 0;
  int wideCursor_ = 0;
  // The correction the last frame's far closures agreed on, and in how many
  // consecutive frames up to it they did.
  struct Hypothesis {
    cv::Matx33d correction = cv::Matx33d::eye();
    FrameIndex frame = -1;
    int frames = 0;
  } farHypothesis_;
  std::int64_t framesProcessed_ = 0;
  // Places: by node id (ids past the end are place 0), each place's
  // representative, and the frame the current place was last confirmed at
  // (entered, or re-found by the whole-graph check).
  std::vector<int> placeOf_;
  std::vector<int> placeParent_{0};
  int currentPlace_ = 0, livePlaces_ = 1, placeChanges_ = 0;
  FrameIndex placeConfirmed_ = 0;
  FrameIndex viewBroke_ = 0;  // the last frame whose observations were all new
};

}  // namespace microsnap::graph
