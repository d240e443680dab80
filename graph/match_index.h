// The bearing index (graph/bearing_index.h) with what matching reads of each
// node beside it: per cell and Laplacian sign, the first kHead dimensions of
// the nodes' descriptors, eight nodes side by side, so that a frame's
// matching reads the nodes near its view from a few contiguous blocks
// instead of gathering each node's descriptor from the graph (which cost
// more than the distances).  The graph's descriptors and signs do not change
// once a node is added; the index follows the nodes' bearings through
// place() and remove(), as the bearing index does.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "graph/bearing_index.h"
#include "graph/descriptor_match.h"
#include "graph/view_graph.h"

namespace microsnap::graph {

class MatchIndex {
 public:
  static constexpr int kLanes = 8;

  // Reads descriptors and signs from `g`, which must outlive it.
  MatchIndex(const ViewGraph& g, double cell_deg);

  // As BearingIndex's.
  void place(int id, const features::Bearing& b);
  void remove(int id);
  void query(const features::Bearing& centre, double radius_deg, std::vector<int>& out) const {
    bearings_.query(centre, radius_deg, out);
  }
  void cellsNear(const features::Bearing& centre, double radius_deg, std::vector<int>& out) const {
    bearings_.cellsNear(centre, radius_deg, out);
  }
  [[nodiscard]] const BearingIndex& bearings() const { return bearings_; }

  // The local candidates of a frame as the microsnapshot stage lists them:
  // the nodes of `cells` (cellsNear()) within radius_deg of `axis`, in
  // query()'s order, of those placed when the frame began (ids below idLimit).
  struct Local {
    std::span<const int> cells;
    features::Bearing axis;
    double radius_deg = 0.0;
    int idLimit = 0;
  };
  // One feature to match: its descriptor and Laplacian sign.
  struct Query {
    const Descriptor* descriptor;
    int laplacian;
  };
  // A local candidate of a feature that the lower bound of its distance
  // (descriptor_match.h) does not rule out at `bound`, keyed by its place in
  // query()'s order.
  struct Open {
    int id;
    float lowerBound;
    std::int64_t key;
  };
  // For each query, its open local candidates, of its sign, neither merged
  // nor inactive; claims, which change as the frame's features are matched
  // one after another, are left to considerOpen().  The blocks near the view
  // are read once for all the frame's features.
  void openCandidates(const Local& local, std::span<const Query> queries, float bound,
                      std::vector<std::vector<Open>>& out) const;

 private:
  struct Group {  // the nodes of one cell and sign
    int laplacian;
    std::vector<int> ids;
    std::vector<float> heads;  // per block of kLanes nodes: [kHead][kLanes], padded
  };
  void addHead(int id, int cell);
  void removeHead(int id, int cell);

  const ViewGraph& g_;
  BearingIndex bearings_;
  std::vector<std::vector<Group>> groups_;  // by cell
  std::vector<int> slotInGroup_;            // by id
};

// The bounded scan's steps (descriptor_match.h) over a feature's open
// candidates, in any order: those not claimed, with their whole distance
// where the lower bound does not rule them out against `c` as it stands.
void considerOpen(const ViewGraph& g, const Descriptor& q, std::span<const MatchIndex::Open> open,
                  const std::vector<char>& claimed, float bound, ClosestCandidates& c);

}  // namespace microsnap::graph
