#include "app/simulation/experiment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>

#include "app/report/json.h"
#include "app/report/statistics.h"
#include "app/simulation/script_items.h"
#include "app/stream/frame_json.h"
#include "app/stream/stream_processor.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

namespace {

features::Bearing trueAxis(const features::Orientation& o) {
  return features::bearingOf(features::cameraToWorld(o) * cv::Vec3d(0, 0, 1));
}

// Angle between two rotation matrices, degrees.
double angleBetween(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d r = a.t() * b;
  const double c = std::clamp((r(0, 0) + r(1, 1) + r(2, 2) - 1.0) / 2.0, -1.0, 1.0);
  return features::radToDeg(std::acos(c));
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
  }
  return "?";
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

// Ground truth kept beside the stage, by node id.
struct Truth {
  std::vector<features::Bearing> bearing;  // true bearing at the first observation
  std::vector<double> firstYawTurned_deg;
  std::vector<char> known;  // false for benchmark prior nodes, never observed
};

}  // namespace

bool ExperimentSummary::passed() const {
  return std::all_of(expectations.begin(), expectations.end(),
                     [](const ExpectationResult& e) { return e.passed; });
}

PipelineParams pipelineParamsOf(const HeadlessScript& script) {
  PipelineParams params;
  params.stage.seed = script.seed;
  for (const ScriptParam& p : script.params) {
    try {
      params.set(p.name, p.value);
    } catch (const std::invalid_argument& e) {
      throw ScriptError(script.path, p.line, e.what());
    }
  }
  return params;
}

TargetPlan targetPlanOf(const HeadlessScript& script) {
  std::vector<TargetRequest> requests;
  for (const TargetSelection& t : script.targets) {
    TargetRequest r;
    r.at_s = t.at_s;
    if (t.kind == TargetSelection::Kind::Node) {
      r.node = static_cast<int>(t.nodeId);
    } else {
      r.bearing =
          features::Bearing{features::degToRad(t.azimuth_deg), features::degToRad(t.elevation_deg)};
    }
    requests.push_back(r);
  }
  return TargetPlan(std::move(requests));
}

namespace {

// One run of a script: its virtual camera's stream items through the
// StreamProcessor every mode runs, and, observing each processed frame, the
// ground truth kept beside the stage and the summary it adds up to.
class Experiment {
 public:
  explicit Experiment(const HeadlessScript& script)
      : script_(script),
        items_(script),
        processor_(pipelineParamsOf(script), targetPlanOf(script), {},
                   [this](const std::string& w) { warnings_.push_back(w); }) {
    processor_.setFrameHook([this](const Pipeline& p, const PipelineFrame& f) { observe(p, f); });
  }

  ExperimentSummary run(const std::function<void(const FrameRecord&)>& onFrame) {
    onFrame_ = onFrame;
    while (auto item = items_.next()) {
      const bool frame = std::holds_alternative<net::FrameItem>(*item);
      const std::int64_t before = processor_.counts().frames;
      if (!processor_.consume(std::move(*item))) break;
      if (frame && processor_.counts().frames == before) {  // our own renderer's frame refused
        throw std::runtime_error(warnings_.empty() ? "a frame was refused" : warnings_.back());
      }
    }
    if (!processor_.pipeline()) {  // the script's camera or rates refused
      throw std::runtime_error(warnings_.empty() ? "the stream never started" : warnings_.back());
    }
    s_.droppedFrames = items_.dropped();
    s_.gyroSamples = static_cast<int>(items_.gyroReadings());
    finish();
    return s_;
  }

 private:
  [[nodiscard]] const graph::ViewGraph& graph() const {
    return processor_.pipeline()->stage().graph();
  }

  void observe(const Pipeline& pipeline, const PipelineFrame& frame) {
    FrameRecord f;
    f.frame = static_cast<int>(frame.index);
    f.t_s = items_.secondsOf(frame.t_ns);
    const FrameTruth truth = *items_.truthAt(frame.t_ns);
    const features::Orientation& truthNow = truth.camera;
    f.yawTurned_deg = truth.yawTurned_deg;
    f.trueYaw_deg = features::radToDeg(truthNow.yaw_rad);
    f.truePitch_deg = features::radToDeg(truthNow.pitch_rad);
    f.pipeline = frame;
    f.report = frame.report;
    f.ms = frame.ms;
    f.ms.render_ms = items_.render_ms();
    f.orientationError_deg = angleBetween(frame.cameraToWorld, features::cameraToWorld(truthNow));
    orientationErrorSum_ += f.orientationError_deg;
    s_.orientationErrorMax_deg = std::max(s_.orientationErrorMax_deg, f.orientationError_deg);
    score(pipeline.camera(), frame.keypoints, truthNow, f);
    route(truthNow, f);
    f.nodes = frame.nodes;
    f.arcs = frame.arcs;
    times_.push_back(f.ms);
    for (const Expectation& e : script_.expectations) {
      if (e.kind == Expectation::Kind::RouteRotation && f.t_s + 1e-9 >= e.at_s &&
          std::none_of(atTimes_.begin(), atTimes_.end(),
                       [&](const auto& p) { return p.first == e.at_s; })) {
        atTimes_.emplace_back(e.at_s, f);
      }
    }
    ++s_.frames;
    if (onFrame_) onFrame_(f);
  }

  // The frame's associations against the panorama's truth.
  void score(const features::PinholeCamera& camera, const std::vector<cv::KeyPoint>& keypoints,
             const features::Orientation& truthNow, FrameRecord& f) {
    for (const graph::Observation& o : f.report.observations) {
      const features::Bearing actual =
          camera.bearingAt(cv::Point2d(keypoints[o.keypoint].pt), truthNow);
      const auto id = static_cast<std::size_t>(o.node);
      if (o.kind == graph::Association::New) {
        truth_.bearing.resize(std::max(truth_.bearing.size(), id + 1));
        truth_.firstYawTurned_deg.resize(truth_.bearing.size());
        truth_.known.resize(truth_.bearing.size(), 0);
        truth_.bearing[id] = actual;
        truth_.firstYawTurned_deg[id] = f.yawTurned_deg;
        truth_.known[id] = 1;
      } else if (graph::bearingDistance_deg(actual, truth_.bearing[id]) > 1.0) {
        // A node now stands for two places: a false closure, or a wrong track.
        (o.loopClosure
             ? f.falseClosures
             : (o.kind == graph::Association::Continued ? f.wrongTracks : f.wrongRefinds))++;
      }
      if (o.loopClosure && std::abs(f.yawTurned_deg - truth_.firstYawTurned_deg[id]) >= 180.0) {
        ++f.loopClosures;
      }
    }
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
  void route(const features::Orientation& truthNow, FrameRecord& f) {
    const int target = f.pipeline.target;
    if (target < 0) return;
    f.route.targetSet = true;
    f.route.target = target;
    f.route.route = f.pipeline.route;
    const auto id = static_cast<std::size_t>(target);
    if (!f.route.route.reachable || id >= truth_.known.size() || !truth_.known[id]) return;
    // The true rotation, on the route's branch (the long way round reads -300).
    const graph::Rotation2 want = graph::rotationBetween(trueAxis(truthNow), truth_.bearing[id]);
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

  void finish() {
    s_.nodes = graph().nodeCount();
    s_.arcs = graph().arcCount();
    s_.heuristicScale = graph().heuristicScale();
    s_.graphDigest = graphDigest(graph());
    s_.routeErrorMean_deg = s_.routeFrames > 0 ? errorSum_ / s_.routeFrames : 0.0;
    s_.orientationErrorMean_deg = s_.frames > 0 ? orientationErrorSum_ / s_.frames : 0.0;
    if (!processor_.pipeline()->visionOrientation()) {
      s_.gyroCalibration = processor_.pipeline()->gyroCalibration();
    }
    auto med = [&](double StageTimes::*m) {
      std::vector<double> v;
      for (const StageTimes& st : times_) v.push_back(st.*m);
      return median(v);
    };
    s_.medianMs = {.render_ms = med(&StageTimes::render_ms),
                   .decode_ms = med(&StageTimes::decode_ms),
                   .features_ms = med(&StageTimes::features_ms),
                   .vision_ms = med(&StageTimes::vision_ms),
                   .persistence_ms = med(&StageTimes::persistence_ms),
                   .matching_ms = med(&StageTimes::matching_ms),
                   .insertion_ms = med(&StageTimes::insertion_ms),
                   .route_ms = med(&StageTimes::route_ms)};
    for (const Expectation& e : script_.expectations) s_.expectations.push_back(evaluate(e));
  }

  [[nodiscard]] ExpectationResult evaluate(const Expectation& e) const {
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
          r.detail = "route yaw " + fmt(net) + " deg at t=" + fmt(it->second.t_s) +
                     " s (expected " + fmt(e.value_deg) + " +- " + fmt(e.tolerance_deg) +
                     "; true " + fmt(it->second.route.trueYaw_deg) + ")";
        }
        break;
      }
      case Expectation::Kind::LoopClosedBy:
        r.passed =
            s_.firstLoopClosureAt_deg >= 0 && std::abs(s_.firstLoopClosureAt_deg) <= e.value_deg;
        r.detail = s_.firstLoopClosureAt_deg >= 0
                       ? "first loop closed at " + fmt(s_.firstLoopClosureAt_deg) + " deg turned"
                       : "no loop closed";
        break;
      case Expectation::Kind::NoFalseClosures:
        r.passed = s_.falseClosures == 0;
        r.detail = std::to_string(s_.falseClosures) + " false closures of " +
                   std::to_string(s_.closuresAccepted) + " accepted";
        break;
      case Expectation::Kind::RouteErrorBelow:
        r.passed = s_.routeFrames > 0 && s_.routeErrorMean_deg <= e.value_deg;
        r.detail = s_.routeFrames > 0 ? "route error " + fmt(s_.routeErrorMean_deg) +
                                            " deg on average over " +
                                            std::to_string(s_.routeFrames) + " frames (at most " +
                                            fmt(e.value_deg) + ")"
                                      : "no frame had a route";
        break;
      case Expectation::Kind::OrientationErrorBelow:
        r.passed = s_.frames > 0 && s_.orientationErrorMax_deg <= e.value_deg;
        r.detail = "orientation error at most " + fmt(s_.orientationErrorMax_deg) +
                   " deg (mean " + fmt(s_.orientationErrorMean_deg) + "; at most " +
                   fmt(e.value_deg) + " expected)";
        break;
    }
    return r;
  }

  const HeadlessScript& script_;
  ScriptItems items_;
  StreamProcessor processor_;
  std::vector<std::string> warnings_;
  std::function<void(const FrameRecord&)> onFrame_;
  Truth truth_;

  ExperimentSummary s_;
  std::vector<StageTimes> times_;
  double previousNetYaw_ = 0.0;
  bool havePreviousRoute_ = false;
  double errorSum_ = 0.0, orientationErrorSum_ = 0.0;
  std::vector<std::pair<double, FrameRecord>> atTimes_;  // first frame at each expectation time
};

}  // namespace

ExperimentSummary runExperiment(const HeadlessScript& script,
                                const std::function<void(const FrameRecord&)>& onFrame) {
  return Experiment(script).run(onFrame);
}

std::string frameJson(const FrameRecord& f) {
  std::ostringstream o;
  o.precision(6);
  o << "{\"frame\": " << f.frame << ", \"t\": " << f.t_s
    << ", \"yaw_turned_deg\": " << f.yawTurned_deg
    << ", \"orientation_error_deg\": " << f.orientationError_deg << ", ";
  reportMembers(o, f.pipeline);
  o << ", \"false_closures\": " << f.falseClosures << ", \"wrong_tracks\": " << f.wrongTracks
    << ", \"wrong_refinds\": " << f.wrongRefinds << ", \"loop_closures\": " << f.loopClosures
    << ", ";
  routeMember(o, f.pipeline, false, [&](std::ostream& out) {
    out << ", \"true_yaw_deg\": " << f.route.trueYaw_deg
        << ", \"true_pitch_deg\": " << f.route.truePitch_deg
        << ", \"error_deg\": " << f.route.error_deg;
  });
  o << ", ";
  stageTimesMember(o, f.ms);
  o << "}";
  return o.str();
}

std::string summaryJson(const HeadlessScript& script, const ExperimentSummary& s) {
  std::ostringstream o;
  o.precision(6);
  o << "{\"summary\": true, \"script\": " << jsonString(script.path)
    << ", \"passed\": " << (s.passed() ? "true" : "false") << ", \"frames\": " << s.frames
    << ", \"dropped_frames\": " << s.droppedFrames << ", \"gyro_samples\": " << s.gyroSamples
    << ", \"nodes\": " << s.nodes << ", \"arcs\": " << s.arcs
    << ", \"closures_accepted\": " << s.closuresAccepted
    << ", \"closures_rejected\": " << s.closuresRejected
    << ", \"closures_implausible\": " << s.closuresImplausible
    << ", \"false_closures\": " << s.falseClosures << ", \"wrong_tracks\": " << s.wrongTracks
    << ", \"wrong_refinds\": " << s.wrongRefinds << ", \"loop_closures\": " << s.loopClosures
    << ", \"first_loop_closure_at_deg\": " << s.firstLoopClosureAt_deg
    << ", \"route_switch_at_deg\": " << s.routeSwitchAt_deg
    << ", \"route_error_mean_deg\": " << s.routeErrorMean_deg
    << ", \"route_error_max_deg\": " << s.routeErrorMax_deg
    << ", \"orientation_error_mean_deg\": " << s.orientationErrorMean_deg
    << ", \"orientation_error_max_deg\": " << s.orientationErrorMax_deg;
  if (s.gyroCalibration) {
    // The estimate, then the script's own gyro beside it.
    gyroCalibrationMember(o, *s.gyroCalibration);
    const GyroModel& g = script.gyro;
    o << ", \"gyro_true\": {\"bias_deg_s\": [" << g.bias_deg_s[0] << ", " << g.bias_deg_s[1] << ", "
      << g.bias_deg_s[2] << "], \"scale\": " << g.scale << "}";
  }
  o << ", \"route_frames\": " << s.routeFrames << ", \"heuristic_scale\": " << s.heuristicScale
    << ", \"graph_digest\": \"" << s.graphDigest << "\""
    << ", \"median_ms\": {\"render\": " << s.medianMs.render_ms
    << ", \"decode\": " << s.medianMs.decode_ms << ", \"features\": " << s.medianMs.features_ms
    << ", \"vision\": " << s.medianMs.vision_ms
    << ", \"persistence\": " << s.medianMs.persistence_ms
    << ", \"matching\": " << s.medianMs.matching_ms
    << ", \"insertion\": " << s.medianMs.insertion_ms << ", \"route\": " << s.medianMs.route_ms
    << ", \"pipeline\": " << s.medianMs.pipeline_ms() << "}, \"expectations\": [";
  for (std::size_t i = 0; i < s.expectations.size(); ++i) {
    const ExpectationResult& e = s.expectations[i];
    o << (i ? ", " : "") << "{\"line\": " << e.expectation.line << ", \"kind\": \""
      << kindName(e.expectation.kind) << "\", \"passed\": " << (e.passed ? "true" : "false")
      << ", \"detail\": " << jsonString(e.detail) << "}";
  }
  o << "]}";
  return o.str();
}

}  // namespace microsnap::app
