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
  if (state_.size() < n) state_.resize(n, State{0.0, -1, 0, false});
  if (++query_ == 0) {  // the stamp wrapped: forget everything once
    for (State& s : state_) s.stamp = 0;
    query_ = 1;
  }
  // h(v) = c * bearing distance to the goal, in degrees (see route.h).
  const double c = graph.heuristicScale();
  const features::Bearing goal = graph.bearing(target);
  const double goalAz = features::radToDeg(goal.azimuth_rad);
  const double goalEl = features::radToDeg(goal.elevation_rad);
  auto h = [&](Node v) {
    const features::Bearing& b = graph.bearing(v);
    double dy = features::radToDeg(b.azimuth_rad) - goalAz;  // in (-360, 360)
    if (dy >= 180.0) dy -= 360.0;
    if (dy < -180.0) dy += 360.0;
    const double dp = features::radToDeg(b.elevation_rad) - goalEl;
    return c * std::sqrt(dy * dy + dp * dp);
  };
  auto at = [&](int id) -> State& {
    State& s = state_[id];
    if (s.stamp != query_) s = State{std::numeric_limits<double>::infinity(), -1, query_, false};
    return s;
  };

  using Entry = std::pair<double, int>;  // (distance + heuristic, node id)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const auto offsets = offsetsById(graph, sources);
  for (const auto& [id, offset] : offsets) {
    State& s = at(id);
    s.dist = offset.length_deg();
    open.emplace(s.dist + h(graph.nodeFromId(id)), id);
  }
  Route r;
  const int targetId = graph.id(target);
  const auto& length = graph.lengthMap();
  while (!open.empty()) {
    const int id = open.top().second;
    open.pop();
    State& u = state_[id];
    if (u.closed) continue;  // a stale entry
    u.closed = true;
    ++r.settled;
    if (id == targetId) break;
    const double du = u.dist;
    for (Digraph::OutArcIt a(g, graph.nodeFromId(id)); a != lemon::INVALID; ++a) {
      const Node v = g.target(a);
      const int vid = graph.id(v);
      State& sv = at(vid);
      const double d = du + length[a];
      if (sv.closed || !(d < sv.dist)) continue;
      sv.dist = d;
      sv.predArc = Digraph::id(a);
      open.emplace(d + h(v), vid);
    }
  }
  if (state_[targetId].stamp != query_ || !state_[targetId].closed) return r;
  r.length_deg = state_[targetId].dist;
  tracePath(
      graph, target,
      [&](Node v) {
        const int arc = state_[graph.id(v)].predArc;
        return arc < 0 ? Arc(lemon::INVALID) : Digraph::arcFromId(arc);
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
