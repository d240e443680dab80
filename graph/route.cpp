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
  r.why = Route::Unreachable::No;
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
  Route r;
  if (target == lemon::INVALID) {
    r.why = Route::Unreachable::NoTarget;
  } else if (!sources.empty()) {
    r = algorithm == RouteAlgorithm::Dijkstra ? dijkstra(graph, sources, target)
                                              : aStar(graph, sources, target);
    if (!r.reachable) r.why = Route::Unreachable::NotJoined;
  }
  return r;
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

void RoutePlanner::beginQuery(std::size_t nodes) {
  if (state_.size() < nodes) state_.resize(nodes, State{0.0, -1, 0, false});
  if (++query_ == 0) {  // the stamp wrapped: forget everything once
    for (State& s : state_) s.stamp = 0;
    query_ = 1;
  }
}

Route RoutePlanner::aStar(const ViewGraph& graph, const std::vector<RouteSource>& sources,
                          Node target) {
  const Digraph& g = graph.digraph();
  beginQuery(static_cast<std::size_t>(graph.nodeCount()));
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

RouteSnapshot::RouteSnapshot(const ViewGraph& graph) : heuristicScale_(graph.heuristicScale()) {
  const Digraph& g = graph.digraph();
  const int n = graph.nodeCount();
  firstArc_.assign(static_cast<std::size_t>(n) + 1, 0);
  place_.resize(n);
  target_.reserve(graph.arcCount());
  length_.reserve(graph.arcCount());
  rotation_.reserve(graph.arcCount());
  for (int id = 0; id < n; ++id) {
    const Node u = graph.nodeFromId(id);
    firstArc_[id] = static_cast<int>(target_.size());
    place_[id] = {features::radToDeg(graph.bearing(u).azimuth_rad),
                  features::radToDeg(graph.bearing(u).elevation_rad)};
    for (Digraph::OutArcIt a(g, u); a != lemon::INVALID; ++a) {
      target_.push_back(graph.id(g.target(a)));
      length_.push_back(graph.lengthMap()[a]);
      rotation_.push_back(graph.rotation(a));
    }
  }
  firstArc_[n] = static_cast<int>(target_.size());
}

Route RoutePlanner::find(const RouteSnapshot& s, const std::vector<RouteSource>& sources,
                         int targetId, const ViewGraph& graph) {
  Route r;
  if (targetId < 0 || targetId >= s.nodeCount()) r.why = Route::Unreachable::NoTarget;
  if (sources.empty() || targetId < 0 || targetId >= s.nodeCount()) return r;
  r.why = Route::Unreachable::NotJoined;  // until the target is settled
  beginQuery(static_cast<std::size_t>(s.nodeCount()));
  const double c = s.heuristicScale_;
  const RouteSnapshot::Place goal = s.place_[targetId];
  auto h = [&](int v) {
    const RouteSnapshot::Place& p = s.place_[v];
    double dy = p.azimuth_deg - goal.azimuth_deg;
    if (dy >= 180.0) dy -= 360.0;
    if (dy < -180.0) dy += 360.0;
    const double dp = p.elevation_deg - goal.elevation_deg;
    return c * std::sqrt(dy * dy + dp * dp);
  };
  auto at = [&](int id) -> State& {
    State& st = state_[id];
    if (st.stamp != query_) st = State{std::numeric_limits<double>::infinity(), -1, query_, false};
    return st;
  };
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const auto offsets = offsetsById(graph, sources);
  for (const auto& [id, offset] : offsets) {
    State& st = at(id);
    st.dist = offset.length_deg();
    open.emplace(st.dist + h(id), id);
  }
  while (!open.empty()) {
    const int id = open.top().second;
    open.pop();
    State& u = state_[id];
    if (u.closed) continue;
    u.closed = true;
    ++r.settled;
    if (id == targetId) break;
    const double du = u.dist;
    for (int a = s.firstArc_[id], end = s.firstArc_[id + 1]; a < end; ++a) {
      const int v = s.target_[a];
      State& sv = at(v);
      const double d = du + s.length_[a];
      if (sv.closed || !(d < sv.dist)) continue;
      sv.dist = d;
      sv.predArc = a;  // an index into the snapshot's arcs
      open.emplace(d + h(v), v);
    }
  }
  if (state_[targetId].stamp != query_ || !state_[targetId].closed) return r;
  r.length_deg = state_[targetId].dist;
  // Walk back: the source of snapshot arc a is the node whose range holds it.
  Rotation2 arcs;
  int v = targetId;
  r.path.push_back(v);
  while (state_[v].predArc >= 0) {
    const int a = state_[v].predArc;
    arcs += s.rotation_[a];
    v = static_cast<int>(std::upper_bound(s.firstArc_.begin(), s.firstArc_.end(), a) -
                         s.firstArc_.begin()) -
        1;
    r.path.push_back(v);
  }
  std::reverse(r.path.begin(), r.path.end());
  r.net = offsets.at(v) + arcs;
  r.reachable = true;
  r.why = Route::Unreachable::No;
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
