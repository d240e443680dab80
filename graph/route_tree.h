// The route kept rather than searched again (thesis footnote 6: from one
// frame to the next only a few arcs change).  A shortest-path tree towards
// the target holds every node's distance to it and the arc that starts its
// way there; each frame it is updated by the arcs that changed (the graph's
// arc log, ViewGraph::takeArcChanges), and the route is then read off it:
// the visible node whose offset plus distance is least, and its tree path.
//
// The update is exact, for any mix of arcs that appeared, went, grew or
// shrank:
//  1. A node whose tree arc went or grew, and every node whose tree path runs
//     through it (its subtree), has lost its distance.  Each of them takes
//     the best it can reach through an arc to a node outside that set.
//  2. An arc that appeared or shrank offers its source a shorter way.
//  3. The nodes whose distance fell hand it on through their in-arcs in
//     distance order, as Dijkstra does, until nothing falls.
// Nodes outside the subtrees of step 1 keep a distance that is still exact
// (their tree path is untouched, and arcs that shrank are offered in step 2),
// so what step 3 settles is a Dijkstra over the changed part only.  The cost
// follows what changed, not the graph's size; a new target builds the tree
// anew, one Dijkstra over the whole graph from the target.
#pragma once

#include <cstdint>
#include <queue>
#include <utility>
#include <vector>

#include "graph/route.h"
#include "graph/view_graph.h"

namespace microsnap::graph {

class RouteTree {
 public:
  // The route from `sources` to `target` on `graph`, whose arcs changed by
  // `changes` since the last call.  The first call, a new target and a log
  // that cannot tell (`changes.everything`) build the tree anew.  The same
  // length as a search from the sources (Dijkstra's); a route of equal length
  // may take another path.  Unreachable routes leave `settled` at 0.
  Route find(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target,
             const ViewGraph::ArcChanges& changes);
  // Forgets the tree: the next find builds it anew.
  void clear() { target_ = -1; }
  // Node `id`'s distance to the target in degrees (infinity when no arcs
  // join them, or the node is not in the tree yet).
  [[nodiscard]] double distance(int id) const;
  // What the last find did: nodes whose distance was taken away in step 1,
  // and nodes settled in step 3 (the whole graph's part joined to the target
  // when the tree was built anew).
  struct Work {
    int invalidated = 0;
    int settled = 0;
    bool rebuilt = false;
  };
  [[nodiscard]] const Work& lastWork() const { return work_; }

 private:
  void build(const ViewGraph& graph, int target);
  void update(const ViewGraph& graph, const std::vector<std::pair<int, int>>& arcs);
  void lower(int node, double dist, int nextNode, int nextArc);
  void propagate(const ViewGraph& graph);

  int target_ = -1;
  std::vector<double> dist_;
  std::vector<int> nextNode_;  // towards the target; -1 at the target and where none
  std::vector<int> nextArc_;   // the arc to nextNode_ (its id)
  std::vector<std::uint8_t> mark_;
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open_;
  Work work_;
};

}  // namespace microsnap::graph
