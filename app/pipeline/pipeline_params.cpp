// The pipeline's parameter table: U-SURF's threshold and keypoint count, the
// route's algorithm, the benchmarks' prior nodes.  The stage's own are in
// graph/microsnapshot_params.cpp; set() and the help read both.
#include <array>
#include <string_view>

#include "app/pipeline/pipeline.h"

namespace microsnap::app {

namespace {

using P = PipelineParams;
using features::UsurfParams;
using graph::row;

constexpr std::string_view kRouteAlgorithms[] = {"dijkstra", "astar",
                                                 "bidirectional"};  // by RouteAlgorithm
static_assert(static_cast<int>(graph::RouteAlgorithm::Dijkstra) == 0 &&
              static_cast<int>(graph::RouteAlgorithm::AStar) == 1 &&
              static_cast<int>(graph::RouteAlgorithm::Bidirectional) == 2);

constexpr std::array kPipelineParams = {
    row<P, &P::usurf, &UsurfParams::hessianThreshold>(
        {"hessianThreshold", graph::ParamType::Real, 0, 1e9, "",
         "U-SURF's minimum det(H) of a keypoint (pixel values 0..255)"}),
    row<P, &P::usurf, &UsurfParams::maxKeypoints>(
        {"rawFeatures", graph::ParamType::Integer, 1, 100000, "features",
         "U-SURF keeps the strongest N per frame (thesis: 200-300 raw)"}),
    row<P, &P::routeAlgorithm>({"routeAlgorithm", graph::ParamType::Choice, 0, 2, "",
                                "LEMON's Dijkstra, an exact A* or bidirectional A* (routes of "
                                "the same length)",
                                kRouteAlgorithms}),
    row<P, &P::routeTree>(
        {"routeTree", graph::ParamType::Integer, 0, 1, "",
         "1: the route read off a shortest-path tree to the target, updated by "
         "the arcs that changed; 0: searched anew each frame (the same lengths)"}),
    row<P, &P::fuseVision>(
        {"fuseVision", graph::ParamType::Integer, 0, 1, "",
         "with a gyro: 1 fuses its turn with vision's on SO(3), 0 the gyro's alone"}),
    row<P, &P::visionCoast_s>({"visionCoast_s", graph::ParamType::Real, 0, 60, "s",
                               "without a gyro: vision's last rate carries the turn this long "
                               "when it cannot measure"}),
    row<P, &P::derollFrom_deg>({"derollFrom_deg", graph::ParamType::Real, 0, 180, "deg",
                                "U-SURF describes the view turned upright from this much roll "
                                "(180: never)"}),
    row<P, &P::keyframes, &place::KeyframeMemoryParams::spacing_deg>(
        {"keyframeSpacing_deg", graph::ParamType::Real, 0.5, 90, "deg",
         "a frame is kept as a keyframe when it looks this far from every kept one"}),
    row<P, &P::place, &place::PlaceRecognitionParams::certaintyThreshold>(
        {"placeCertainty", graph::ParamType::Real, 0, 1, "",
         "relocalization: answers below this certainty are \"unknown\""}),
    row<P, &P::place, &place::PlaceRecognitionParams::candidates>(
        {"placeCandidates", graph::ParamType::Integer, 1, 100, "keyframes",
         "relocalization: keyframes verified, the best by their visual words"}),
    row<P, &P::relocalizeFrames>({"relocalizeFrames", graph::ParamType::Integer, 0, 100, "frames",
                                  "a relocalization's answer is taken this many frames after "
                                  "its frame"}),
    row<P, &P::lostAfterFrames>({"lostAfterFrames", graph::ParamType::Integer, 1, 10000, "frames",
                                 "tracking is lost after this many frames re-finding at most 2 "
                                 "of the nodes in view"}),
    row<P, &P::priorNodes>({"priorNodes", graph::ParamType::Integer, 0, 1e7, "nodes",
                            "benchmarks: random nodes added before the first frame"}),
};

}  // namespace

std::span<const graph::ParamRow<PipelineParams>> pipelineParamTable() {
  return kPipelineParams;
}

void PipelineParams::set(const std::string& name, const std::string& value) {
  if (!graph::setParam(pipelineParamTable(), *this, name, value)) stage.set(name, value);
}

std::string parametersHelp() {
  return "Pipeline (app/pipeline/pipeline.h):\n" + graph::describeParams(pipelineParamTable()) +
         "Microsnapshot stage (graph/microsnapshot.h):\n" +
         graph::describeParams(graph::stageParamTable());
}

}  // namespace microsnap::app
