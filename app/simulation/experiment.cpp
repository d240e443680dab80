#include "app/simulation/experiment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "app/map_file/map_file.h"
#include "app/report/json.h"
#include "app/report/statistics.h"
#include "app/simulation/script_items.h"
#include "app/stream/frame_json.h"
#include "app/stream/stream_processor.h"
#include "app/stream/stream_recorder.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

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
  return targetPlanOf(script.targets);
}

TargetPlan targetPlanOf(const std::vector<TargetSelection>& targets) {
  std::vector<TargetRequest> requests;
  for (const TargetSelection& t : targets) {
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
    if (!script.map.empty()) {
      processor_.setStartHook([path = script.map](Pipeline& p) {
        p.restoreMap([&](graph::ViewGraph& g, place::KeyframeMemory& m) {
          try {
            loadMap(path, g, &m);
          } catch (const MapError& e) {
            throw std::runtime_error(std::string("map: ") + e.what());
          }
        });
      });
    }
    scorer_.watch(script.expectations);
  }

  ExperimentSummary run(const std::function<void(const FrameRecord&)>& onFrame,
                        const std::string& recordDir,
                        const std::function<void(const Pipeline&)>& atEnd) {
    onFrame_ = onFrame;
    std::optional<StreamRecorder> recorder;
    while (auto item = items_.next()) {
      const bool frame = std::holds_alternative<net::FrameItem>(*item);
      if (!recordDir.empty()) {
        if (const auto* h = std::get_if<net::HelloItem>(&*item); h && !recorder) {
          recorder.emplace(recordDir, h->hello);
        }
        if (recorder) {
          recorder->take(*item);
          // The recorded truth is an orientation (EuRoC's, scored as a
          // turning camera's): a moving camera's would score its parallax
          // as false closures, so none is written for it.
          if (frame && !script_.moves()) {
            const std::int64_t t_ns = std::get<net::FrameItem>(*item).capture_ns;
            recorder->addTruth(t_ns, graph::toQuaternion(items_.truthAt(t_ns)->camera));
          }
        }
      }
      const std::int64_t before = processor_.counts().frames;
      if (!processor_.consume(std::move(*item))) break;
      if (frame && processor_.counts().frames == before) {  // our own renderer's frame refused
        throw std::runtime_error(warnings_.empty() ? "a frame was refused" : warnings_.back());
      }
    }
    if (!processor_.pipeline()) {  // the script's camera or rates refused
      throw std::runtime_error(warnings_.empty() ? "the stream never started" : warnings_.back());
    }
    if (recorder) recorder->close();
    s_.droppedFrames = items_.dropped();
    s_.gyroSamples = static_cast<int>(items_.gyroReadings());
    finish();
    if (atEnd) atEnd(*processor_.pipeline());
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
    scorer_.add(pipeline.camera(), features::cameraToWorld(truthNow), f,
                {truth.position_m, truth.roomRadius_m});
    visited_.insert(truth.place);
    for (const graph::Observation& o : frame.report.observations) {
      const auto id = static_cast<std::size_t>(o.node);
      if (o.kind != graph::Association::New) {
        if (id < truePlace_.size() && truePlace_[id] >= 0 && truePlace_[id] != truth.place) {
          ++s_.crossPlaceMatches;
        }
        continue;
      }
      if (truePlace_.size() <= id) truePlace_.resize(id + 1, -1);
      truePlace_[id] = truth.place;
      for (const HeadlessScript::Person& p : script_.persons) {
        if (p.covers(o.bearing, f.t_s, 1.0)) personNodes_.push_back(o.node);
      }
    }
    f.nodes = frame.nodes;
    f.arcs = frame.arcs;
    times_.push_back(f.ms);
    if (onFrame_) onFrame_(f);
  }

  void finish() {
    s_.nodes = graph().liveNodeCount();
    s_.activeNodes = graph().activeNodeCount();
    std::sort(personNodes_.begin(), personNodes_.end());
    personNodes_.erase(std::unique(personNodes_.begin(), personNodes_.end()), personNodes_.end());
    s_.personNodes = static_cast<int>(personNodes_.size());
    for (const int id : personNodes_) {
      // A person's node merged into another stands for that one.
      if (graph().active(graph().nodeFromId(graph().representative(id)))) ++s_.personNodesActive;
    }
    s_.arcs = graph().arcCount();
    scorePlaces();
    s_.heuristicScale = graph().heuristicScale();
    s_.graphDigest = graphDigest(graph());
    scorer_.summarize(s_);
    const LocalizationState& l = processor_.pipeline()->localization();
    s_.relocalizationQueries = l.queries;
    s_.relocalizations = l.relocalizations;
    s_.lastQuery_ms = l.lastQuery_ms;
    s_.keyframes = processor_.pipeline()->keyframes().size();
    if (!processor_.pipeline()->visionOrientation()) {
      s_.gyroCalibration = processor_.pipeline()->gyroCalibration();
      s_.clockOffset = processor_.pipeline()->clockOffset();
      s_.clockShift_ms = processor_.pipeline()->clockShift_ms();
      const GyroModel& g = script_.gyro;
      s_.gyroTrue = ExperimentSummary::GyroTruth{
          Eigen::Vector3d(features::degToRad(g.bias_deg_s[0]), features::degToRad(g.bias_deg_s[1]),
                          features::degToRad(g.bias_deg_s[2])),
          g.scale};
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
    for (const Expectation& e : script_.expectations) {
      s_.expectations.push_back(scorer_.evaluate(e, s_));
    }
  }

  // The stage's sub-graphs against the script's places, at the end.
  void scorePlaces() {
    const graph::MicrosnapshotStage& stage = processor_.pipeline()->stage();
    s_.placesVisited = static_cast<int>(visited_.size());
    s_.doorPassages = static_cast<int>(std::count_if(
        script_.passages.begin(), script_.passages.end(),
        [&](const HeadlessScript::Passage& p) { return p.at_s <= script_.duration_s(); }));
    s_.places = stage.placeCount();
    s_.placeChanges = stage.placeChanges();
    // Each true place's sub-graph: the one most of its live nodes are in.
    std::map<std::pair<int, int>, int> count;  // (true place, sub-graph): nodes
    auto live = [&](std::size_t id) {
      return truePlace_[id] >= 0 && !graph().merged(graph().nodeFromId(static_cast<int>(id)));
    };
    for (std::size_t id = 0; id < truePlace_.size(); ++id) {
      if (live(id)) ++count[{truePlace_[id], stage.placeOf(static_cast<int>(id))}];
    }
    std::map<int, std::pair<int, int>> home;  // true place: (nodes, sub-graph)
    for (const auto& [key, n] : count) {
      auto& h = home[key.first];
      if (n > h.first) h = {n, key.second};
    }
    s_.nodesInWrongPlace = 0;
    for (std::size_t id = 0; id < truePlace_.size(); ++id) {
      if (live(id) && stage.placeOf(static_cast<int>(id)) != home[truePlace_[id]].second) {
        ++s_.nodesInWrongPlace;
      }
    }
    s_.doorArcs = 0;
    for (graph::Digraph::ArcIt a(graph().digraph()); a != lemon::INVALID; ++a) {
      const auto u = static_cast<std::size_t>(graph().id(graph().digraph().source(a)));
      const auto v = static_cast<std::size_t>(graph().id(graph().digraph().target(a)));
      if (u < truePlace_.size() && v < truePlace_.size() && truePlace_[u] >= 0 &&
          truePlace_[v] >= 0 && truePlace_[u] != truePlace_[v]) {
        ++s_.doorArcs;
      }
    }
  }

  const HeadlessScript& script_;
  ScriptItems items_;
  StreamProcessor processor_;
  std::vector<std::string> warnings_;
  std::function<void(const FrameRecord&)> onFrame_;
  TruthScorer scorer_;

  ExperimentSummary s_;
  std::vector<StageTimes> times_;
  std::vector<int> personNodes_;  // ids of new nodes made on a `person`
  std::vector<int> truePlace_;    // by node id: the script's place it was made in (-1 unknown)
  std::set<int> visited_;         // the script's places the frames were in
};

}  // namespace

ExperimentSummary runExperiment(const HeadlessScript& script,
                                const std::function<void(const FrameRecord&)>& onFrame,
                                const std::string& recordDir,
                                const std::function<void(const Pipeline&)>& atEnd) {
  return Experiment(script).run(onFrame, recordDir, atEnd);
}

std::string frameJson(const FrameRecord& f) {
  std::ostringstream o;
  o.precision(6);
  o << "{\"frame\": " << f.frame << ", \"t\": " << f.t_s
    << ", \"yaw_turned_deg\": " << f.yawTurned_deg
    << ", \"orientation_error_deg\": " << f.orientationError_deg << ", ";
  reportMembers(o, f.pipeline);
  o << ", \"false_closures\": " << f.falseClosures << ", \"false_merges\": " << f.falseMerges
    << ", \"wrong_tracks\": " << f.wrongTracks << ", \"wrong_refinds\": " << f.wrongRefinds
    << ", \"loop_closures\": " << f.loopClosures << ", ";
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
    << ", \"nodes\": " << s.nodes << ", \"active_nodes\": " << s.activeNodes
    << ", \"person_nodes\": " << s.personNodes
    << ", \"person_nodes_active\": " << s.personNodesActive << ", \"arcs\": " << s.arcs
    << ", \"places_visited\": " << s.placesVisited << ", \"door_passages\": " << s.doorPassages
    << ", \"places\": " << s.places << ", \"place_changes\": " << s.placeChanges
    << ", \"cross_place_matches\": " << s.crossPlaceMatches
    << ", \"nodes_in_wrong_place\": " << s.nodesInWrongPlace << ", \"door_arcs\": " << s.doorArcs
    << ", \"closures_accepted\": " << s.closuresAccepted
    << ", \"closures_rejected\": " << s.closuresRejected
    << ", \"closures_implausible\": " << s.closuresImplausible
    << ", \"false_closures\": " << s.falseClosures << ", \"nodes_merged\": " << s.nodesMerged
    << ", \"false_merges\": " << s.falseMerges << ", \"wrong_tracks\": " << s.wrongTracks
    << ", \"wrong_refinds\": " << s.wrongRefinds << ", \"loop_closures\": " << s.loopClosures
    << ", \"first_loop_closure_at_deg\": " << s.firstLoopClosureAt_deg
    << ", \"route_switch_at_deg\": " << s.routeSwitchAt_deg
    << ", \"route_error_mean_deg\": " << s.routeErrorMean_deg
    << ", \"route_error_max_deg\": " << s.routeErrorMax_deg
    << ", \"orientation_error_mean_deg\": " << s.orientationErrorMean_deg
    << ", \"orientation_error_max_deg\": " << s.orientationErrorMax_deg
    << ", \"view_covered_sq_deg\": " << s.viewCovered_sqdeg
    << ", \"nodes_per_100_sq_deg\": " << s.nodesPer100SqDeg << ", \"keyframes\": " << s.keyframes
    << ", \"frames_not_mapped\": " << s.framesNotMapped
    << ", \"relocalization_answers\": " << s.relocalizationQueries
    << ", \"relocalizations\": " << s.relocalizations;
  if (s.gyroCalibration) {
    // The estimate, then the script's own gyro beside it.
    gyroCalibrationMember(o, *s.gyroCalibration);
    const GyroModel& g = script.gyro;
    o << ", \"gyro_true\": {\"bias_deg_s\": [" << g.bias_deg_s[0] << ", " << g.bias_deg_s[1] << ", "
      << g.bias_deg_s[2] << "], \"scale\": " << g.scale << ", \"offset_ms\": " << g.offset_ms
      << "}";
  }
  if (s.clockOffset) clockOffsetMember(o, *s.clockOffset, s.clockShift_ms);
  o << ", \"route_frames\": " << s.routeFrames << ", \"heuristic_scale\": " << s.heuristicScale
    << ", \"graph_digest\": \"" << s.graphDigest << "\""
    << ", \"median_ms\": {\"render\": " << s.medianMs.render_ms
    << ", \"decode\": " << s.medianMs.decode_ms << ", \"features\": " << s.medianMs.features_ms
    << ", \"vision\": " << s.medianMs.vision_ms
    << ", \"persistence\": " << s.medianMs.persistence_ms
    << ", \"matching\": " << s.medianMs.matching_ms
    << ", \"insertion\": " << s.medianMs.insertion_ms << ", \"route\": " << s.medianMs.route_ms
    << ", \"pipeline\": " << s.medianMs.pipeline_ms()
    << "}, \"expectations\": " << expectationsJson(s.expectations) << "}";
  return o.str();
}

}  // namespace microsnap::app
