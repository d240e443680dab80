// The microsnapshot stage's parameter table: what `param NAME VALUE`,
// --param, the Settings panel and `microsnap help params` read.
#include <array>

#include "graph/microsnapshot.h"

namespace microsnap::graph {

namespace {

using P = MicrosnapshotParams;
constexpr auto kInt = ParamType::Integer;
constexpr auto kReal = ParamType::Real;

// In the struct's order.  Ranges are what the stage can run with; the slider
// ranges are where a drag in the Settings panel is useful (a value typed
// there, a script's or --param's may use the whole range).
constexpr std::array kStageParams = {
    row<P, &P::persistenceFrames>({"persistenceFrames", kInt, 1, 100, "frames",
                                   "a feature counts once seen in this many frames in a row"})
        .slider(1, 10),
    row<P, &P::persistenceGate_px>({"persistenceGate_px", kReal, 1, 1000, "px",
                                    "frame-to-frame search radius around the gyro's prediction"})
        .slider(1, 50),
    row<P, &P::persistenceDistance>({"persistenceDistance", kReal, 0, 2, "",
                                     "L2 descriptor distance for the same feature, frame to frame"})
        .slider(0.05, 1),
    row<P, &P::maxPerFrame>({"maxPerFrame", kInt, 1, 10000, "features",
                             "hard cap on persistent features per frame (the strongest)"})
        .slider(1, 200),
    row<P, &P::matchDistance>({"matchDistance", kReal, 0, 2, "",
                               "L2 descriptor distance for the same feature against the graph"})
        .slider(0.05, 1),
    row<P, &P::matchRatio>(
        {"matchRatio", kReal, 0, 1, "", "the best match must beat the second best by this ratio"})
        .slider(0.5, 1),
    row<P, &P::samePlace_deg>({"samePlace_deg", kReal, 0, 10, "deg",
                               "nodes this close are one place: no rivals in the ratio test, "
                               "one node per frame"})
        .slider(0, 2),
    row<P, &P::connections>({"connections", kInt, 1, 1000, "arcs",
                             "arcs per new feature to features that left the view"})
        .slider(1, 20),
    row<P, &P::guardThreshold>({"guardThreshold", kReal, 0, 1, "",
                                "context agreement needed to accept a re-found feature"})
        .slider(0, 1),
    row<P, &P::guardMinExpected>({"guardMinExpected", kInt, 0, 1000, "neighbours",
                                  "fewer neighbours expected in view: not enough context"})
        .slider(0, 20),
    row<P, &P::guardRadius_px>({"guardRadius_px", kReal, 0, 1000, "px",
                                "a neighbour is seen if a detection matches this close"})
        .slider(0.5, 10),
    row<P, &P::localMargin_deg>({"localMargin_deg", kReal, 0, 180, "deg",
                                 "nodes this far beyond the view are matched every frame"})
        .slider(0, 60),
    row<P, &P::wideSlice>(
        {"wideSlice", kInt, 0, 1e9, "nodes", "nodes of the whole graph checked per wide pass"}),
    row<P, &P::wideEvery>(
        {"wideEvery", kInt, 1, 1e6, "frames", "a wide pass over the graph every this many frames"})
        .slider(1, 100),
    row<P, &P::refindRadius_deg>(
        {"refindRadius_deg", kReal, 0, 360, "deg",
         "a re-found node may sit this far from its new bearing (plus the next two)"})
        .slider(0, 10),
    row<P, &P::gyroDrift_deg_s>({"gyroDrift_deg_s", kReal, 0, 360, "deg/s",
                                 "plus this much per second since the node was last seen"})
        .slider(0, 10),
    row<P, &P::closureSlack_deg>({"closureSlack_deg", kReal, 0, 360, "deg",
                                  "plus this much when the re-finding closes a loop"})
        .slider(0, 60),
    row<P, &P::guardJointMin>({"guardJointMin", kInt, 1, 1000, "nodes",
                               "a closure beyond the drift needs this many re-found nodes "
                               "implying one correction"})
        .slider(1, 20),
    row<P, &P::guardJointTol_deg>({"guardJointTol_deg", kReal, 0, 180, "deg",
                                   "how closely the corrections those nodes imply must agree"})
        .slider(0.1, 10),
    row<P, &P::guardConfirmFrames>({"guardConfirmFrames", kInt, 1, 1000, "frames",
                                    "consecutive frames in which that correction must be found"})
        .slider(1, 20),
    row<P, &P::gapBridge_s>({"gapBridge_s", kReal, 0, 60, "s",
                             "featureless views up to this long are crossed by the gyro"})
        .slider(0, 60),
    row<P, &P::weighting>({"weighting", kInt, 0, 1, "",
                           "1: arcs weighted, nodes the view keeps missing made inactive"}),
    row<P, &P::weightCap>({"weightCap", kReal, 1, 1000, "",
                           "an arc's weight grows by each observation up to this; a miss takes 1"}),
    row<P, &P::missRadius_px>({"missRadius_px", kReal, 0.5, 100, "px",
                               "weighting: a node is missed when no detection this close looks "
                               "like it"}),
    row<P, &P::missInterval_s>({"missInterval_s", kReal, 0, 3600, "s",
                                "weighting: a node is missed at most once in this long"}),
    row<P, &P::weighMinTracked>({"weighMinTracked", kInt, 1, 10000, "nodes",
                                 "weighting: misses count in frames re-finding this many nodes"}),
    row<P, &P::places>({"places", kInt, 0, 1, "",
                        "1: a sub-graph per place (room); matching within the current one"}),
    row<P, &P::placeCheckEvery>({"placeCheckEvery", kInt, 1, 1000000, "frames",
                                 "places: the other places are checked for the view this often"}),
    row<P, &P::placeMergeMin>({"placeMergeMin", kInt, 1, 10000, "features",
                               "places: re-found features that make another place the current"}),
    // Below 2^53: every seed accepted is the seed used (the parser reads a double).
    row<P, &P::seed>({"seed", kInt, 0, 9007199254740991.0, "",
                      "the random choice of connections (a script's `seed` line sets it too)"}),
};

}  // namespace

std::span<const ParamRow<MicrosnapshotParams>> stageParamTable() {
  return kStageParams;
}

void MicrosnapshotParams::set(const std::string& name, const std::string& value) {
  if (!setParam(stageParamTable(), *this, name, value)) throw unknownParam(name);
}

std::string MicrosnapshotParams::toString() const {
  return paramsToString(stageParamTable(), *this);
}

}  // namespace microsnap::graph
