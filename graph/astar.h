// A* from the current view to a target, written once over the graph type, in
// LEMON's style: any digraph GR (its Node, Arc, OutArcIt, source, target, id,
// nodeFromId, arcFromId, maxNodeId) and maps beside it keyed by GR's arcs and
// nodes.  route.cpp runs it on the ViewGraph's ListDigraph and on a
// RouteSnapshot's StaticDigraph; see route.h for the heuristic and why it
// stays exact.
#pragma once

#include <lemon/core.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <unordered_map>
#include <utility>
#include <vector>

#include "graph/route.h"

namespace microsnap::graph {

// The route's sources by node id, each with its offset from the optical axis.
using SourceOffsets = std::unordered_map<int, Rotation2>;

// A read map (LEMON's concept: Key, Value, operator[]) that shows a map of
// features::Bearing in degrees, converting on each read.
template <typename M>
class BearingDegMap {
 public:
  using Key = typename M::Key;
  using Value = BearingDeg;
  explicit BearingDegMap(const M& radians) : radians_(radians) {}
  Value operator[](const Key& k) const { return degreesOf(radians_[k]); }

 private:
  const M& radians_;
};

// What a route search reads of a graph: its structure and, beside it, the arc
// lengths in degrees (LEN: Arc -> double), the arcs' rotations (ROT: Arc ->
// Rotation2), the nodes' bearings (BEARING: Node -> BearingDeg) and the scale
// that keeps the bearing heuristic consistent on this graph.
template <typename GR, typename LEN, typename ROT, typename BEARING>
struct RouteMaps {
  using Digraph = GR;
  RouteMaps(const GR& g, const LEN& len, const ROT& rot, const BEARING& bear, double scale)
      : digraph(g), length(len), rotation(rot), bearing(bear), heuristicScale(scale) {}
  const GR& digraph;
  const LEN& length;
  const ROT& rotation;
  const BEARING& bearing;
  double heuristicScale;
};

// Walks predecessor arcs back from the target and fills the route's path (GR's
// node ids), net rotation and reachability.
template <typename GR, typename ROT, typename PredArc>
void tracePath(const GR& g, const ROT& rotation, typename GR::Node target, PredArc predArc,
               const SourceOffsets& offsets, Route& r) {
  Rotation2 arcs;
  typename GR::Node v = target;
  r.path.push_back(g.id(v));
  for (typename GR::Arc a = predArc(v); a != lemon::INVALID; a = predArc(v)) {
    arcs += rotation[a];
    v = g.source(a);
    r.path.push_back(g.id(v));
  }
  std::reverse(r.path.begin(), r.path.end());
  r.net = offsets.at(g.id(v)) + arcs;
  r.reachable = true;
  r.why = Route::Unreachable::No;
}

// A* from `sources` to `target`; the route is exact (see route.h).  Equal
// priorities are settled in node id order, so two graphs with the same ids and
// values give the same routes.
template <typename GR, typename LEN, typename ROT, typename BEARING>
Route aStar(const RouteMaps<GR, LEN, ROT, BEARING>& m, const SourceOffsets& sources,
            typename GR::Node target, SearchState& state) {
  using Node = typename GR::Node;
  using Arc = typename GR::Arc;
  const GR& g = m.digraph;
  state.begin(static_cast<std::size_t>(g.maxNodeId() + 1));
  // h(v) = c * bearing distance to the goal, in degrees.
  const double c = m.heuristicScale;
  const BearingDeg goal = m.bearing[target];
  auto h = [&](Node v) {
    const BearingDeg b = m.bearing[v];
    double dy = b.azimuth_deg - goal.azimuth_deg;  // in (-360, 360)
    if (dy >= 180.0) dy -= 360.0;
    if (dy < -180.0) dy += 360.0;
    const double dp = b.elevation_deg - goal.elevation_deg;
    return c * std::sqrt(dy * dy + dp * dp);
  };

  using Entry = std::pair<double, int>;  // (distance + heuristic, node id)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  for (const auto& [id, offset] : sources) {
    SearchState::Label& s = state.at(id);
    s.dist = offset.length_deg();
    open.emplace(s.dist + h(g.nodeFromId(id)), id);
  }
  Route r;
  const int targetId = g.id(target);
  while (!open.empty()) {
    const int id = open.top().second;
    open.pop();
    SearchState::Label& u = state.at(id);
    if (u.closed) continue;  // a stale entry
    u.closed = true;
    ++r.settled;
    if (id == targetId) break;
    const double du = u.dist;
    for (typename GR::OutArcIt a(g, g.nodeFromId(id)); a != lemon::INVALID; ++a) {
      const Node v = g.target(a);
      const int vid = g.id(v);
      SearchState::Label& sv = state.at(vid);
      const double d = du + m.length[a];
      if (sv.closed || !(d < sv.dist)) continue;
      sv.dist = d;
      sv.predArc = g.id(a);
      open.emplace(d + h(v), vid);
    }
  }
  if (!state.closed(targetId)) return r;
  r.length_deg = state.at(targetId).dist;
  tracePath(
      g, m.rotation, target,
      [&](Node v) {
        const int arc = state.at(g.id(v)).predArc;
        return arc < 0 ? Arc(lemon::INVALID) : g.arcFromId(arc);
      },
      sources, r);
  return r;
}

}  // namespace microsnap::graph
