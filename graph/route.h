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
  // Why a route is not there: nothing in view to start from, or no arcs join
  // the view's part of the graph to the target's (then `settled` counts that part).
  enum class Unreachable { No, NothingInView, NoTarget, NotJoined };
  bool reachable = false;
  Unreachable why = Unreachable::NothingInView;
  std::vector<int> path;  // node ids, from a visible node to the target
  double length_deg = 0.0;
  Rotation2 net;    // offset of the first node + the arcs' rotations, summed as vectors
  int settled = 0;  // nodes the search settled (its work)
};

enum class RouteAlgorithm { Dijkstra, AStar };

// A read-only copy of the graph laid out for searching (compressed sparse
// rows: each node's arcs side by side with their lengths and rotations, and
// the bearings in degrees).  On a large graph that changes little, searching
// the copy is several times faster than walking ListDigraph's arc lists.
class RouteSnapshot {
 public:
  explicit RouteSnapshot(const ViewGraph& graph);

  [[nodiscard]] int nodeCount() const { return static_cast<int>(firstArc_.size()) - 1; }
  [[nodiscard]] double heuristicScale() const { return heuristicScale_; }

 private:
  friend class RoutePlanner;
  std::vector<int> firstArc_;  // arcs of node i: [firstArc_[i], firstArc_[i + 1])
  std::vector<int> target_;
  std::vector<double> length_;
  std::vector<Rotation2> rotation_;
  struct Place {
    double azimuth_deg, elevation_deg;
  };
  std::vector<Place> place_;  // one read per neighbour for the heuristic
  double heuristicScale_ = 1.0;
};

// Reusable search state; one per thread.  Scratch arrays grow with the graph
// and are reset lazily, so a query costs what it explores, not the graph size.
class RoutePlanner {
 public:
  Route find(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target,
             RouteAlgorithm algorithm);
  // A* on a snapshot; sources and target by node id.  The same routes as on the graph.
  Route find(const RouteSnapshot& snapshot, const std::vector<RouteSource>& sources, int targetId,
             const ViewGraph& graph);

 private:
  Route dijkstra(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target);
  Route aStar(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target);

  void beginQuery(std::size_t nodes);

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
