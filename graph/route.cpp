#include "graph/route.h"

#include <lemon/dijkstra.h>

#include <algorithm>
#include <limits>
#include <queue>
#include <unordered_map>

namespace microsnap::graph {

namespace {

// Walks predecessor arcs back from the target and fills path, net and length.
template <typename PredArc>
void tracePath(const ViewGraph& graph, Node target, PredArc predArc,
               const std::unordered_map<int, Rotation2>& offsets, Route& r) {
  const Digraph& g = graph.digraph();
  Rotation2 arcs;
  Node v = target;
  r.path.push_back(graph.id(v));
  for (Arc a = predArc(v); a != lemon::INVALID; a = predArc(v)) {
    arcs += graph.rotation(a);
    v = g.source(a);
    r.path.push_back(graph.id(v));
  }
  std::reverse(r.path.begin(), r.path.end());
  r.net = offsets.at(graph.id(v)) + arcs;
  r.reachable = true;
}

std::unordered_map<int, Rotation2> offsetsById(const ViewGraph& graph,
                                               const std::vector<RouteSource>& sources) {
  std::unordered_map<int, Rotation2> offsets;
  for (const RouteSource& s : sources) {
    const auto [it, fresh] = offsets.emplace(graph.id(s.node), s.offset);
    if (!fresh && s.offset.length_deg() < it->second.length_deg()) it->second = s.offset;
  }
  return offsets;
}

}  // namespace

Route RoutePlanner::find(const ViewGraph& graph, const std::vector<RouteSource>& sources,
                         Node target, RouteAlgorithm algorithm) {
  if (sources.empty() || target == lemon::INVALID) return {};
  return algorithm == RouteAlgorithm::Dijkstra ? dijkstra(graph, sources, target)
                                               : aStar(graph, sources, target);
}

Route RoutePlanner::dijkstra(const ViewGraph& graph, const std::vector<RouteSource>& sources,
                             Node target) {
  const auto offsets = offsetsById(graph, sources);
  lemon::Dijkstra<Digraph, Digraph::ArcMap<double>> search(graph.digraph(), graph.lengthMap());
  search.init();
  for (const auto& [id, offset] : offsets) {
    search.addSource(graph.nodeFromId(id), offset.length_deg());
  }
  Route r;
  while (!search.emptyQueue()) {
    const Node n = search.processNextNode();
    ++r.settled;
    if (n == target) break;
  }
  if (!search.processed(target)) return r;
  r.length_deg = search.dist(target);
  tracePath(
      graph, target, [&](Node v) { return search.predArc(v); }, offsets, r);
  return r;
}

Route RoutePlanner::aStar(const ViewGraph& graph, const std::vector<RouteSource>& sources,
                          Node target) {
  const Digraph& g = graph.digraph();
  const auto n = static_cast<std::size_t>(graph.nodeCount());
  if (dist_.size() < n) {
    dist_.resize(n);
    predArc_.resize(n);
    stamp_.resize(n, 0);
    closed_.resize(n, 0);
  }
  if (++query_ == 0) {  // the stamp wrapped: forget everything once
    std::fill(stamp_.begin(), stamp_.end(), 0);
    query_ = 1;
  }
  const double c = graph.heuristicScale();
  const features::Bearing goal = graph.bearing(target);
  auto h = [&](Node v) { return c * bearingDistance_deg(graph.bearing(v), goal); };
  auto fresh = [&](int id) {
    if (stamp_[id] != query_) {
      stamp_[id] = query_;
      dist_[id] = std::numeric_limits<double>::infinity();
      predArc_[id] = -1;
      closed_[id] = 0;
    }
  };

  using Entry = std::pair<double, int>;  // (distance + heuristic, node id)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const auto offsets = offsetsById(graph, sources);
  for (const auto& [id, offset] : offsets) {
    fresh(id);
    dist_[id] = offset.length_deg();
    open.emplace(dist_[id] + h(graph.nodeFromId(id)), id);
  }
  Route r;
  const int targetId = graph.id(target);
  const auto& length = graph.lengthMap();
  while (!open.empty()) {
    const auto [key, id] = open.top();
    open.pop();
    if (closed_[id]) continue;  // a stale entry
    closed_[id] = 1;
    ++r.settled;
    if (id == targetId) break;
    const Node u = graph.nodeFromId(id);
    for (Digraph::OutArcIt a(g, u); a != lemon::INVALID; ++a) {
      const Node v = g.target(a);
      const int vid = graph.id(v);
      fresh(vid);
      const double d = dist_[id] + length[a];
      if (closed_[vid] || !(d < dist_[vid])) continue;
      dist_[vid] = d;
      predArc_[vid] = Digraph::id(a);
      open.emplace(d + h(v), vid);
    }
  }
  if (stamp_[targetId] != query_ || !closed_[targetId]) return r;
  r.length_deg = dist_[targetId];
  tracePath(
      graph, target,
      [&](Node v) {
        return predArc_[graph.id(v)] < 0 ? Arc(lemon::INVALID)
                                         : Digraph::arcFromId(predArc_[graph.id(v)]);
      },
      offsets, r);
  return r;
}

Rotation2 sumRotations(const ViewGraph& graph, const std::vector<int>& path) {
  Rotation2 sum;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const auto a = graph.findArc(graph.nodeFromId(path[i]), graph.nodeFromId(path[i + 1]));
    if (a) sum += graph.rotation(*a);
  }
  return sum;
}

}  // namespace microsnap::graph
