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
//    it stays exact either way.  Written once, over any LEMON digraph and its
//    maps (graph/astar.h), and run on the ViewGraph and on a RouteSnapshot;
//  - Bidirectional: A* forward from the view and backward from the target over
//    in-arcs at once, with the average of the two bearing potentials (its
//    argument and stopping rule are in graph/astar.h).  Exact as well.
// A RouteSnapshot may also keep landmarks (class Landmarks): A* on it then
// takes the larger of the bearing bound and theirs, which holds on graphs
// where arc values and bearings disagree (the pipeline's: scale 0.006-0.07).
#pragma once

#include <lemon/static_graph.h>

#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "graph/lemon_cxx20.h"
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

enum class RouteAlgorithm { Dijkstra, AStar, Bidirectional };

// Per-node state of a search, one record per node so that a relaxation
// touches one cache line.  Records are stamped with the query that wrote them
// and reset on first use, so a query costs what it explores, not the graph size.
class SearchState {
 public:
  struct Label {
    double dist;
    int predArc;          // arc id, -1 for a source
    std::uint32_t stamp;  // the rest is valid when stamp is the current query's
    bool closed;
  };

  // Starts a query on a graph whose node ids are below `nodes`.
  void begin(std::size_t nodes);
  // The label of node `id` in this query (unreached when first asked for).
  Label& at(int id) {
    Label& l = labels_[id];
    if (l.stamp != query_) l = Label{std::numeric_limits<double>::infinity(), -1, query_, false};
    return l;
  }
  [[nodiscard]] bool closed(int id) const {
    return labels_[id].stamp == query_ && labels_[id].closed;
  }

 private:
  std::vector<Label> labels_;
  std::uint32_t query_ = 0;
};

// The same for a bidirectional search: both directions' labels of a node in
// one record (32 bytes), index 0 forward (from the view), 1 backward (from the
// target).  link[0] is the arc into the node, link[1] the arc out of it towards
// the target, -1 at the ends.
class BiSearchState {
 public:
  struct Label {
    double dist[2];
    int link[2];
    std::uint32_t stamp;
    bool closed[2];
  };

  void begin(std::size_t nodes);
  Label& at(int id) {
    Label& l = labels_[id];
    if (l.stamp != query_) {
      l = Label{{kInf, kInf}, {-1, -1}, query_, {false, false}};
    }
    return l;
  }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<Label> labels_;
  std::uint32_t query_ = 0;
};

// Landmarks (ALT: A*, landmarks, triangle inequality): the exact distances
// from and to a few nodes L, by which every node's distance to a target t is
// bounded from below whatever the bearings say: d(v, t) >= d(L, t) - d(L, v)
// and d(v, t) >= d(v, L) - d(t, L).  Each bound is consistent (the triangle
// inequality on one arc), so their max is, and so is its max with the bearing
// bound; A* on a snapshot with landmarks stays exact.  An infinite d(v, L)
// where d(t, L) is finite says v cannot reach t (bound infinite); a landmark
// that does not reach t, or that t does not reach, is left out of that query.
class Landmarks {
 public:
  Landmarks() = default;
  // Distances in rows of 2 * count() per node: from landmark 0, to it, from 1, ...
  Landmarks(int count, std::vector<double> fromTo) : count_(count), fromTo_(std::move(fromTo)) {}
  [[nodiscard]] int count() const { return count_; }
  [[nodiscard]] const double* row(int node) const {
    return fromTo_.data() + static_cast<std::size_t>(node) * 2 * static_cast<std::size_t>(count_);
  }
  [[nodiscard]] const std::vector<int>& nodes() const { return nodes_; }
  void setNodes(std::vector<int> nodes) { nodes_ = std::move(nodes); }

 private:
  int count_ = 0;
  std::vector<double> fromTo_;
  std::vector<int> nodes_;  // the landmarks' node ids
};

// A read-only copy of the graph laid out for searching: a lemon::StaticDigraph
// (each node's arcs side by side, compressed sparse rows) with the arc lengths,
// arc rotations and node bearings in maps beside it, all vectors by id.  Node
// ids are the ViewGraph's.  On a large graph that changes little, searching the
// copy is faster than walking ListDigraph's arc lists; it is searched by the
// same A* (graph/astar.h).
class RouteSnapshot {
 public:
  using Digraph = lemon::StaticDigraph;

  // With `landmarks` > 0, that many landmarks are chosen (each the node
  // farthest from those before) and their distances kept for A*; each costs
  // two searches of the whole graph here and 16 bytes per node.
  // With `pruneDominated`, an arc longer than the distance between its ends
  // is left out: every distance stays, searches scan fewer arcs, but routes
  // may then differ from the graph's where several are shortest.
  explicit RouteSnapshot(const ViewGraph& graph, int landmarks = 0, bool pruneDominated = false);

  [[nodiscard]] const Digraph& digraph() const { return g_; }
  [[nodiscard]] int nodeCount() const { return g_.nodeNum(); }
  [[nodiscard]] int arcCount() const { return g_.arcNum(); }
  [[nodiscard]] const Digraph::ArcMap<double>& lengthMap() const { return length_; }
  [[nodiscard]] const Digraph::ArcMap<Rotation2>& rotationMap() const { return rotation_; }
  // Bearings in degrees, converted once here rather than on each read.
  [[nodiscard]] const Digraph::NodeMap<BearingDeg>& bearingMap() const { return bearing_; }
  [[nodiscard]] double heuristicScale() const { return heuristicScale_; }
  // nullptr without landmarks.
  [[nodiscard]] const Landmarks* landmarks() const {
    return landmarks_.count() > 0 ? &landmarks_ : nullptr;
  }

 private:
  Digraph g_;  // before the maps, which it notifies when built
  Digraph::ArcMap<double> length_;
  Digraph::ArcMap<Rotation2> rotation_;
  Digraph::NodeMap<BearingDeg> bearing_;
  double heuristicScale_ = 1.0;
  Landmarks landmarks_;

  void chooseLandmarks(int count);
};

// Reusable search state; one per thread.
class RoutePlanner {
 public:
  Route find(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target,
             RouteAlgorithm algorithm);
  // A* (or bidirectional A*) on a snapshot; the target by node id, sources the
  // graph's nodes (those added after the snapshot are not in it and are left
  // out).  The same routes as that algorithm on the graph; Dijkstra is A* with
  // the heuristic scaled to 0 here.
  Route find(const RouteSnapshot& snapshot, const std::vector<RouteSource>& sources, int targetId,
             RouteAlgorithm algorithm = RouteAlgorithm::AStar);

 private:
  SearchState state_;
  BiSearchState biState_;
};

// Net rotation and length of a path given by its arcs' rotations (for checks).
Rotation2 sumRotations(const ViewGraph& graph, const std::vector<int>& path);

}  // namespace microsnap::graph
