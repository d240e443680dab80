// The processing every mode shares (live, replay, headless): image bytes in,
// decode, U-SURF, the microsnapshot stage, the route to the target; gyro
// readings in, the orientation tracker.  One class so the three modes cannot
// drift apart: given the same frames and readings they build the same graph.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <future>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "app/pipeline/target_plan.h"
#include "features/camera_model.h"
#include "features/usurf.h"
#include "graph/clock_offset.h"
#include "graph/gyro_calibration.h"
#include "graph/microsnapshot.h"
#include "graph/orientation_tracker.h"
#include "graph/param_table.h"
#include "graph/rotation_fusion.h"
#include "graph/route.h"
#include "graph/route_tree.h"
#include "graph/vision_rotation.h"
#include "place/keyframe_memory.h"
#include "place/place_recognizer.h"

namespace microsnap::app {

// What runs besides the stage's own parameters (set by `param` lines too).
struct PipelineParams {
  // U-SURF as our speed and quality targets were measured: threshold 1000, 3
  // octaves of 2 layers (Bay's four filter sizes per octave), the strongest
  // 300 per frame (thesis: 200-300 raw).
  features::UsurfParams usurf{.hessianThreshold = 1000.0, .nOctaveLayers = 2, .maxKeypoints = 300};
  graph::RouteAlgorithm routeAlgorithm = graph::RouteAlgorithm::Dijkstra;
  // 1: the route is read off a shortest-path tree to the target, updated each
  // frame by the arcs that changed (graph/route_tree.h); 0: searched anew each
  // frame with routeAlgorithm.  The same lengths either way.
  int routeTree = 1;
  graph::MicrosnapshotParams stage;
  int priorNodes = 0;  // benchmarks: random nodes added before the first frame
  // With a gyroscope: its turn per frame fused with vision's (graph/rotation_fusion.h);
  // 0: the calibrated gyro's alone.
  int fuseVision = 1;
  // Without a gyroscope: while vision cannot measure (a featureless or blurred
  // view), the turn goes on at the rate vision last measured for at most this
  // long, then the orientation is held.  0: held at once.
  double visionCoast_s = 2.0;
  // U-SURF describes the view turned upright (app/pipeline/derolled_features.h)
  // when the estimate's roll is at least this; 180: never.
  double derollFrom_deg = 5.0;
  // The keyframe memory (every spacing_deg of new view) and "where am I?"
  // against it (place/).
  place::KeyframeMemoryParams keyframes;
  place::PlaceRecognitionParams place;
  // A relocalization runs on its own thread; its answer is taken this many
  // frames after the frame it localizes (waited for if not ready), so that
  // every mode takes it at the same frame and runs repeat exactly.
  int relocalizeFrames = 3;
  // Tracking is lost when a frame with features re-finds none of the nodes
  // the map has in its view: at once after a frame that re-found some, else
  // after this many such frames in a row.
  int lostAfterFrames = 12;

  // Sets a pipeline or stage parameter by name (pipelineParamTable()'s rules,
  // then graph::stageParamTable()'s); std::invalid_argument if unknown or bad.
  void set(const std::string& name, const std::string& value);
};

// The pipeline's own parameters (app/pipeline/pipeline_params.cpp); the
// stage's are graph::stageParamTable().  Defaults are the struct's.
std::span<const graph::ParamRow<PipelineParams>> pipelineParamTable();
// Every parameter set() takes, the pipeline's then the stage's, two lines
// each (name, values, default; what it does): `microsnap help params`, and
// the list in docs/HEADLESS.md.
std::string parametersHelp();

struct StageTimes {
  double render_ms = 0, decode_ms = 0, features_ms = 0, vision_ms = 0, persistence_ms = 0,
         matching_ms = 0, insertion_ms = 0, route_ms = 0;
  [[nodiscard]] double pipeline_ms() const {  // what a live frame costs: not the rendering
    return decode_ms + features_ms + vision_ms + persistence_ms + matching_ms + insertion_ms +
           route_ms;
  }
};

// Where the stream's clock and orientation start, and how fast it runs.
struct StreamOrigin {
  std::int64_t origin_ns = 0;                                 // time at which `start` holds
  Eigen::Quaterniond start = Eigen::Quaterniond::Identity();  // camera-to-world
  double frameRate_hz = 0;  // nominal; 0 unknown (frames are then numbered one by one)
  double gyroRate_hz = 0;   // nominal; 0: no gyroscope
};

// Whether the orientation is known in the map's frame.
enum class Localization {
  Tracking,      // known: frames are mapped
  Relocalizing,  // lost; the first answer from the keyframe memory is on its way
  Lost,          // the last answer was "unknown"; the next is on its way
};
const char* localizationName(Localization l);  // "localized", "relocalizing", "lost"

struct LocalizationState {
  Localization state = Localization::Tracking;
  std::string lostBecause;  // what made tracking lost (a map loaded, a view not re-found)
  // The last answer taken, and the frame it localized (-1: none yet).
  std::optional<place::PlaceEstimate> last;
  graph::FrameIndex answered = -1;
  double lastQuery_ms = 0;        // its time on its thread
  double lastCorrection_deg = 0;  // how far the answer moved the orientation
  int queries = 0;                // answers taken
  int relocalizations = 0;        // of them, known: the orientation re-anchored
};

// The state in words, as the window shows it: "localized (certainty 0.97,
// relocalized 2 times)", "relocalizing: 40 nodes in view, none re-found",
// "lost: the last answer was unknown (certainty 0.12)".
std::string describe(const LocalizationState& l);

struct PipelineFrame {
  graph::FrameIndex index = 0;  // from the timestamps: lost frames leave gaps
  std::int64_t t_ns = 0;
  cv::Matx33d cameraToWorld;            // the orientation estimate used for this frame
  // The rotation vision measured since the previous frame: without a
  // gyroscope it gives the orientation (not ok: the orientation went on at the
  // last measured rate, visionCoasted, or was held); with one it calibrates the gyro.
  std::optional<graph::VisionRotation> vision;
  bool visionCoasted = false;
  double derolled_deg = 0;  // the roll the features were described upright from (0: as seen)
  // With a gyroscope: its bias and scale as estimated so far (from vision).
  std::optional<graph::GyroCalibrationState> gyroCalibration;
  // With a gyroscope and fusion on, from the second frame: how the gyro's
  // turn and vision's were fused.
  std::optional<graph::FusedTurn> fusion;
  bool gyroGap = false;                 // readings were missing since the previous frame
  cv::Mat image;                        // the gray frame the features were found in
  std::vector<cv::KeyPoint> keypoints;  // U-SURF's, indexed by the report's observations
  graph::FrameReport report;
  int nodes = 0, arcs = 0;
  int target = -1;  // node id, -1 none
  graph::Route route;
  std::string routeWhy;         // when a target is set and unreachable: why, in words
  bool routeAcrossGap = false;  // the route starts from the last nodes seen (featureless view)
  // Places (stage parameter `places`): the one mapped into after this frame,
  // how many there are, and how many doors the route goes through (arcs
  // between nodes of two places).
  int place = 0, places = 1, routeDoors = 0;
  // Whether the stage mapped this frame (not while lost), and where the
  // localization stands after it; whether it became a keyframe.
  bool mapped = true;
  LocalizationState localization;
  bool keyframe = false;
  int keyframes = 0;
  StageTimes ms;
};

// Why a frame was not processed (the caller counts it by cause).
enum class FrameRefusal {
  None,
  NotAnImage,  // not an image file, or a corrupt one
  WrongSize,   // not the camera's size (seen in the header, before decoding)
  BadTime,     // not after the previous frame, or not a time of this stream
};

// What process() made of a frame: the frame, its features, the stage's report
// and the route to the target; or the refusal and its cause.
struct PipelineResult {
  FrameRefusal refusal = FrameRefusal::None;
  std::string cause;                   // the refusal's, in words
  std::optional<PipelineFrame> frame;  // set exactly when refusal is None
  explicit operator bool() const { return refusal == FrameRefusal::None; }
  PipelineFrame& operator*() { return *frame; }
  PipelineFrame* operator->() { return &*frame; }
};

class Pipeline {
 public:
  // Throws std::invalid_argument with problemWith's cause.
  Pipeline(const features::PinholeCamera& camera, const PipelineParams& params,
           const StreamOrigin& origin);
  // Why a stream's camera (with its lens distortion, when it has one) or
  // rates cannot be mapped, or empty: the stream's own numbers, bounded
  // before anything is sized or divided by them.
  static std::string problemWith(const features::PinholeCamera& camera, const StreamOrigin& origin,
                                 const std::array<double, 4>* distortion = nullptr);

  // Radial-tangential lens distortion (k1 k2 p1 p2): frames are undistorted
  // onto the same pinhole camera before features are found.
  // With k3, OpenCV's 5-term model (k1 k2 p1 p2 k3), within +-net::kMaxRadial.
  void setLensDistortion(const std::array<double, 4>& k1k2p1p2, double k3 = 0);

  // A gyro reading on the stream's clock, in time order.  A gap longer than
  // 1.5 nominal periods is a gap, flagged on the next frame and counted; up to
  // kMaxBridge_s it is bridged by the last rate (the thesis's rule) held to the
  // last point of the nominal grid before the new reading.  Readings that
  // cannot be a gyroscope's are refused and counted (gyroImplausible): a rate
  // beyond net::kMaxAngularRate_rad_s on an axis, or a time more than
  // kMaxTimeJump_s past the stream's clock (the later of the last reading, the
  // last frame and the origin).  The work per reading is bounded whatever its
  // time says.
  void addGyro(const graph::GyroSample& sample);
  static constexpr double kMaxBridge_s = 1.0;
  static constexpr double kMaxTimeJump_s = 60.0;
  // A frame or reading more than this from the stream's origin is refused: a
  // stream lasts less than a day, and an origin (a hello's, a recording's)
  // that far from its frames is not theirs.
  static constexpr double kMaxOriginOffset_s = 86400.0;

  // Decodes an image file (JPEG, PNG) to gray and processes it.  An image
  // of another size than the camera's is refused from its header.
  PipelineResult processEncoded(std::span<const std::uint8_t> bytes, std::int64_t t_ns);
  // Processes a gray 8-bit image of the camera's size taken at t_ns (after
  // every earlier frame).  Its index follows from the nominal frame rate;
  // `index` overrides it.  The target plan is applied, then the frame routed.
  PipelineResult process(const cv::Mat& gray, std::int64_t t_ns,
                         std::optional<graph::FrameIndex> index = {});

  // The frame (the last processed) routed again to the current target: a
  // click while no frame comes routes at once.  No frame may have come since.
  void reroute(PipelineFrame& f) { route(f); }
  [[nodiscard]] std::string whyUnreachable(const graph::Route& r) const;

  // The targets to apply from the next frame on, each at its time.
  void setTargetPlan(TargetPlan plan);
  // The target by node id at once (-1 clears it), replacing the plan: a click.
  void setTarget(int nodeId);
  [[nodiscard]] int target() const { return target_; }

  [[nodiscard]] const graph::MicrosnapshotStage& stage() const { return stage_; }
  [[nodiscard]] const place::KeyframeMemory& keyframes() const { return memory_; }
  [[nodiscard]] const LocalizationState& localization() const { return localization_; }
  // Starts on a saved map: `load` fills the (still empty) graph and keyframe
  // memory before the first frame; the orientation is then unknown in the
  // map's frame until the first frame is relocalized.  std::logic_error
  // after a frame.
  void restoreMap(const std::function<void(graph::ViewGraph&, place::KeyframeMemory&)>& load);
  // Sets a stage parameter by name from the next frame on (std::invalid_argument if bad).
  void setStageParam(const std::string& name, const std::string& value);
  [[nodiscard]] const features::PinholeCamera& camera() const { return camera_; }
  [[nodiscard]] std::int64_t gyroReadings() const { return gyroReadings_; }
  [[nodiscard]] std::int64_t gyroBridged() const { return gyroBridged_; }
  [[nodiscard]] std::int64_t gyroGaps() const { return gyroGaps_; }
  [[nodiscard]] std::int64_t gyroRejected() const { return tracker_.outOfOrderSamples(); }
  // Gaps longer than kMaxBridge_s (counted in gyroGaps too), and readings refused.
  [[nodiscard]] std::int64_t gyroUnbridged() const { return gyroUnbridged_; }
  // Whether the orientation comes from vision (the stream has no gyroscope).
  [[nodiscard]] bool visionOrientation() const { return visionDrives_; }
  // With a gyroscope: its bias and scale estimated from vision so far.
  [[nodiscard]] const graph::GyroCalibrationState& gyroCalibration() const {
    return calibration_.state();
  }
  // Readings integrated into no frame yet (bounded: see OrientationTracker::kMaxPending).
  [[nodiscard]] std::size_t gyroPending() const { return tracker_.pendingSamples(); }
  [[nodiscard]] std::int64_t gyroImplausible() const { return gyroImplausible_; }
  // With a gyroscope: its clock against the camera's (graph/clock_offset.h),
  // estimated from the raw readings and vision's turns of the first
  // kClockOffsetWindow_s of frames, and of each window after it until one
  // shows it (a still or steadily turning camera cannot).  None before the
  // first window is complete.  An offset of kApplyClockOffset_ms or more is
  // applied from then on: each reading's time less the offset (below it, an
  // eighth of a frame at 24 fps, within what the estimate can tell from 0,
  // nothing changes): a frame's orientation is then the gyro's at the frame's
  // time plus the offset.
  [[nodiscard]] const std::optional<graph::ClockOffset>& clockOffset() const {
    return clockOffset_;
  }
  // The shift applied to the readings' times, ms (0: none).
  [[nodiscard]] double clockShift_ms() const { return static_cast<double>(clockShift_ns_) / 1e6; }
  static constexpr double kClockOffsetWindow_s = 10.0;
  static constexpr double kApplyClockOffset_ms = 5.0;
  static constexpr std::size_t kMaxClockOffsetReadings = 200000;  // 10 s at 20 kHz

 private:
  // Keeps the frame's interval for the clock offset's estimate, and makes it
  // once the window is complete.
  void collectClockOffset(const PipelineFrame& f, std::int64_t t_ns);
  [[nodiscard]] std::int64_t onGyroClock(std::int64_t t_ns) const;  // a frame's time, shifted
  [[nodiscard]] bool estimatingClockOffset() const {
    return !visionDrives_ && !(clockOffset_ && clockOffset_->ok);
  }
  graph::FrameIndex indexFor(std::int64_t t_ns);
  void applyPlan(double t_s);
  void route(PipelineFrame& f);
  // Relocalization: takes an answer that is due, sends a query when lost,
  // watches a mapped frame for a loss, keeps keyframes.
  void takeAnswer(const PipelineFrame& f);
  void askWhere(const PipelineFrame& f, const graph::FrameInput& in,
                const Eigen::Quaterniond& odometry);
  void watchTracking(PipelineFrame& f, const graph::FrameInput& in,
                     const Eigen::Quaterniond& odometry);
  place::Keyframe keyframeOf(const graph::FrameInput& in) const;

  features::PinholeCamera camera_;
  PipelineParams params_;
  StreamOrigin origin_;
  graph::OrientationTracker tracker_;
  // Frame-to-frame vision: without a gyroscope the orientation (visionDrives_),
  // with one the measure its bias and scale are estimated from, on the raw
  // readings' own integration (rawTracker_); tracker_ integrates them corrected.
  std::optional<graph::VisionRotationEstimator> vision_;
  bool visionDrives_ = false;
  Eigen::Quaterniond visionOrientation_ = Eigen::Quaterniond::Identity();
  // The orientation and time of the frame vision measures from, the rate it
  // measured last (camera frame, rad/s) and when.
  Eigen::Quaterniond visionReference_ = Eigen::Quaterniond::Identity();
  std::int64_t visionReference_ns_ = 0;
  Eigen::Vector3d visionRate_ = Eigen::Vector3d::Zero();
  std::optional<std::int64_t> visionMeasured_ns_;
  graph::OrientationTracker rawTracker_;
  graph::GyroCalibration calibration_;
  // The clock offset's window: raw readings, vision's turns from the frame it
  // measured from (the last reference) to the frame; and the estimate.
  std::vector<graph::GyroSample> offsetGyro_;
  std::vector<graph::VisionInterval> offsetVision_;
  std::optional<std::int64_t> visionFrom_ns_;
  std::optional<graph::ClockOffset> clockOffset_;
  std::int64_t clockShift_ns_ = 0;
  bool clockShiftedSinceFrame_ = false;
  std::optional<Eigen::Quaterniond> rawAtLastFrame_;
  graph::RotationFusion fusion_;
  std::optional<Eigen::Quaterniond> fusedOrientation_, gyroAtLastFrame_;
  void feedTrackers(const graph::GyroSample& raw);
  features::Usurf usurf_;
  graph::MicrosnapshotStage stage_;
  place::KeyframeMemory memory_;
  LocalizationState localization_;
  // The map's frame from the odometry's (the gyro's or vision's): identity
  // until a relocalization re-anchors it.
  Eigen::Quaterniond mapFromOdometry_ = Eigen::Quaterniond::Identity();
  struct Query {
    graph::FrameIndex frame = 0, answerAt = 0;
    Eigen::Quaterniond odometry;  // the odometry's orientation at the frame
    std::future<std::pair<place::PlaceEstimate, double>> answer;  // and its time, ms
  };
  std::optional<Query> query_;
  int unfound_ = 0;    // mapped frames in a row that re-found nothing in view
  int lastFound_ = 0;  // nodes the last mapped frame continued or re-found
  graph::RoutePlanner planner_;
  graph::RouteTree routeTree_;
  int target_ = -1;
  int standIn_ = -1;  // for an inactive target: the active node nearest it
  TargetPlan plan_;
  std::size_t nextRequest_ = 0;           // plan_'s first request not yet due
  std::optional<TargetRequest> pending_;  // due, waiting for a node to choose
  std::optional<graph::GyroSample> lastGyro_;
  bool gapSinceFrame_ = false;
  std::int64_t gyroReadings_ = 0, gyroBridged_ = 0, gyroGaps_ = 0, gyroUnbridged_ = 0,
               gyroImplausible_ = 0;
  std::optional<std::int64_t> lastFrame_ns_;
  graph::FrameIndex lastIndex_ = -1;
  cv::Mat undistortX_, undistortY_;
};

// A digest of the graph (bearings, descriptors' first values, arcs and their
// rotations), to compare two runs: equal graphs give equal digests.
std::string graphDigest(const graph::ViewGraph& g);

}  // namespace microsnap::app
