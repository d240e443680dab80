#include "graph/route_tree.h"

#include <limits>
#include <stdexcept>

namespace microsnap::graph {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

double RouteTree::distance(int id) const {
  if (target_ < 0 || id < 0 || id >= static_cast<int>(dist_.size())) return kInf;
  return dist_[static_cast<std::size_t>(id)];
}

Route RouteTree::find(const ViewGraph& graph, const std::vector<RouteSource>& sources, Node target,
                      const ViewGraph::ArcChanges& changes) {
  work_ = {};
  Route r;
  if (target == lemon::INVALID || !graph.valid(graph.id(target))) {
    clear();
    r.why = Route::Unreachable::NoTarget;
    return r;
  }
  const int t = graph.id(target);
  if (t != target_ || changes.everything) {
    build(graph, t);
  } else {
    update(graph, changes.arcs);
  }
  if (sources.empty()) return r;  // nothing in view

  // The source whose offset plus distance is least; ties go to the lower id,
  // then to the earlier listed.
  const RouteSource* best = nullptr;
  double bestLength = kInf;
  for (const RouteSource& s : sources) {
    const double length = s.offset.length_deg() + distance(graph.id(s.node));
    if (length < bestLength ||
        (length == bestLength && best != nullptr && graph.id(s.node) < graph.id(best->node))) {
      best = &s;
      bestLength = length;
    }
  }
  if (best == nullptr || !(bestLength < kInf)) {
    r.why = Route::Unreachable::NotJoined;
    return r;
  }
  Rotation2 arcs;
  int v = graph.id(best->node);
  r.path.push_back(v);
  while (v != target_) {
    if (r.path.size() > dist_.size()) throw std::logic_error("RouteTree: the tree has a cycle");
    const int a = nextArc_[static_cast<std::size_t>(v)];
    arcs += graph.rotation(Digraph::arcFromId(a));
    v = nextNode_[static_cast<std::size_t>(v)];
    r.path.push_back(v);
  }
  r.net = best->offset + arcs;
  r.length_deg = bestLength;
  r.settled = work_.settled;
  r.reachable = true;
  r.why = Route::Unreachable::No;
  return r;
}

void RouteTree::build(const ViewGraph& graph, int target) {
  const auto n = static_cast<std::size_t>(graph.nodeCount());
  dist_.assign(n, kInf);
  nextNode_.assign(n, -1);
  nextArc_.assign(n, -1);
  mark_.assign(n, 0);
  open_ = {};
  target_ = target;
  work_.rebuilt = true;
  dist_[static_cast<std::size_t>(target)] = 0.0;
  open_.emplace(0.0, target);
  propagate(graph);
}

void RouteTree::lower(int node, double dist, int nextNode, int nextArc) {
  const auto i = static_cast<std::size_t>(node);
  dist_[i] = dist;
  nextNode_[i] = nextNode;
  nextArc_[i] = nextArc;
  open_.emplace(dist, node);
}

void RouteTree::update(const ViewGraph& graph, const std::vector<std::pair<int, int>>& arcs) {
  const auto n = static_cast<std::size_t>(graph.nodeCount());
  if (dist_.size() < n) {  // nodes added since: not joined to the target yet
    dist_.resize(n, kInf);
    nextNode_.resize(n, -1);
    nextArc_.resize(n, -1);
    mark_.resize(n, 0);
  }
  const Digraph& g = graph.digraph();
  const auto& length = graph.lengthMap();

  // 1. Tree arcs that went or grew: their sources and subtrees lose their distances.
  std::vector<int> lost;
  for (const auto& [u, w] : arcs) {
    const auto iu = static_cast<std::size_t>(u);
    if (nextNode_[iu] != w || mark_[iu]) continue;
    const auto a = graph.findArc(graph.nodeFromId(u), graph.nodeFromId(w));
    if (a && !(length[*a] + dist_[static_cast<std::size_t>(w)] > dist_[iu])) continue;
    mark_[iu] = 1;
    lost.push_back(u);
  }
  for (std::size_t k = 0; k < lost.size(); ++k) {  // the subtrees, through in-arcs
    const Node x = graph.nodeFromId(lost[k]);
    for (Digraph::InArcIt a(g, x); a != lemon::INVALID; ++a) {
      const int y = graph.id(g.source(a));
      const auto iy = static_cast<std::size_t>(y);
      if (nextNode_[iy] == lost[k] && !mark_[iy]) {
        mark_[iy] = 1;
        lost.push_back(y);
      }
    }
  }
  for (const int x : lost) {
    const auto i = static_cast<std::size_t>(x);
    dist_[i] = kInf;
    nextNode_[i] = nextArc_[i] = -1;
  }
  for (const int x : lost) {  // the best way out of the lost set
    double best = kInf;
    int via = -1, viaArc = -1;
    for (Digraph::OutArcIt a(g, graph.nodeFromId(x)); a != lemon::INVALID; ++a) {
      const int y = graph.id(g.target(a));
      if (mark_[static_cast<std::size_t>(y)]) continue;
      const double d = length[a] + dist_[static_cast<std::size_t>(y)];
      if (d < best) {
        best = d;
        via = y;
        viaArc = Digraph::id(a);
      }
    }
    if (best < kInf) lower(x, best, via, viaArc);
  }
  for (const int x : lost) mark_[static_cast<std::size_t>(x)] = 0;
  work_.invalidated = static_cast<int>(lost.size());

  // 2. Arcs that appeared or shrank offer their sources a shorter way.
  for (const auto& [u, w] : arcs) {
    const double dw = dist_[static_cast<std::size_t>(w)];
    if (!(dw < kInf)) continue;
    const auto a = graph.findArc(graph.nodeFromId(u), graph.nodeFromId(w));
    if (!a) continue;
    const double d = length[*a] + dw;
    if (d < dist_[static_cast<std::size_t>(u)]) lower(u, d, w, Digraph::id(*a));
  }
  // 3. What fell is handed on.
  propagate(graph);
}

void RouteTree::propagate(const ViewGraph& graph) {
  const Digraph& g = graph.digraph();
  const auto& length = graph.lengthMap();
  while (!open_.empty()) {
    const auto [d, x] = open_.top();
    open_.pop();
    if (d > dist_[static_cast<std::size_t>(x)]) continue;  // lowered again since
    ++work_.settled;
    for (Digraph::InArcIt a(g, graph.nodeFromId(x)); a != lemon::INVALID; ++a) {
      const int y = graph.id(g.source(a));
      const double dy = length[a] + d;
      if (dy < dist_[static_cast<std::size_t>(y)]) lower(y, dy, x, Digraph::id(a));
    }
  }
}

}  // namespace microsnap::graph
