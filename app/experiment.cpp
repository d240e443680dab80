#include "app/experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>

#include "app/json.h"
#include "app/scripted_camera.h"
#include "app/statistics.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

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

namespace {

StreamOrigin originOf(const HeadlessScript& script, const features::Orientation& start) {
  StreamOrigin o;
  o.origin_ns = 0;
  o.start = graph::toQuaternion(start);
  o.frameRate_hz = script.fps;
  o.gyroRate_hz = script.gyro.rate_hz;
  return o;
}

// One run of a script: the simulated world, the pipeline under test, the
// ground truth kept beside it, and the summary it adds up to.
class Experiment {
 public:
  explicit Experiment(const HeadlessScript& script)
      : script_(script),
        params_(pipelineParamsOf(script)),
        world_(script),
        camera_(world_.camera()),
        motion_(world_.motion()),
        pipeline_(camera_, params_, originOf(script, world_.start())) {
    for (const TargetSelection& t : script.targets) targets_.push_back(&t);
    std::stable_sort(targets_.begin(), targets_.end(),
                     [](auto* a, auto* b) { return a->at_s < b->at_s; });
  }

  [[nodiscard]] const graph::ViewGraph& graph() const { return pipeline_.stage().graph(); }

  ExperimentSummary run(const std::function<void(const FrameRecord&)>& onFrame) {
    while (auto step = world_.next()) {
      for (const graph::GyroSample& g : step->gyro) pipeline_.addGyro(g);
      s_.gyroSamples += static_cast<int>(step->gyro.size());
      if (step->dropped) {
        ++s_.droppedFrames;
        continue;
      }
      FrameRecord f = processFrame(step->k, step->t_s);
      ++s_.frames;
      if (onFrame) onFrame(f);
    }
    finish();
    return s_;
  }

 private:
  FrameRecord processFrame(int k, double t) {
    FrameRecord f;
    f.frame = k;
    f.t_s = t;
    const features::Orientation truthNow = motion_.orientationAt(t);
    f.yawTurned_deg = motion_.yawTurned_deg(t);
    f.trueYaw_deg = features::radToDeg(truthNow.yaw_rad);
    f.truePitch_deg = features::radToDeg(truthNow.pitch_rad);

    auto t0 = Clock::now();
    cv::Mat view = world_.render(t);
    f.ms.render_ms = msSince(t0);
    const auto t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    if (script_.jpegQuality > 0) {  // the real decode path, as a sender's frames take
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", view, jpeg, {cv::IMWRITE_JPEG_QUALITY, script_.jpegQuality});
      std::string why;
      std::optional<PipelineFrame> decoded = pipeline_.processEncoded(jpeg, t_ns, &why);
      if (!decoded) throw std::runtime_error("frame " + std::to_string(k) + ": " + why);
      f.pipeline = std::move(*decoded);
    } else {
      f.pipeline = pipeline_.process(view, t_ns);
    }
    f.report = f.pipeline.report;
    f.ms = StageTimes{f.ms.render_ms,
                      f.pipeline.ms.decode_ms,
                      f.pipeline.ms.features_ms,
                      f.pipeline.ms.persistence_ms,
                      f.pipeline.ms.matching_ms,
                      f.pipeline.ms.insertion_ms,
                      0.0};
    f.orientationError_deg =
        angleBetween(f.pipeline.cameraToWorld, features::cameraToWorld(truthNow));
    score(f.pipeline.keypoints, truthNow, f);
    selectTarget(t);
    route(truthNow, f);
    f.nodes = graph().nodeCount();
    f.arcs = graph().arcCount();
    times_.push_back(f.ms);
    for (const Expectation& e : script_.expectations) {
      if (e.kind == Expectation::Kind::RouteRotation && t + 1e-9 >= e.at_s &&
          std::none_of(atTimes_.begin(), atTimes_.end(),
                       [&](const auto& p) { return p.first == e.at_s; })) {
        atTimes_.emplace_back(e.at_s, f);
      }
    }
    return f;
  }

  // The frame's associations against the panorama's truth.
  void score(const std::vector<cv::KeyPoint>& keypoints, const features::Orientation& truthNow,
             FrameRecord& f) {
    for (const graph::Observation& o : f.report.observations) {
      const features::Bearing actual =
          camera_.bearingAt(cv::Point2d(keypoints[o.keypoint].pt), truthNow);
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

  // Targets take effect at their time; a bearing picks the node truly nearest it.
  void selectTarget(double t) {
    while (nextTarget_ < targets_.size() && targets_[nextTarget_]->at_s <= t + 1e-9) {
      pending_ = targets_[nextTarget_++];
    }
    if (!pending_) return;
    if (pending_->kind == TargetSelection::Kind::Node) {
      if (graph().valid(static_cast<int>(pending_->nodeId))) {
        target_ = static_cast<int>(pending_->nodeId);
        pending_ = nullptr;
      }
      return;
    }
    const features::Bearing want{features::degToRad(pending_->azimuth_deg),
                                 features::degToRad(pending_->elevation_deg)};
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t id = 0; id < truth_.bearing.size(); ++id) {
      const double d = graph::bearingDistance_deg(truth_.bearing[id], want);
      if (truth_.known[id] && d < best) {
        best = d;
        target_ = static_cast<int>(id);
      }
    }
    if (target_ >= 0) pending_ = nullptr;
  }

  void route(const features::Orientation& truthNow, FrameRecord& f) {
    if (target_ < 0) return;
    pipeline_.setTarget(target_);
    pipeline_.route(f.pipeline);
    f.route.targetSet = true;
    f.route.target = target_;
    f.route.route = f.pipeline.route;
    f.ms.route_ms = f.pipeline.ms.route_ms;
    if (!f.route.route.reachable) return;
    // The true rotation, on the route's branch (the long way round reads -300).
    const graph::Rotation2 want =
        graph::rotationBetween(trueAxis(truthNow), truth_.bearing[target_]);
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
    auto med = [&](double StageTimes::*m) {
      std::vector<double> v;
      for (const StageTimes& st : times_) v.push_back(st.*m);
      return median(v);
    };
    s_.medianMs = {med(&StageTimes::render_ms),   med(&StageTimes::decode_ms),
                   med(&StageTimes::features_ms), med(&StageTimes::persistence_ms),
                   med(&StageTimes::matching_ms), med(&StageTimes::insertion_ms),
                   med(&StageTimes::route_ms)};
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
    }
    return r;
  }

  const HeadlessScript& script_;
  PipelineParams params_;
  ScriptedCamera world_;
  const features::PinholeCamera& camera_;
  const MotionProfile& motion_;
  Pipeline pipeline_;
  Truth truth_;

  ExperimentSummary s_;
  std::vector<StageTimes> times_;
  std::vector<const TargetSelection*> targets_;
  std::size_t nextTarget_ = 0;
  const TargetSelection* pending_ = nullptr;
  int target_ = -1;
  double previousNetYaw_ = 0.0;
  bool havePreviousRoute_ = false;
  double errorSum_ = 0.0;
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
  const graph::FrameReport& r = f.report;
  o << "{\"frame\": " << f.frame << ", \"t\": " << f.t_s
    << ", \"yaw_turned_deg\": " << f.yawTurned_deg
    << ", \"orientation_error_deg\": " << f.orientationError_deg << ", \"raw\": " << r.raw
    << ", \"persistent\": " << r.persistent << ", \"considered\": " << r.considered
    << ", \"nodes\": " << f.nodes << ", \"arcs\": " << f.arcs << ", \"new\": " << r.added
    << ", \"continued\": " << r.continued << ", \"refound\": " << r.refound
    << ", \"closures_accepted\": " << r.closuresAccepted
    << ", \"closures_rejected\": " << r.closuresRejected
    << ", \"closures_implausible\": " << r.closuresImplausible
    << ", \"false_closures\": " << f.falseClosures << ", \"wrong_tracks\": " << f.wrongTracks
    << ", \"wrong_refinds\": " << f.wrongRefinds << ", \"loop_closures\": " << f.loopClosures
    << ", \"route\": ";
  if (!f.route.targetSet) {
    o << "null";
  } else if (!f.route.route.reachable) {
    o << "{\"target\": " << f.route.target
      << ", \"reachable\": false, \"why\": " << jsonString(f.pipeline.routeWhy) << "}";
  } else {
    const graph::Route& rt = f.route.route;
    o << "{\"target\": " << f.route.target
      << ", \"reachable\": true, \"length_deg\": " << rt.length_deg
      << ", \"net_yaw_deg\": " << rt.net.dyaw_deg << ", \"net_pitch_deg\": " << rt.net.dpitch_deg
      << ", \"true_yaw_deg\": " << f.route.trueYaw_deg
      << ", \"true_pitch_deg\": " << f.route.truePitch_deg
      << ", \"error_deg\": " << f.route.error_deg << ", \"hops\": " << rt.path.size() - 1
      << ", \"settled\": " << rt.settled << "}";
  }
  o << ", \"ms\": {\"decode\": " << f.ms.decode_ms << ", \"features\": " << f.ms.features_ms
    << ", \"persistence\": " << f.ms.persistence_ms << ", \"matching\": " << f.ms.matching_ms
    << ", \"insertion\": " << f.ms.insertion_ms << ", \"route\": " << f.ms.route_ms << "}}";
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
    << ", \"route_frames\": " << s.routeFrames << ", \"heuristic_scale\": " << s.heuristicScale
    << ", \"graph_digest\": \"" << s.graphDigest << "\""
    << ", \"median_ms\": {\"render\": " << s.medianMs.render_ms
    << ", \"decode\": " << s.medianMs.decode_ms << ", \"features\": " << s.medianMs.features_ms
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
