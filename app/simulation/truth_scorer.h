// Ground-truth scoring, one for every source that knows where its camera
// really looked: a headless script's virtual camera, and a recording with a
// ground truth (EuRoC's state_groundtruth_estimate0).  Frame by frame it
// keeps each node's true bearing at its first observation and scores what the
// pipeline made of the frame: the orientation estimate's error, closures that
// join places farther apart than a bound (false closures), tracks and
// re-finds that wander, loops closed, and the route's rotation against the
// true rotation to the target's first sighting.  The script grammar's
// `expect` lines are judged on the scores, so `microsnap headless` and
// `microsnap replay --expect` pass or fail alike.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "app/pipeline/pipeline.h"
#include "app/recording/recording.h"
#include "app/simulation/script.h"

namespace microsnap::app {

struct RouteRecord {
  bool targetSet = false;
  int target = -1;
  graph::Route route;
  double trueYaw_deg = 0, truePitch_deg = 0;  // on the route's branch (yaw +-360 k)
  double error_deg = 0;                       // |net - true| as a 2-D rotation
};

struct FrameRecord {
  int frame = 0;
  double t_s = 0;
  double yawTurned_deg = 0;  // by the true motion
  double trueYaw_deg = 0, truePitch_deg = 0;
  double orientationError_deg = 0;  // the orientation estimate (gyro or vision) against the truth
  PipelineFrame pipeline;           // what the shared pipeline made of the frame
  graph::FrameReport report;        // = pipeline.report
  int nodes = 0, arcs = 0;
  int falseClosures = 0;  // in this frame: closures merging places farther apart than the bound
  int wrongTracks = 0;    // continued observations farther than the bound from their node's place
  int wrongRefinds = 0;   // short-gap re-finds farther than the bound from their node's place
  int loopClosures = 0;   // accepted closures of nodes first seen >= 180 deg of turning ago
  int falseMerges = 0;    // duplicates merged whose first sightings were of two places
  RouteRecord route;
  StageTimes ms;
};

struct ExpectationResult {
  Expectation expectation;
  bool passed = false;
  std::string detail;
};

struct ExperimentSummary {
  int frames = 0, droppedFrames = 0, gyroSamples = 0;
  int nodes = 0, arcs = 0;
  // Weighting (thesis 6.4): nodes neither merged nor inactive at the end;
  // nodes made from a script's `person` (a new node's bearing on the patch,
  // within 1 degree) and how many of them are still active.
  int activeNodes = 0, personNodes = 0, personNodesActive = 0;
  // Places (a script's `panorama NAME`, `door`, `enter`): the places the
  // camera truly was in and the doors it walked through; the sub-graphs the
  // stage made (`places` parameter) and its place changes; observations of a
  // node made in another true place (a false closure across places: counted
  // by no_false_closures); nodes whose sub-graph is not the one most of their
  // true place's nodes are in; and arcs joining nodes of two true places (the
  // doors' arcs, which routes cross).
  int placesVisited = 1, doorPassages = 0, places = 1, placeChanges = 0;
  int crossPlaceMatches = 0, nodesInWrongPlace = 0, doorArcs = 0;
  int closuresAccepted = 0, closuresRejected = 0, closuresImplausible = 0;
  int falseClosures = 0, loopClosures = 0, wrongTracks = 0, wrongRefinds = 0;
  int nodesMerged = 0, falseMerges = 0;  // duplicates merged; of them, of two places
  double firstLoopClosureAt_deg = -1;    // yaw turned when the first loop closed
  double routeSwitchAt_deg = -1;         // yaw turned when the route jumped to the short way
  double routeErrorMean_deg = 0, routeErrorMax_deg = 0;
  int routeFrames = 0;
  // The orientation estimate (gyro or vision) against the truth, over the frames.
  double orientationErrorMean_deg = 0, orientationErrorMax_deg = 0;
  double orientationErrorFinal_deg = 0;
  double drift_deg_per_min = 0;  // the final error over the time scored (0 under a second)
  // How much of the sphere the camera truly saw, square degrees (1-degree
  // cells of azimuth and elevation, each weighted by its area): nodes per
  // 100 of them measures how many nodes one place gets (duplicates).
  double viewCovered_sqdeg = 0;
  double nodesPer100SqDeg = 0;  // the graph's nodes at the last frame scored, per 100 of them
  // With a gyro: its bias and scale as estimated from vision by the end, and
  // where known (a script's gyro) the true ones.
  std::optional<graph::GyroCalibrationState> gyroCalibration;
  std::optional<graph::ClockOffset> clockOffset;  // the pipeline's estimate, once made
  double clockShift_ms = 0;                       // and the shift it applied
  // Relocalization: frames not mapped (lost), answers taken and of them
  // known, the keyframes kept, and the last answer's time on its thread.
  int framesNotMapped = 0, relocalizationQueries = 0, relocalizations = 0, keyframes = 0;
  double lastQuery_ms = 0;
  struct GyroTruth {
    Eigen::Vector3d bias_rad_s = Eigen::Vector3d::Zero();
    double scale = 1.0;
  };
  std::optional<GyroTruth> gyroTrue;
  double heuristicScale = 1.0;
  std::string graphDigest;  // equal for equal graphs (see app/pipeline.h)
  StageTimes medianMs;
  std::vector<ExpectationResult> expectations;
  [[nodiscard]] bool passed() const;
};

// [{"line", "kind", "passed", "detail"}, ...] as the summaries print them.
std::string expectationsJson(const std::vector<ExpectationResult>& results);

// Where the camera is, for a virtual camera that moves inside its panorama's
// sphere (a script's `room` and `move`); the default is the centre of a
// sphere at infinity, where only the orientation matters.
struct TrueViewpoint {
  cv::Vec3d position_m{0, 0, 0};
  double roomRadius_m = 0;  // 0: at infinity
};

class TruthScorer {
 public:
  // Two observations of one node whose true bearings differ by more than
  // `sameBearing_deg` are of two places.  A panorama's camera turns about its
  // centre, where 1 degree holds; a real camera also moves, and near points
  // then change their bearing without any mistake of the stage.
  explicit TruthScorer(double sameBearing_deg = 1.0) : sameBearing_deg_(sameBearing_deg) {}

  // Scores one processed frame: `f.pipeline`, `f.report`, `f.t_s` and
  // `f.yawTurned_deg` set; `trueCameraToWorld` in the estimate's world.
  // Fills f's scores and its route's truth.
  // A camera away from the centre (`at`) sees each point of the sphere at a
  // bearing of its own; a node's place is then the point's bearing from the
  // centre, and the route's true rotation is to where the target's point
  // is seen from here.
  void add(const features::PinholeCamera& camera, const cv::Matx33d& trueCameraToWorld,
           FrameRecord& f, const TrueViewpoint& at = {});
  // The scores over every frame added, into s (the other members are the caller's).
  void summarize(ExperimentSummary& s) const;
  // Judged on the scores so far; `s` as summarize() left it.
  [[nodiscard]] ExpectationResult evaluate(const Expectation& e, const ExperimentSummary& s) const;
  // Marks the first frame at or after each RouteRotation expectation's time.
  void watch(const std::vector<Expectation>& expectations) { watched_ = expectations; }

  [[nodiscard]] double sameBearing_deg() const { return sameBearing_deg_; }

 private:
  void scoreObservations(const features::PinholeCamera& camera, const cv::Matx33d& truthNow,
                         FrameRecord& f);
  void scoreRoute(const cv::Matx33d& truthNow, FrameRecord& f);
  void cover(const features::PinholeCamera& camera, const cv::Matx33d& truthNow);
  static void evaluateGyro(const Expectation& e, const ExperimentSummary& s, ExpectationResult& r);

  // The place a ray of the view falls on (the panorama's point, as its
  // bearing from the centre), and the bearing a place is seen at from here.
  [[nodiscard]] features::Bearing placeOf(const cv::Vec3d& worldRay) const;
  [[nodiscard]] features::Bearing seenFromHere(const features::Bearing& place) const;

  double sameBearing_deg_;
  TrueViewpoint at_;  // the frame being added's
  // By node id: the true bearing and yaw turned at the first observation;
  // known is false for nodes never observed (a benchmark's prior nodes).
  std::vector<features::Bearing> bearing_;
  std::vector<double> firstYawTurned_deg_;
  std::vector<char> known_;
  std::vector<char> covered_ = std::vector<char>(360 * 180, 0);  // [elevation row][azimuth]
  int lastNodes_ = 0;
  ExperimentSummary s_;  // the scores' members only
  double previousNetYaw_ = 0.0;
  bool havePreviousRoute_ = false;
  double errorSum_ = 0.0, orientationErrorSum_ = 0.0;
  double first_s_ = 0.0, last_s_ = 0.0;
  std::vector<Expectation> watched_;
  std::vector<std::pair<double, FrameRecord>> atTimes_;  // first frame at each expectation time
};

// A recording's ground truth as the scorer wants it: turned into the
// estimate's world (the two agree at the first frame with a truth, whatever
// each calls its world), and the yaw turned since, summed frame by frame from
// the true optical axis's azimuth.
class RecordingTruth {
 public:
  // `recording` must outlive this.
  explicit RecordingTruth(const Recording& recording) : recording_(recording) {}
  [[nodiscard]] bool hasTruth() const { return !recording_.truth().empty(); }
  // The truth at the frame (nullopt outside the truth's time, or within
  // 50 ms of no truth sample) and the yaw turned up to it.
  std::optional<std::pair<cv::Matx33d, double>> at(const PipelineFrame& f);
  // The gyro calibration's bias error against the truth's bias at the last
  // frame where the calibration applied, deg/s (nullopt: none).
  [[nodiscard]] const std::optional<double>& gyroBiasError_deg_s() const { return biasError_; }
  [[nodiscard]] int unscored() const { return unscored_; }

 private:
  const Recording& recording_;
  std::optional<Eigen::Quaterniond> align_;  // estimate world <- truth world
  std::optional<double> lastAzimuth_deg_;
  double yawTurned_deg_ = 0;
  int unscored_ = 0;
  std::optional<double> biasError_;
};

// A recording replayed and scored against its ground truth, as `microsnap
// replay` prints it.
class RecordingScore {
 public:
  // `recording` must outlive this.  `sameBearing_deg` as TruthScorer's.
  RecordingScore(const Recording& recording, double sameBearing_deg,
                 std::vector<Expectation> expectations = {});
  [[nodiscard]] bool hasTruth() const { return truth_.hasTruth(); }
  // A processed frame, t_s into the recording.
  void add(const Pipeline& pipeline, const PipelineFrame& f, double t_s);
  // The scores so far: "null" without a truth, else {"frames_scored",
  // "frames_unscored", "same_place_deg", "orientation_error_mean_deg",
  // "..._max_deg", "..._final_deg", "drift_deg_per_min", closures and tracks
  // as headless counts them, the route's error, and with a gyro calibration
  // and a true bias "gyro_bias_error_deg_s"}.
  [[nodiscard]] std::string json() const;
  [[nodiscard]] ExperimentSummary summary() const;  // the scores' members
  [[nodiscard]] std::vector<ExpectationResult> evaluate() const;

 private:
  RecordingTruth truth_;
  TruthScorer scorer_;
  std::vector<Expectation> expectations_;
  std::optional<graph::ClockOffset> clockOffset_;  // the pipeline's, as of the last frame
};

}  // namespace microsnap::app
