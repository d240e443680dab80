// The view graph of microsnapshots: a LEMON digraph whose nodes are persistent
// features and whose arcs are the rotations between them.  The structure knows
// only nodes and arcs; what is known about them lives in maps beside it, and the
// algorithms that read them (microsnapshot.h, route.h) live elsewhere.
#pragma once

#include <lemon/list_graph.h>

#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core/matx.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "features/camera_model.h"
#include "graph/lemon_cxx20.h"
#include "graph/rotation.h"

namespace microsnap::graph {

inline constexpr int kDescriptorLength = 64;
using Descriptor = std::array<float, kDescriptorLength>;
using FrameIndex = std::int64_t;
using Digraph = lemon::ListDigraph;
using Node = Digraph::Node;
using Arc = Digraph::Arc;

// Squared L2 distance of two descriptors.
float distanceSquared(const Descriptor& a, const Descriptor& b);

class ViewGraph {
 public:
  ViewGraph();
  ViewGraph(const ViewGraph&) = delete;
  ViewGraph& operator=(const ViewGraph&) = delete;

  // A new node seen first at `frame` with this bearing (from the gyro estimate).
  Node addNode(const Descriptor& descriptor, int laplacian, const features::Bearing& bearing,
               FrameIndex frame, std::int64_t t_ns);
  // Another observation of `n`: the bearing estimate becomes the mean direction
  // of all observations.
  void observe(Node n, const features::Bearing& bearing, FrameIndex frame, std::int64_t t_ns);
  // An observation that replaces the bearing estimate instead of joining its
  // mean: a closure that found the estimate's frame had drifted (the earlier
  // observations were made in the frame before the drift).
  void reanchor(Node n, const features::Bearing& bearing, FrameIndex frame, std::int64_t t_ns);

  // Adds the arcs from -> to (value) and to -> from (its inverse), or, when
  // they exist, moves both values to the count-weighted mean of all
  // observations.  Returns true when the arcs were new.
  bool connect(Node from, Node to, const Rotation2& value);
  // The same with `count` observations of value at once.
  bool connect(Node from, Node to, const Rotation2& value, int count);
  [[nodiscard]] std::optional<Arc> findArc(Node from, Node to) const;

  // `gone` and `keep` are one physical point (a track that broke and came back
  // as a new node): keep takes gone's observations (its bearing becomes the
  // mean of both sets) and its arcs (count-weighted into keep's own to the
  // same neighbours); the arcs between the two go.  Gone stays as an id
  // without arcs that stands for keep (representative()), so ids already
  // handed out (a route's target, a window's click) still mean the place.
  // Returns false, changing nothing, when they are one node or either is merged.
  bool merge(Node keep, Node gone);
  // The node an id stands for: itself, or the node it was merged into.
  [[nodiscard]] int representative(int id) const;
  [[nodiscard]] bool merged(Node n) const { return nodeMaps_->mergedInto[n] >= 0; }

  // A node's whole state, as a map file keeps it (app/map_file/), and the
  // graph rebuilt from such states: nodes in id order, then all arcs at once
  // (each has its reverse among them), so that each node's out-arcs come in
  // the saved order and the rebuilt graph routes, matches and digests as the
  // saved one did.
  struct NodeState {
    Descriptor descriptor{};
    int laplacian = 0;
    cv::Vec3d directionSum;  // the sum of its observations' unit directions
    features::Bearing bearing;
    FrameIndex firstFrame = 0, lastFrame = 0;
    std::int64_t lastSeen_ns = 0;
    int observations = 1;
    int mergedInto = -1;  // the keeper's id, or -1
  };
  // Every node's out-arcs, node after node in id order (node v's are
  // [first[v], first[v + 1])), each node's in the order OutArcIt gave them.
  struct ArcStates {
    std::vector<std::uint32_t> first{0};
    std::vector<std::int32_t> target;
    std::vector<Rotation2> value;
    std::vector<std::int32_t> count;

    [[nodiscard]] std::size_t size() const { return target.size(); }
  };
  [[nodiscard]] NodeState state(Node n) const;
  // Makes a new graph (throws std::logic_error when this one ever had a node)
  // of these nodes, ids 0, 1, 2, ... in order, and arcs, all at once: the
  // digraph reserved and each map allocated once, at its size.  Throws
  // std::invalid_argument, adding nothing, for arc lists that do not fit the
  // nodes; the states' bounds, each arc's reverse and no second arc between
  // two nodes are the caller's to check (app/map_file/ checks every row).
  void restore(const std::vector<NodeState>& nodes, const ArcStates& arcs);
  // Weighting (thesis 6.4): each arc pair has a weight, min(cap, count) when
  // made, and grows by each further observation up to the cap.  weaken()
  // takes weight from every arc of a node that the view should have shown and
  // did not.  An arc at weight 0 is inactive: its length reads infinite, so
  // no route takes it (and it is logged as changed).  A node left with no
  // active arc is inactive: kept, not deleted, with its arcs' values, and
  // skipped by matching until reactivate() (the view showed it again) or a
  // new observation of one of its arcs.  An active arc joins two active nodes.
  void setWeightCap(float cap) { weightCap_ = cap; }
  [[nodiscard]] float weight(Arc a) const { return arcMaps_->weight[a]; }
  [[nodiscard]] bool active(Node n) const { return nodeMaps_->active[n] != 0; }
  // Nodes neither merged nor inactive.
  [[nodiscard]] int activeNodeCount() const { return nodes_ - mergedNodes_ - inactiveNodes_; }
  // Takes `by` from the weight of each of n's arc pairs; returns how many
  // nodes (n, its neighbours) this left inactive.
  int weaken(Node n, float by);
  // Makes n active, and its arcs to active nodes with weight at least 1.
  // Returns false when it was active.
  bool reactivate(Node n);

  // Arcs whose value changed, that appeared or that went since the last
  // take, for a reader that keeps something computed from the arc lengths up
  // to date (graph/route_tree.h).  Each is (source id, target id): ids of
  // nodes are never reused, where LEMON reuses an erased arc's.  Nothing is
  // logged until logArcChanges(true).  `everything` says the log cannot tell
  // (restore(), or a log that grew past every arc twice without a take).
  struct ArcChanges {
    std::vector<std::pair<int, int>> arcs;
    bool everything = false;
  };
  void logArcChanges(bool on);
  ArcChanges takeArcChanges();

  // The A* bound's scale as it was saved (restoring arcs only tightens it).
  void restoreHeuristicScale(double scale) { heuristicScale_ = scale; }

  [[nodiscard]] const Digraph& digraph() const { return g_; }
  // Ids run from 0 to nodeCount() - 1; liveNodeCount() of them are not merged.
  [[nodiscard]] int nodeCount() const { return nodes_; }
  [[nodiscard]] int liveNodeCount() const { return nodes_ - mergedNodes_; }
  [[nodiscard]] int mergedNodeCount() const { return mergedNodes_; }
  [[nodiscard]] int arcCount() const { return arcs_; }
  [[nodiscard]] int id(Node n) const { return Digraph::id(n); }
  [[nodiscard]] Node nodeFromId(int id) const { return Digraph::nodeFromId(id); }
  [[nodiscard]] bool valid(int id) const { return id >= 0 && id < nodes_; }

  [[nodiscard]] const Descriptor& descriptor(Node n) const { return nodeMaps_->descriptor[n]; }
  [[nodiscard]] int laplacian(Node n) const { return nodeMaps_->laplacian[n]; }
  [[nodiscard]] const features::Bearing& bearing(Node n) const { return nodeMaps_->bearing[n]; }
  [[nodiscard]] FrameIndex firstFrame(Node n) const { return nodeMaps_->firstFrame[n]; }
  [[nodiscard]] FrameIndex lastFrame(Node n) const { return nodeMaps_->lastFrame[n]; }
  [[nodiscard]] std::int64_t lastSeen_ns(Node n) const { return nodeMaps_->lastSeen_ns[n]; }
  [[nodiscard]] int observations(Node n) const { return nodeMaps_->observations[n]; }

  [[nodiscard]] const Rotation2& rotation(Arc a) const { return arcMaps_->rotation[a]; }
  [[nodiscard]] int count(Arc a) const { return arcMaps_->count[a]; }
  // The maps routing reads: arc lengths in degrees, arc rotations, node bearings.
  [[nodiscard]] const Digraph::ArcMap<double>& lengthMap() const { return arcMaps_->length; }
  [[nodiscard]] const Digraph::ArcMap<Rotation2>& rotationMap() const { return arcMaps_->rotation; }
  [[nodiscard]] const Digraph::NodeMap<features::Bearing>& bearingMap() const {
    return nodeMaps_->bearing;
  }

  // Lowest ratio, over all arcs, of the arc's length to the distance between
  // its nodes' bearing estimates (capped at 1): scaling the bearing distance by
  // it gives an A* heuristic that is consistent on this graph (see route.h).
  // Never increases as arcs change, so it stays a valid bound.
  [[nodiscard]] double heuristicScale() const { return heuristicScale_; }

 private:
  void setArc(Arc a, const Rotation2& value);
  void setWeight(Arc a, float w);
  void deactivateIfIsolated(Node n, int& deactivated);
  // Sets n active and takes it off the inactive count; false when it was active.
  bool markActive(Node n);
  void logArc(Arc a);
  void tightenHeuristicScale(Arc a);

  Digraph g_;
  // The maps, held apart so that restore() can make them anew once the
  // structure is there.
  struct NodeMaps {
    explicit NodeMaps(const Digraph& g)
        : descriptor(g),
          laplacian(g),
          directionSum(g),
          bearing(g),
          firstFrame(g),
          lastFrame(g),
          lastSeen_ns(g),
          observations(g),
          mergedInto(g),
          active(g) {}
    Digraph::NodeMap<Descriptor> descriptor;
    Digraph::NodeMap<std::int8_t> laplacian;
    Digraph::NodeMap<cv::Vec3d> directionSum;  // sum of unit observation directions
    Digraph::NodeMap<features::Bearing> bearing;
    Digraph::NodeMap<FrameIndex> firstFrame;
    Digraph::NodeMap<FrameIndex> lastFrame;
    Digraph::NodeMap<std::int64_t> lastSeen_ns;
    Digraph::NodeMap<int> observations;
    Digraph::NodeMap<int> mergedInto;  // -1: live
    Digraph::NodeMap<std::int8_t> active;
  };
  struct ArcMaps {
    explicit ArcMaps(const Digraph& g) : rotation(g), count(g), length(g), weight(g) {}
    Digraph::ArcMap<Rotation2> rotation;
    Digraph::ArcMap<int> count;
    Digraph::ArcMap<double> length;  // infinite while inactive
    Digraph::ArcMap<float> weight;
  };
  std::unique_ptr<NodeMaps> nodeMaps_;
  std::unique_ptr<ArcMaps> arcMaps_;
  int nodes_ = 0;
  int arcs_ = 0;
  int mergedNodes_ = 0;
  int inactiveNodes_ = 0;  // not merged
  float weightCap_ = 3.0f;
  double heuristicScale_ = 1.0;
  bool logging_ = false;
  ArcChanges log_;
};

}  // namespace microsnap::graph
