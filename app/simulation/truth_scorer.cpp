#include "app/simulation/truth_scorer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "app/report/json.h"
#include "app/simulation/panorama_camera.h"

namespace microsnap::app {

namespace {

// Angle between two rotation matrices, degrees.
double angleBetween(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d r = a.t() * b;
  const double c = std::clamp((r(0, 0) + r(1, 1) + r(2, 2) - 1.0) / 2.0, -1.0, 1.0);
  return features::radToDeg(std::acos(c));
}

features::Bearing opticalAxis(const cv::Matx33d& cameraToWorld) {
  return features::bearingOf(cameraToWorld * cv::Vec3d(0, 0, 1));
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

const char* kindName(Expectation::Kind k) {
  switch (k) {
    case Expectation::Kind::RouteRotation:
      return "route_rotation";
    case Expectation::Kind::LoopClosedBy:
      return "loop_closed";
    case Expectation::Kind::NoFalseClosures:
      return "no_false_closures";
    case Expectation::Kind::RouteErrorBelow:
      return "route_error";
    case Expectation::Kind::OrientationErrorBelow:
      return "orientation_error";
    case Expectation::Kind::GyroBiasWithin:
      return "gyro_bias";
    case Expectation::Kind::GyroScaleWithin:
      return "gyro_scale";
    case Expectation::Kind::ClockOffsetWithin:
      return "clock_offset";
    case Expectation::Kind::RelocalizedBy:
      return "relocalized";
  }
  return "?";
}

}  // namespace

std::string expectationsJson(const std::vector<ExpectationResult>& results) {
  std::string o = "[";
  for (std::size_t i = 0; i < results.size(); ++i) {
    const ExpectationResult& e = results[i];
    o += (i ? ", " : "");
    o += "{\"line\": " + std::to_string(e.expectation.line) + ", \"kind\": \"" +
         kindName(e.expectation.kind) + "\", \"passed\": " + (e.passed ? "true" : "false") +
         ", \"detail\": " + jsonString(e.detail) + "}";
  }
  return o + "]";
}

bool ExperimentSummary::passed() const {
  return std::all_of(expectations.begin(), expectations.end(),
                     [](const ExpectationResult& e) { return e.passed; });
}

features::Bearing TruthScorer::placeOf(const cv::Vec3d& worldRay) const {
  if (at_.roomRadius_m <= 0) return features::bearingOf(worldRay);
  return PanoramaCamera::pointSeen(at_.position_m, worldRay, at_.roomRadius_m);
}

features::Bearing TruthScorer::seenFromHere(const features::Bearing& place) const {
  if (at_.roomRadius_m <= 0) return place;
  return features::bearingOf(at_.roomRadius_m * features::directionOf(place) - at_.position_m);
}

void TruthScorer::add(const features::PinholeCamera& camera, const cv::Matx33d& trueCameraToWorld,
                      FrameRecord& f, const TrueViewpoint& at) {
  at_ = at;
  if (s_.frames == 0) first_s_ = f.t_s;
  last_s_ = f.t_s;
  ++s_.frames;
  f.orientationError_deg = angleBetween(f.pipeline.cameraToWorld, trueCameraToWorld);
  orientationErrorSum_ += f.orientationError_deg;
  s_.orientationErrorMax_deg = std::max(s_.orientationErrorMax_deg, f.orientationError_deg);
  s_.orientationErrorFinal_deg = f.orientationError_deg;
  scoreObservations(camera, trueCameraToWorld, f);
  scoreRoute(trueCameraToWorld, f);
  cover(camera, trueCameraToWorld);
  lastNodes_ = f.pipeline.nodes;
  if (!f.pipeline.mapped) ++s_.framesNotMapped;
  for (const Expectation& e : watched_) {
    const bool atTime =
        e.kind == Expectation::Kind::RouteRotation || e.kind == Expectation::Kind::RelocalizedBy;
    if (atTime && f.t_s + 1e-9 >= e.at_s &&
        std::none_of(atTimes_.begin(), atTimes_.end(),
                     [&](const auto& p) { return p.first == e.at_s; })) {
      atTimes_.emplace_back(e.at_s, f);
    }
  }
}

// The frame's associations against the truth.
void TruthScorer::scoreObservations(const features::PinholeCamera& camera,
                                    const cv::Matx33d& truthNow, FrameRecord& f) {
  const std::vector<cv::KeyPoint>& keypoints = f.pipeline.keypoints;
  for (const graph::Observation& o : f.report.observations) {
    const features::Bearing actual =
        placeOf(truthNow * camera.ray(cv::Point2d(keypoints[o.keypoint].pt)));
    const auto id = static_cast<std::size_t>(o.node);
    if (o.kind == graph::Association::New || id >= known_.size() || !known_[id]) {
      bearing_.resize(std::max(bearing_.size(), id + 1));
      firstYawTurned_deg_.resize(bearing_.size());
      known_.resize(bearing_.size(), 0);
      bearing_[id] = actual;
      firstYawTurned_deg_[id] = f.yawTurned_deg;
      known_[id] = 1;
      continue;
    }
    if (graph::bearingDistance_deg(actual, bearing_[id]) > sameBearing_deg_) {
      // A node now stands for two places: a false closure, or a wrong track.
      (o.loopClosure
           ? f.falseClosures
           : (o.kind == graph::Association::Continued ? f.wrongTracks : f.wrongRefinds))++;
    }
    if (o.loopClosure && std::abs(f.yawTurned_deg - firstYawTurned_deg_[id]) >= 180.0) {
      ++f.loopClosures;
    }
  }
  // A merge says two nodes are one point: two places if their first
  // sightings' true bearings are farther apart than the bound.
  for (const auto& [gone, keep] : f.report.merges) {
    const auto a = static_cast<std::size_t>(gone), b = static_cast<std::size_t>(keep);
    if (a < known_.size() && b < known_.size() && known_[a] && known_[b] &&
        graph::bearingDistance_deg(bearing_[a], bearing_[b]) > sameBearing_deg_) {
      ++f.falseMerges;
    }
  }
  s_.nodesMerged += static_cast<int>(f.report.merges.size());
  s_.falseMerges += f.falseMerges;
  s_.falseClosures += f.falseClosures;
  s_.wrongTracks += f.wrongTracks;
  s_.wrongRefinds += f.wrongRefinds;
  s_.loopClosures += f.loopClosures;
  if (f.loopClosures > 0 && s_.firstLoopClosureAt_deg < 0) {
    s_.firstLoopClosureAt_deg = f.yawTurned_deg;
  }
  s_.closuresAccepted += f.report.closuresAccepted;
  s_.closuresRejected += f.report.closuresRejected;
  s_.closuresImplausible += f.report.closuresImplausible;
}

// The route the pipeline found, scored against the truth at the target's
// first sight (a benchmark's prior nodes have none).
void TruthScorer::scoreRoute(const cv::Matx33d& truthNow, FrameRecord& f) {
  const int target = f.pipeline.target;
  if (target < 0) return;
  f.route.targetSet = true;
  f.route.target = target;
  f.route.route = f.pipeline.route;
  const auto id = static_cast<std::size_t>(target);
  if (!f.route.route.reachable || id >= known_.size() || !known_[id]) return;
  // The true rotation, on the route's branch (the long way round reads -300).
  const graph::Rotation2 want =
      graph::rotationBetween(opticalAxis(truthNow), seenFromHere(bearing_[id]));
  const double net = f.route.route.net.dyaw_deg;
  f.route.trueYaw_deg = want.dyaw_deg + 360.0 * std::round((net - want.dyaw_deg) / 360.0);
  f.route.truePitch_deg = want.dpitch_deg;
  f.route.error_deg =
      std::hypot(net - f.route.trueYaw_deg, f.route.route.net.dpitch_deg - f.route.truePitch_deg);
  errorSum_ += f.route.error_deg;
  s_.routeErrorMax_deg = std::max(s_.routeErrorMax_deg, f.route.error_deg);
  ++s_.routeFrames;
  // The route jumps to the other way round: |net yaw| falls by more than 180.
  if (havePreviousRoute_ && s_.routeSwitchAt_deg < 0 &&
      std::abs(previousNetYaw_) - std::abs(net) > 180.0) {
    s_.routeSwitchAt_deg = f.yawTurned_deg;
  }
  previousNetYaw_ = net;
  havePreviousRoute_ = true;
}

// The 1-degree cells the view falls on, from its pixels 8 apart (at most 0.9
// degree apart at the usual focal lengths) and its last row and column.
void TruthScorer::cover(const features::PinholeCamera& camera, const cv::Matx33d& truthNow) {
  constexpr int kStep = 8;
  auto mark = [&](double x, double y) {
    const features::Bearing b = placeOf(truthNow * camera.ray(cv::Point2d(x, y)));
    const double az = std::floor(features::radToDeg(b.azimuth_rad) + 180.0);
    const double el = std::floor(90.0 - features::radToDeg(b.elevation_rad));
    if (!(az >= 0 && el >= 0)) return;  // NaN
    const int a = std::min(359, static_cast<int>(az)), e = std::min(179, static_cast<int>(el));
    covered_[static_cast<std::size_t>(e) * 360 + static_cast<std::size_t>(a)] = 1;
  };
  for (int y = 0;; y = std::min(y + kStep, camera.height - 1)) {
    for (int x = 0;; x = std::min(x + kStep, camera.width - 1)) {
      mark(x, y);
      if (x == camera.width - 1) break;
    }
    if (y == camera.height - 1) break;
  }
}

void TruthScorer::summarize(ExperimentSummary& s) const {
  double area = 0;
  for (int e = 0; e < 180; ++e) {
    // The cell between elevations 90 - e and 89 - e: (sin top - sin bottom) rad of it.
    const double cell = features::radToDeg(std::sin(features::degToRad(90.0 - e)) -
                                           std::sin(features::degToRad(89.0 - e)));
    int n = 0;
    for (int a = 0; a < 360; ++a) n += covered_[static_cast<std::size_t>(e) * 360 + a];
    area += n * cell;
  }
  s.viewCovered_sqdeg = area;
  s.nodesPer100SqDeg = area > 0 ? 100.0 * lastNodes_ / area : 0.0;
  s.frames = s_.frames;
  s.framesNotMapped = s_.framesNotMapped;
  s.closuresAccepted = s_.closuresAccepted;
  s.closuresRejected = s_.closuresRejected;
  s.closuresImplausible = s_.closuresImplausible;
  s.falseClosures = s_.falseClosures;
  s.nodesMerged = s_.nodesMerged;
  s.falseMerges = s_.falseMerges;
  s.loopClosures = s_.loopClosures;
  s.wrongTracks = s_.wrongTracks;
  s.wrongRefinds = s_.wrongRefinds;
  s.firstLoopClosureAt_deg = s_.firstLoopClosureAt_deg;
  s.routeSwitchAt_deg = s_.routeSwitchAt_deg;
  s.routeFrames = s_.routeFrames;
  s.routeErrorMax_deg = s_.routeErrorMax_deg;
  s.routeErrorMean_deg = s_.routeFrames > 0 ? errorSum_ / s_.routeFrames : 0.0;
  s.orientationErrorMax_deg = s_.orientationErrorMax_deg;
  s.orientationErrorMean_deg = s_.frames > 0 ? orientationErrorSum_ / s_.frames : 0.0;
  s.orientationErrorFinal_deg = s_.orientationErrorFinal_deg;
  const double seconds = last_s_ - first_s_;
  s.drift_deg_per_min = seconds >= 1.0 ? s_.orientationErrorFinal_deg / seconds * 60.0 : 0.0;
}

ExpectationResult TruthScorer::evaluate(const Expectation& e, const ExperimentSummary& s) const {
  ExpectationResult r{e, false, ""};
  switch (e.kind) {
    case Expectation::Kind::RouteRotation: {
      const auto it = std::find_if(atTimes_.begin(), atTimes_.end(),
                                   [&](const auto& p) { return p.first == e.at_s; });
      if (it == atTimes_.end() || !it->second.route.route.reachable) {
        r.detail = "no route at t=" + fmt(e.at_s) + " s";
        if (it != atTimes_.end() && !it->second.pipeline.routeWhy.empty()) {
          r.detail += ": " + it->second.pipeline.routeWhy;
        }
      } else {
        const double net = it->second.route.route.net.dyaw_deg;
        r.passed = std::abs(net - e.value_deg) <= e.tolerance_deg;
        r.detail = "route yaw " + fmt(net) + " deg at t=" + fmt(it->second.t_s) + " s (expected " +
                   fmt(e.value_deg) + " +- " + fmt(e.tolerance_deg) + "; true " +
                   fmt(it->second.route.trueYaw_deg) + ")";
      }
      break;
    }
    case Expectation::Kind::LoopClosedBy:
      r.passed = s.firstLoopClosureAt_deg >= 0 && std::abs(s.firstLoopClosureAt_deg) <= e.value_deg;
      r.detail = s.firstLoopClosureAt_deg >= 0
                     ? "first loop closed at " + fmt(s.firstLoopClosureAt_deg) + " deg turned"
                     : "no loop closed";
      break;
    case Expectation::Kind::NoFalseClosures:
      // A false merge joins two places as a false closure does.
      r.passed = s.falseClosures == 0 && s.falseMerges == 0 && s.crossPlaceMatches == 0;
      r.detail = std::to_string(s.falseClosures) + " false closures of " +
                 std::to_string(s.closuresAccepted) + " accepted, " +
                 std::to_string(s.falseMerges) + " false merges of " +
                 std::to_string(s.nodesMerged) + " (places more than " + fmt(sameBearing_deg_) +
                 " deg apart)";
      if (s.doorPassages > 0 || s.crossPlaceMatches > 0) {
        r.detail += ", " + std::to_string(s.crossPlaceMatches) +
                    " observations of nodes made in another room";
      }
      break;
    case Expectation::Kind::RouteErrorBelow:
      r.passed = s.routeFrames > 0 && s.routeErrorMean_deg <= e.value_deg;
      r.detail = s.routeFrames > 0 ? "route error " + fmt(s.routeErrorMean_deg) +
                                         " deg on average over " + std::to_string(s.routeFrames) +
                                         " frames (at most " + fmt(e.value_deg) + ")"
                                   : "no frame had a route";
      break;
    case Expectation::Kind::OrientationErrorBelow:
      r.passed = s.frames > 0 && s.orientationErrorMax_deg <= e.value_deg;
      r.detail = "orientation error at most " + fmt(s.orientationErrorMax_deg) + " deg (mean " +
                 fmt(s.orientationErrorMean_deg) + "; at most " + fmt(e.value_deg) + " expected)";
      break;
    case Expectation::Kind::GyroBiasWithin:
    case Expectation::Kind::GyroScaleWithin:
      evaluateGyro(e, s, r);
      break;
    case Expectation::Kind::RelocalizedBy: {
      const auto it = std::find_if(atTimes_.begin(), atTimes_.end(),
                                   [&](const auto& p) { return p.first == e.at_s; });
      if (it == atTimes_.end()) {
        r.detail = "no frame at t=" + fmt(e.at_s) + " s";
        break;
      }
      const FrameRecord& f = it->second;
      const LocalizationState& l = f.pipeline.localization;
      const bool localized = l.state == Localization::Tracking && l.relocalizations > 0;
      r.passed = localized && f.orientationError_deg <= e.value_deg;
      r.detail = std::string(localized ? "relocalized" : localizationName(l.state)) +
                 " at t=" + fmt(f.t_s) + " s after " + std::to_string(l.relocalizations) + " of " +
                 std::to_string(l.queries) + " answers, orientation error " +
                 fmt(f.orientationError_deg) + " deg (at most " + fmt(e.value_deg) + " expected)";
      if (l.last) r.detail += ", last certainty " + fmt(l.last->certainty);
      break;
    }
    case Expectation::Kind::ClockOffsetWithin:
      if (!s.clockOffset) {
        r.detail = "no clock offset estimated (no gyro, or fewer than 10 s of frames)";
      } else if (!s.clockOffset->ok) {
        r.detail = "the clock offset could not be estimated: " + s.clockOffset->why;
      } else {
        r.passed = std::abs(s.clockOffset->offset_ms - e.value_deg) <= e.tolerance_deg;
        r.detail = "gyro clock offset " + fmt(s.clockOffset->offset_ms) + " ms (expected " +
                   fmt(e.value_deg) + " +- " + fmt(e.tolerance_deg) + ")";
      }
      break;
  }
  return r;
}

// The calibration's final estimate against the gyro's truth, axis by axis.
void TruthScorer::evaluateGyro(const Expectation& e, const ExperimentSummary& s,
                               ExpectationResult& r) {
  if (!s.gyroCalibration || !s.gyroTrue) {
    r.detail = "no gyro calibration to judge (a stream without a gyro, or no true gyro known)";
    return;
  }
  const graph::GyroCalibrationState& c = *s.gyroCalibration;
  const char* axes = "xyz";
  const bool bias = e.kind == Expectation::Kind::GyroBiasWithin;
  double worst = 0;
  std::string each, unjudged;
  int judged = 0;
  for (int i = 0; i < 3; ++i) {
    // A scale is judged where the motion could show it to the tolerance: an
    // axis it turned little about has a standard error above half of it.
    if (!bias && !(c.scaleFitted[static_cast<std::size_t>(i)] &&
                   100.0 * c.scaleSigma[i] <= 0.5 * e.value_deg)) {
      unjudged += std::string(unjudged.empty() ? "" : ", ") + axes[i] + " (standard error " +
                  fmt(100.0 * c.scaleSigma[i]) + " %)";
      continue;
    }
    const double error =
        bias ? features::radToDeg(std::abs(c.bias_rad_s[i] - s.gyroTrue->bias_rad_s[i]))
             : 100.0 * std::abs(c.scale[i] - s.gyroTrue->scale);
    worst = std::max(worst, error);
    each += std::string(each.empty() ? "" : ", ") + axes[i] + " " + fmt(error);
    ++judged;
  }
  const std::string notJudged =
      unjudged.empty() ? "" : "; not judged, too little turn to show it: " + unjudged;
  if (judged == 0) {
    r.detail = "no axis turned enough for its scale to be judged" + notJudged;
    return;
  }
  r.passed = c.applied && worst <= e.value_deg;
  r.detail = std::string(bias ? "bias off by " : "scale off by ") + each +
             (bias ? " deg/s" : " %") + " (at most " + fmt(e.value_deg) + ")" + notJudged +
             (c.applied ? "" : "; the calibration never applied");
}

std::optional<std::pair<cv::Matx33d, double>> RecordingTruth::at(const PipelineFrame& f) {
  if (!hasTruth()) return std::nullopt;
  const std::optional<Eigen::Quaterniond> truth = recording_.trueCameraToWorld(f.t_ns);
  if (!truth) {
    ++unscored_;
    return std::nullopt;
  }
  if (!align_) align_ = (graph::toQuaternion(f.cameraToWorld) * truth->conjugate()).normalized();
  const cv::Matx33d aligned = graph::toMatx((*align_ * *truth).normalized());
  // Yaw turned: the optical axis's azimuth, unwrapped frame by frame.
  const double azimuth = features::radToDeg(opticalAxis(aligned).azimuth_rad);
  if (lastAzimuth_deg_) {
    yawTurned_deg_ += std::remainder(azimuth - *lastAzimuth_deg_, 360.0);
  }
  lastAzimuth_deg_ = azimuth;
  if (f.gyroCalibration && f.gyroCalibration->applied) {
    if (const auto bias = recording_.trueGyroBias(f.t_ns)) {
      biasError_ = features::radToDeg((f.gyroCalibration->bias_rad_s - *bias).norm());
    }
  }
  return std::pair{aligned, yawTurned_deg_};
}

RecordingScore::RecordingScore(const Recording& recording, double sameBearing_deg,
                               std::vector<Expectation> expectations)
    : truth_(recording), scorer_(sameBearing_deg), expectations_(std::move(expectations)) {
  scorer_.watch(expectations_);
}

void RecordingScore::add(const Pipeline& pipeline, const PipelineFrame& f, double t_s) {
  clockOffset_ = pipeline.clockOffset();
  const auto truth = truth_.at(f);
  if (!truth) return;
  FrameRecord r;
  r.frame = static_cast<int>(f.index);
  r.t_s = t_s;
  r.yawTurned_deg = truth->second;
  r.pipeline = f;
  r.report = f.report;
  scorer_.add(pipeline.camera(), truth->first, r);
}

ExperimentSummary RecordingScore::summary() const {
  ExperimentSummary s;
  scorer_.summarize(s);
  s.clockOffset = clockOffset_;
  return s;
}

std::vector<ExpectationResult> RecordingScore::evaluate() const {
  const ExperimentSummary s = summary();
  std::vector<ExpectationResult> out;
  for (const Expectation& e : expectations_) out.push_back(scorer_.evaluate(e, s));
  return out;
}

std::string RecordingScore::json() const {
  if (!hasTruth()) return "null";
  const ExperimentSummary s = summary();
  std::ostringstream o;
  o.precision(6);
  o << "{\"frames_scored\": " << s.frames << ", \"frames_unscored\": " << truth_.unscored()
    << ", \"same_place_deg\": " << scorer_.sameBearing_deg()
    << ", \"orientation_error_mean_deg\": " << s.orientationErrorMean_deg
    << ", \"orientation_error_max_deg\": " << s.orientationErrorMax_deg
    << ", \"orientation_error_final_deg\": " << s.orientationErrorFinal_deg
    << ", \"drift_deg_per_min\": " << s.drift_deg_per_min
    << ", \"view_covered_sq_deg\": " << s.viewCovered_sqdeg
    << ", \"nodes_per_100_sq_deg\": " << s.nodesPer100SqDeg
    << ", \"closures_accepted\": " << s.closuresAccepted
    << ", \"false_closures\": " << s.falseClosures << ", \"nodes_merged\": " << s.nodesMerged
    << ", \"false_merges\": " << s.falseMerges << ", \"wrong_tracks\": " << s.wrongTracks
    << ", \"wrong_refinds\": " << s.wrongRefinds << ", \"loop_closures\": " << s.loopClosures
    << ", \"first_loop_closure_at_deg\": " << s.firstLoopClosureAt_deg
    << ", \"route_frames\": " << s.routeFrames
    << ", \"route_error_mean_deg\": " << s.routeErrorMean_deg
    << ", \"route_error_max_deg\": " << s.routeErrorMax_deg;
  if (truth_.gyroBiasError_deg_s()) {
    o << ", \"gyro_bias_error_deg_s\": " << *truth_.gyroBiasError_deg_s();
  }
  o << "}";
  return o.str();
}

}  // namespace microsnap::app
