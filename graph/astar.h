// A* and bidirectional A* from the current view to a target, written once over
// the graph type, in LEMON's style: any digraph GR (its Node, Arc, OutArcIt,
// InArcIt, source, target, id, nodeFromId, arcFromId, maxNodeId) and maps
// beside it keyed by GR's arcs and nodes.  route.cpp runs them on the
// ViewGraph's ListDigraph and on a RouteSnapshot's StaticDigraph; see route.h
// for the heuristic and why it stays exact.
#pragma once

#include <lemon/core.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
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
  RouteMaps(const GR& g, const LEN& len, const ROT& rot, const BEARING& bear, double scale,
            const Landmarks* marks = nullptr)
      : digraph(g),
        length(len),
        rotation(rot),
        bearing(bear),
        heuristicScale(scale),
        landmarks(marks) {}
  const GR& digraph;
  const LEN& length;
  const ROT& rotation;
  const BEARING& bearing;
  double heuristicScale;
  const Landmarks* landmarks;  // by GR's node ids; A* (not the bidirectional) reads them
};

// The landmarks' bound on the distance to one target (route.h).  Of its terms
// that can bound (finite at the target), the query keeps the kTerms largest
// at one source, the best for this query (Goldberg and Harrelson's active
// landmarks); a max over fewer terms is a smaller bound but consistent still.
class LandmarkBound {
 public:
  static constexpr int kTerms = 6;

  LandmarkBound(const Landmarks* marks, int target, int source) : marks_(marks) {
    if (marks_ == nullptr) return;
    const double* t = marks_->row(target);
    const double* s = marks_->row(source);
    std::vector<std::pair<double, Term>> ranked;
    for (int l = 0; l < marks_->count(); ++l) {
      // d(L, t) - d(L, v) and d(v, L) - d(t, L).
      if (t[2 * l] < kInf) ranked.push_back({t[2 * l] - s[2 * l], {2 * l, -1.0, t[2 * l]}});
      if (t[2 * l + 1] < kInf) {
        ranked.push_back({s[2 * l + 1] - t[2 * l + 1], {2 * l + 1, 1.0, -t[2 * l + 1]}});
      }
    }
    const std::size_t keep = std::min<std::size_t>(kTerms, ranked.size());
    std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(keep),
                      ranked.end(), [](const auto& a, const auto& b) {
                        return a.first > b.first ||
                               (a.first == b.first && a.second.index < b.second.index);
                      });
    for (std::size_t k = 0; k < keep; ++k) terms_.push_back(ranked[k].second);
  }
  // d(v, t) >= this.
  [[nodiscard]] double operator()(int v) const {
    const double* r = marks_->row(v);
    double h = 0.0;
    for (const Term& t : terms_) h = std::max(h, t.sign * r[t.index] + t.offset);
    return h;
  }

 private:
  struct Term {
    int index;      // in a node's row
    double sign;    // -1: d(L, t) - d(L, v); +1: d(v, L) - d(t, L)
    double offset;  // d(L, t), or -d(t, L)
  };
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  const Landmarks* marks_;
  std::vector<Term> terms_;
};

// Exact distances from `from` to every node (backward: from every node to
// `from`, over in-arcs), for the landmarks; infinity where not reached.
template <typename GR, typename LEN>
void distancesOf(const GR& g, const LEN& length, int from, bool backward, std::vector<double>& d) {
  d.assign(static_cast<std::size_t>(g.maxNodeId() + 1), std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  d[from] = 0.0;
  open.emplace(0.0, from);
  while (!open.empty()) {
    // Plain copies, not a structured binding: the lambda below captures
    // them, which C++20 allows only since Clang 16.
    const double du = open.top().first;
    const int u = open.top().second;
    open.pop();
    if (du > d[u]) continue;
    auto relax = [&](int v, double len) {
      if (du + len < d[v]) {
        d[v] = du + len;
        open.emplace(d[v], v);
      }
    };
    if (backward) {
      for (typename GR::InArcIt a(g, g.nodeFromId(u)); a != lemon::INVALID; ++a) {
        relax(g.id(g.source(a)), length[a]);
      }
    } else {
      for (typename GR::OutArcIt a(g, g.nodeFromId(u)); a != lemon::INVALID; ++a) {
        relax(g.id(g.target(a)), length[a]);
      }
    }
  }
}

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

// The flat-cylinder distance between two bearings in degrees (wrapped yaw,
// pitch), the metric ViewGraph::heuristicScale() is taken in.
inline double bearingDistance_deg(const BearingDeg& a, const BearingDeg& b) {
  double dy = a.azimuth_deg - b.azimuth_deg;  // in (-360, 360)
  if (dy >= 180.0) dy -= 360.0;
  if (dy < -180.0) dy += 360.0;
  const double dp = a.elevation_deg - b.elevation_deg;
  return std::sqrt(dy * dy + dp * dp);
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
  // h(v) = c * bearing distance to the goal, in degrees, or with landmarks
  // the larger of that and theirs.
  const double c = m.heuristicScale;
  const BearingDeg goal = m.bearing[target];
  int near = sources.begin()->first;  // the source of smallest offset picks the landmarks
  for (const auto& [id, offset] : sources) {
    const double o = offset.length_deg(), best = sources.at(near).length_deg();
    if (o < best || (o == best && id < near)) near = id;
  }
  const LandmarkBound alt(m.landmarks, g.id(target), near);
  auto h = [&](Node v) {
    const double bearing = c * bearingDistance_deg(m.bearing[v], goal);
    return m.landmarks == nullptr ? bearing : std::max(bearing, alt(g.id(v)));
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

// Bidirectional A*: a forward search from the sources (each starting at its
// offset) and a backward search from the target over in-arcs, run in turns,
// the side with the smaller key first.  Exact, by this argument.
//
// Potentials.  Let l be the arc lengths, d the bearing metric and c the
// heuristic scale, so c * d(u, v) <= l(u, v) on every arc.  Forward the
// bearing bound to the target is h_t(v) = c * d(v, t); it is consistent:
// h_t(u) <= l(u, v) + h_t(v).  Backward it is a bound on the distance from the
// source SET, o_s + dist(s, v) over sources s with offsets o_s.  With C the
// bearing of a source of smallest offset o_min and K = min_s (o_s - c * d(s, C)),
//   h_s(v) = max(o_min, K + c * d(v, C))
// is such a bound (o_s + c * d(s, v) >= o_s - c * d(s, C) + c * d(v, C) by the
// triangle inequality, and every route is at least o_min long), exact for a
// single source, and consistent backward: h_s(v) <= h_s(u) + l(u, v), as the
// constant is and c * d(., C) grows by at most c * d(u, v) <= l(u, v) along an
// arc (the max of two such bounds is one too).  Only this consistency, not
// the bound, is needed for exactness; the bound makes the search narrow.
// Both searches use the average p(v) = (h_t(v) - h_s(v)) / 2, forward +p and
// backward -p, so both run on the same reduced lengths
//   l'(u, v) = l(u, v) - p(u) + p(v)
//            = (l + h_t(v) - h_t(u)) / 2 + (l + h_s(u) - h_s(v)) / 2 >= 0,
// and each is Dijkstra on l' (forward from the sources with keys o_s + p(s)):
// a node is closed with its exact distance on that side.  Keys: forward
// kf(v) = df(v) + p(v), backward kb(v) = db(v) - p(v).
//
// Meeting and stopping.  Whenever either label of a node improves while the
// other is finite, best = min(best, df + db) there.  The search stops when
// top kf + top kb >= best (the potentials cancel: p forward and -p backward
// add to 0, so no correction term; with unbalanced potentials p_f + p_b = k the
// rule would be top kf + top kb >= best + k, and leaving k out is the classic
// early stop), or when either queue is empty.  Why best is then the shortest:
// take a route P from a source s to t of length L < best.  Let w be the first
// node on P not closed forward and y the last not closed backward.  If w is at
// or after y on P, w has both labels at most P's parts, and df(w) + db(w) <= L
// was offered, so best <= L.  Otherwise w comes before y: w's forward label is
// in the queue with kf(w) <= o_s + l(P[s..w]) + p(w), y's backward one with
// kb(y) <= l(P[y..t]) - p(y), and p(w) - p(y) <= l(P[w..y]) (l' >= 0 along it),
// so top kf + top kb <= L < best: the rule had not stopped.  An empty queue:
// that side has closed every node it reaches, each offered with its exact
// distance (forward: t with df(t); backward: each source s with db(s) while
// df(s) <= o_s).  Settled counts both sides' nodes.
template <typename GR, typename LEN, typename ROT, typename BEARING>
Route bidirectionalAStar(const RouteMaps<GR, LEN, ROT, BEARING>& m, const SourceOffsets& sources,
                         typename GR::Node target, BiSearchState& state) {
  using Node = typename GR::Node;
  using Arc = typename GR::Arc;
  using Label = BiSearchState::Label;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const GR& g = m.digraph;
  state.begin(static_cast<std::size_t>(g.maxNodeId() + 1));
  const double c = m.heuristicScale;
  const BearingDeg goal = m.bearing[target];
  // The backward bound's centre C (the source of smallest offset, the lowest
  // id among equals), o_min and K.
  double oMin = kInf;
  int centreId = -1;
  for (const auto& [id, offset] : sources) {
    const double o = offset.length_deg();
    if (o < oMin || (o == oMin && id < centreId)) {
      oMin = o;
      centreId = id;
    }
  }
  const BearingDeg centre = m.bearing[g.nodeFromId(centreId)];
  double k = kInf;
  for (const auto& [id, offset] : sources) {
    k = std::min(
        k, offset.length_deg() - c * bearingDistance_deg(m.bearing[g.nodeFromId(id)], centre));
  }
  auto p = [&](Node v) {
    const BearingDeg b = m.bearing[v];
    const double toTarget = c * bearingDistance_deg(b, goal);
    const double fromSources = std::max(oMin, k + c * bearingDistance_deg(b, centre));
    return 0.5 * (toTarget - fromSources);
  };

  using Entry = std::pair<double, int>;  // (key, node id)
  using Queue = std::priority_queue<Entry, std::vector<Entry>, std::greater<>>;
  Queue open[2];
  double best = kInf;
  int meet = -1;
  auto offer = [&](int id, const Label& l) {
    const double d = l.dist[0] + l.dist[1];
    if (d < best) {
      best = d;
      meet = id;
    }
  };
  for (const auto& [id, offset] : sources) {
    Label& s = state.at(id);
    s.dist[0] = offset.length_deg();
    open[0].emplace(s.dist[0] + p(g.nodeFromId(id)), id);
  }
  const int targetId = g.id(target);
  {
    Label& t = state.at(targetId);
    t.dist[1] = 0.0;
    open[1].emplace(-p(target), targetId);
    offer(targetId, t);  // the target in view
  }
  // The smallest key on a side, its closed nodes' entries dropped; kInf when empty.
  auto top = [&](int side) {
    Queue& q = open[side];
    while (!q.empty() && state.at(q.top().second).closed[side]) q.pop();
    return q.empty() ? kInf : q.top().first;
  };
  Route r;
  for (;;) {
    const double kf = top(0);
    const double kb = top(1);
    if (kf == kInf || kb == kInf || kf + kb >= best) break;
    const int side = kf <= kb ? 0 : 1;
    const int id = open[side].top().second;
    open[side].pop();
    Label& u = state.at(id);
    u.closed[side] = true;
    ++r.settled;
    const double du = u.dist[side];
    // v reached from u over a (forward: u -> v; backward: v -> u), keyed by
    // its side's potential (+p forward, -p backward).
    auto relax = [&](const Node v, const Arc a) {
      const int vid = g.id(v);
      Label& lv = state.at(vid);
      const double d = du + m.length[a];
      if (lv.closed[side] || !(d < lv.dist[side])) return;
      lv.dist[side] = d;
      lv.link[side] = g.id(a);
      open[side].emplace(side == 0 ? d + p(v) : d - p(v), vid);
      offer(vid, lv);
    };
    if (side == 0) {
      for (typename GR::OutArcIt a(g, g.nodeFromId(id)); a != lemon::INVALID; ++a) {
        relax(g.target(a), a);
      }
    } else {
      for (typename GR::InArcIt a(g, g.nodeFromId(id)); a != lemon::INVALID; ++a) {
        relax(g.source(a), a);
      }
    }
  }
  if (meet < 0) return r;
  // The route: the forward tree back from the meeting node to a source, then
  // the backward tree on to the target; its length summed from the source on,
  // in the order Dijkstra sums it.
  std::vector<Arc> arcs;
  Node v = g.nodeFromId(meet);
  for (int a = state.at(meet).link[0]; a >= 0; a = state.at(g.id(v)).link[0]) {
    arcs.push_back(g.arcFromId(a));
    v = g.source(arcs.back());
  }
  const int first = g.id(v);
  std::reverse(arcs.begin(), arcs.end());
  v = g.nodeFromId(meet);
  for (int a = state.at(meet).link[1]; a >= 0; a = state.at(g.id(v)).link[1]) {
    arcs.push_back(g.arcFromId(a));
    v = g.target(arcs.back());
  }
  const Rotation2& offset = sources.at(first);
  r.length_deg = offset.length_deg();
  r.net = offset;
  r.path.push_back(first);
  for (const Arc a : arcs) {
    r.length_deg += m.length[a];
    r.net += m.rotation[a];
    r.path.push_back(g.id(g.target(a)));
  }
  r.reachable = true;
  r.why = Route::Unreachable::No;
  return r;
}

}  // namespace microsnap::graph
