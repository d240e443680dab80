// Routes through the view graph: from the current view to a target node.
//
// The search starts from the current view itself: every node visible now is
// a source whose distance is its angular offset from the optical axis.  Arc
// lengths are rotation magnitudes in degrees.  Two exact algorithms:
//  - Dijkstra: LEMON's lemon::Dijkstra, stopped as soon as the target is settled;
//  - A*: the same search ordered by distance + c * bearing distance to the
//    target, where c = ViewGraph::heuristicScale() makes the heuristic
//    consistent on this graph (c * |b_u - b_v| <= length(u, v) on every arc, so
//    by the triangle inequality it never overestimates).  Where arc values and
//    bearing estimates disagree, c shrinks and A* falls back towards Dijkstra;
//    it stays exact either way.
#pragma once

#include <cstdint>
#include <vector>

#include "graph/view_graph.h"

namespace microsnap::graph {

struct RouteSource {
  Node node;
  Rotation2 offset;  // from the optical axis to the node
};

struct Route {
  bool reachable = false;
  std::vector<int> path;  // node ids, from a visible node to the target
  double length_deg = 0.0;
  Rotation2 net;    // offset of the first node + the arcs' rotations, summed as vectors
  int settled = 0;  // nodes the search settled (its work)
};

enum class RouteAlgorithm { Dijkstra, AStar };

// Reusable search state; one per thread.  Scratch arrays grow with the graph
// and are reset lazily, so a query costs what it explores, not the graph size.
class RoutePlanner {
 public:
  Route find(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target,
             RouteAlgorithm algorithm);

 private:
  Route dijkstra(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target);
  Route aStar(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target);

  // Per-node search state in one place, so a relaxation touches one cache line.
  struct State {
    double dist;
    int predArc;          // arc id, -1 for a source
    std::uint32_t stamp;  // the rest is valid when stamp == query_
    bool closed;
  };
  std::vector<State> state_;
  std::uint32_t query_ = 0;
};

// Net rotation and length of a path given by its arcs' rotations (for checks).
Rotation2 sumRotations(const ViewGraph& graph, const std::vector<int>& path);

}  // namespace microsnap::graph
