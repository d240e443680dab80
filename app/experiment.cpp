#include "app/experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>

#include "app/json.h"
#include "app/motion.h"
#include "app/panorama_camera.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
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

void PipelineParams::set(const std::string& name, const std::string& value) {
  auto number = [&](double lo, double hi) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != value.size() || !std::isfinite(v) || v < lo || v > hi) {
      throw std::invalid_argument("parameter " + name + ": '" + value + "' is not a number in [" +
                                  fmt(lo) + ", " + fmt(hi) + "]");
    }
    return v;
  };
  if (name == "hessianThreshold") {
    hessianThreshold = number(0, 1e9);
  } else if (name == "rawFeatures") {
    rawFeatures = static_cast<int>(number(1, 100000));
  } else if (name == "priorNodes") {
    priorNodes = static_cast<int>(number(0, 1e7));
  } else if (name == "routeAlgorithm") {
    if (value == "dijkstra") {
      routeAlgorithm = graph::RouteAlgorithm::Dijkstra;
    } else if (value == "astar") {
      routeAlgorithm = graph::RouteAlgorithm::AStar;
    } else {
      throw std::invalid_argument("parameter routeAlgorithm: '" + value +
                                  "' is neither dijkstra nor astar");
    }
  } else {
    stage.set(name, value);
  }
}

bool ExperimentSummary::passed() const {
  return std::all_of(expectations.begin(), expectations.end(),
                     [](const ExpectationResult& e) { return e.passed; });
}

ExperimentSummary runExperiment(const HeadlessScript& script,
                                const std::function<void(const FrameRecord&)>& onFrame) {
  PipelineParams params;
  params.stage.seed = script.seed;
  for (const ScriptParam& p : script.params) {
    try {
      params.set(p.name, p.value);
    } catch (const std::invalid_argument& e) {
      throw ScriptError(script.path, p.line, e.what());
    }
  }
  const auto camera =
      features::PinholeCamera::fromHorizontalFov(script.width, script.height, script.hfov_deg);
  const PanoramaCamera pano = PanoramaCamera::load(script.panorama, camera);
  const features::Orientation start = features::Orientation::fromDegrees(
      script.startYaw_deg, script.startPitch_deg, script.startRoll_deg);
  const MotionProfile motion(start, script.motion);
  graph::OrientationTracker tracker(graph::toQuaternion(start), 0);
  std::mt19937_64 gyroRng(script.seed * 2654435761u + 1), dropRng(script.seed + 99);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  features::UsurfParams up;
  up.hessianThreshold = params.hessianThreshold;
  up.nOctaveLayers = 2;
  up.maxKeypoints = params.rawFeatures;
  features::Usurf usurf(up);
  graph::MicrosnapshotStage stage(camera, params.stage);
  stage.addPriorNodes(params.priorNodes, script.seed + 7);
  graph::RoutePlanner planner;
  Truth truth;

  ExperimentSummary s;
  std::vector<StageTimes> times;
  std::vector<const TargetSelection*> targets;
  for (const TargetSelection& t : script.targets) targets.push_back(&t);
  std::stable_sort(targets.begin(), targets.end(),
                   [](auto* a, auto* b) { return a->at_s < b->at_s; });
  std::size_t nextTarget = 0;
  const TargetSelection* pendingTarget = nullptr;
  int target = -1;
  double previousNetYaw = 0;
  bool havePreviousRoute = false;
  std::vector<FrameRecord> atTimes;  // the first frame at or after each expectation time
  std::vector<std::pair<double, FrameRecord>> snapshots;
  double errorSum = 0;

  const int frameCount = static_cast<int>(std::floor(motion.duration_s() * script.fps + 1e-9)) + 1;
  double lastGyro_s = 0.0;
  for (int k = 0; k < frameCount; ++k) {
    const double t = k / script.fps;
    const auto t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    // The gyro keeps streaming whether or not the frame arrives.
    for (const graph::GyroSample& g : simulateGyro(motion, script.gyro, lastGyro_s, t, gyroRng)) {
      tracker.addGyro(g);
      ++s.gyroSamples;
    }
    lastGyro_s = t;
    if (k > 0 && unit(dropRng) < script.frameDropProbability) {
      ++s.droppedFrames;
      continue;
    }
    FrameRecord f;
    f.frame = k;
    f.t_s = t;
    const features::Orientation truthNow = motion.orientationAt(t);
    f.yawTurned_deg = motion.yawTurned_deg(t);
    f.trueYaw_deg = features::radToDeg(truthNow.yaw_rad);
    f.truePitch_deg = features::radToDeg(truthNow.pitch_rad);

    auto t0 = Clock::now();
    cv::Mat view = pano.render(truthNow);
    f.ms.render_ms = msSince(t0);
    if (script.jpegQuality > 0) {
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", view, jpeg, {cv::IMWRITE_JPEG_QUALITY, script.jpegQuality});
      t0 = Clock::now();
      view = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
      f.ms.decode_ms = msSince(t0);
    }
    const cv::Matx33d estimate = graph::toMatx(tracker.orientationAt(t_ns));
    f.orientationError_deg = angleBetween(estimate, features::cameraToWorld(truthNow));

    graph::FrameInput in;
    in.frame = k;
    in.t_ns = t_ns;
    in.cameraToWorld = estimate;
    t0 = Clock::now();
    usurf.detectAndCompute(view, cv::noArray(), in.keypoints, in.descriptors);
    f.ms.features_ms = msSince(t0);
    f.report = stage.process(in);
    f.ms.persistence_ms = f.report.persistence_ms;
    f.ms.matching_ms = f.report.matching_ms;
    f.ms.insertion_ms = f.report.insertion_ms;

    // Score the frame's associations against the panorama's truth.
    for (const graph::Observation& o : f.report.observations) {
      const features::Bearing actual =
          camera.bearingAt(cv::Point2d(in.keypoints[o.keypoint].pt), truthNow);
      if (o.kind == graph::Association::New) {
        truth.bearing.resize(static_cast<std::size_t>(o.node) + 1);
        truth.firstYawTurned_deg.resize(static_cast<std::size_t>(o.node) + 1);
        truth.known.resize(static_cast<std::size_t>(o.node) + 1, 0);
        truth.known[o.node] = 1;
        truth.bearing[o.node] = actual;
        truth.firstYawTurned_deg[o.node] = f.yawTurned_deg;
      } else if (graph::bearingDistance_deg(actual, truth.bearing[o.node]) > 1.0) {
        if (getenv("MS_DEBUG") && o.loopClosure) fprintf(stderr, "FALSE frame=%d node=%d first=%lld off=%.2f px=(%.0f,%.0f) size=%.1f orient_err=%.2f pitch=%.1f\n", k, o.node, (long long)stage.graph().firstFrame(stage.graph().nodeFromId(o.node)), graph::bearingDistance_deg(actual, truth.bearing[o.node]), in.keypoints[o.keypoint].pt.x, in.keypoints[o.keypoint].pt.y, in.keypoints[o.keypoint].size, f.orientationError_deg, f.truePitch_deg);
        // A node now stands for two places: a false closure, or a wrong track.
        (o.loopClosure
             ? f.falseClosures
             : (o.kind == graph::Association::Continued ? f.wrongTracks : f.wrongRefinds))++;
      }
      if (o.loopClosure) {
        if (std::abs(f.yawTurned_deg - truth.firstYawTurned_deg[o.node]) >= 180.0) ++f.loopClosures;
      }
    }
    s.falseClosures += f.falseClosures;
    s.wrongTracks += f.wrongTracks;
    s.wrongRefinds += f.wrongRefinds;
    s.loopClosures += f.loopClosures;
    if (f.loopClosures > 0 && s.firstLoopClosureAt_deg < 0)
      s.firstLoopClosureAt_deg = f.yawTurned_deg;
    s.closuresAccepted += f.report.closuresAccepted;
    s.closuresRejected += f.report.closuresRejected;
    s.closuresImplausible += f.report.closuresImplausible;

    // Targets take effect at their time; a bearing picks the node truly nearest it.
    while (nextTarget < targets.size() && targets[nextTarget]->at_s <= t + 1e-9) {
      pendingTarget = targets[nextTarget++];
    }
    if (pendingTarget) {
      if (pendingTarget->kind == TargetSelection::Kind::Node) {
        if (stage.graph().valid(static_cast<int>(pendingTarget->nodeId))) {
          target = static_cast<int>(pendingTarget->nodeId);
          pendingTarget = nullptr;
        }
      } else if (std::count(truth.known.begin(), truth.known.end(), 1) > 0) {
        const features::Bearing want{features::degToRad(pendingTarget->azimuth_deg),
                                     features::degToRad(pendingTarget->elevation_deg)};
        double best = 1e9;
        for (int id = 0; id < static_cast<int>(truth.bearing.size()); ++id) {
          if (!truth.known[id]) continue;
          const double d = graph::bearingDistance_deg(truth.bearing[id], want);
          if (d < best) {
            best = d;
            target = id;
          }
        }
        pendingTarget = nullptr;
      }
    }
    if (target >= 0) {
      t0 = Clock::now();
      f.route.targetSet = true;
      f.route.target = target;
      f.route.route = planner.find(stage.graph(), stage.routeSources(),
                                   stage.graph().nodeFromId(target), params.routeAlgorithm);
      f.ms.route_ms = msSince(t0);
      if (f.route.route.reachable) {
        const graph::Rotation2 want =
            graph::rotationBetween(trueAxis(truthNow), truth.bearing[target]);
        const double net = f.route.route.net.dyaw_deg;
        f.route.trueYaw_deg = want.dyaw_deg + 360.0 * std::round((net - want.dyaw_deg) / 360.0);
        f.route.truePitch_deg = want.dpitch_deg;
        f.route.error_deg = std::hypot(net - f.route.trueYaw_deg,
                                       f.route.route.net.dpitch_deg - f.route.truePitch_deg);
        errorSum += f.route.error_deg;
        s.routeErrorMax_deg = std::max(s.routeErrorMax_deg, f.route.error_deg);
        ++s.routeFrames;
        // The route jumps to the other way round: |net yaw| falls by more than 180.
        if (havePreviousRoute && s.routeSwitchAt_deg < 0 &&
            std::abs(previousNetYaw) - std::abs(net) > 180.0) {
          s.routeSwitchAt_deg = f.yawTurned_deg;
        }
        previousNetYaw = net;
        havePreviousRoute = true;
      }
    }
    f.nodes = stage.graph().nodeCount();
    f.arcs = stage.graph().arcCount();
    times.push_back(f.ms);
    for (const Expectation& e : script.expectations) {
      if (e.kind == Expectation::Kind::RouteRotation && t + 1e-9 >= e.at_s &&
          std::none_of(snapshots.begin(), snapshots.end(),
                       [&](const auto& p) { return p.first == e.at_s; })) {
        snapshots.emplace_back(e.at_s, f);
      }
    }
    ++s.frames;
    if (onFrame) onFrame(f);
  }

  s.nodes = stage.graph().nodeCount();
  s.arcs = stage.graph().arcCount();
  s.heuristicScale = stage.graph().heuristicScale();
  s.routeErrorMean_deg = s.routeFrames > 0 ? errorSum / s.routeFrames : 0.0;
  auto med = [&](double StageTimes::*m) {
    std::vector<double> v;
    for (const StageTimes& st : times) v.push_back(st.*m);
    return median(v);
  };
  s.medianMs = {med(&StageTimes::render_ms),   med(&StageTimes::decode_ms),
                med(&StageTimes::features_ms), med(&StageTimes::persistence_ms),
                med(&StageTimes::matching_ms), med(&StageTimes::insertion_ms),
                med(&StageTimes::route_ms)};

  for (const Expectation& e : script.expectations) {
    ExpectationResult r{e, false, ""};
    switch (e.kind) {
      case Expectation::Kind::RouteRotation: {
        const auto it = std::find_if(snapshots.begin(), snapshots.end(),
                                     [&](const auto& p) { return p.first == e.at_s; });
        if (it == snapshots.end() || !it->second.route.route.reachable) {
          r.detail = "no route at t=" + fmt(e.at_s) + " s";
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
            s.firstLoopClosureAt_deg >= 0 && std::abs(s.firstLoopClosureAt_deg) <= e.value_deg;
        r.detail = s.firstLoopClosureAt_deg >= 0
                       ? "first loop closed at " + fmt(s.firstLoopClosureAt_deg) + " deg turned"
                       : "no loop closed";
        break;
      case Expectation::Kind::NoFalseClosures:
        r.passed = s.falseClosures == 0;
        r.detail = std::to_string(s.falseClosures) + " false closures of " +
                   std::to_string(s.closuresAccepted) + " accepted";
        break;
    }
    s.expectations.push_back(r);
  }
  return s;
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
    o << "{\"target\": " << f.route.target << ", \"reachable\": false}";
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
