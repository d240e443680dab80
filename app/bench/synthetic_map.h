// A synthetic view graph of a chosen size, the same for the same arguments:
// what the map-file bench saves and loads, and what its tests check at a size
// no scripted run reaches quickly.
#pragma once

#include <cstdint>

#include "graph/view_graph.h"
#include "place/keyframe_memory.h"

namespace microsnap::app {

// Fills the empty `g` with `nodes` nodes (random bearings, descriptors within
// [-1, 1], a second observation on every third node) and about arcsPerNode
// out-arcs per node: each node is joined both ways to arcsPerNode / 2 others
// among the next 4 * arcsPerNode ids, as a camera joins the features it sees
// together, which were made at about the same time.  One node in a thousand
// is then merged into its predecessor, so that the graph also holds merged
// ids and the gaps that erased arcs leave.  Everything comes from `seed`.
void buildSyntheticMap(graph::ViewGraph& g, int nodes, int arcsPerNode, std::uint64_t seed = 1);

// Fills the empty `memory` with `keyframes` keyframes of `features` random
// unit rays, Laplacian signs and descriptors each, orientations turning about
// the vertical, and (words > 0) a vocabulary of that many random centres.
void buildSyntheticKeyframes(place::KeyframeMemory& memory, int keyframes, int features, int words,
                             std::uint64_t seed = 1);

}  // namespace microsnap::app
