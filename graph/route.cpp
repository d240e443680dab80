#include "graph/route.h"

#include <lemon/dijkstra.h>

#include <algorithm>
#include <limits>
#include <utility>

#include "graph/astar.h"

namespace microsnap::graph {

namespace {

constexpr double kUnreached = std::numeric_limits<double>::infinity();

// A node listed twice keeps its smaller offset.
SourceOffsets offsetsById(const std::vector<RouteSource>& sources) {
  SourceOffsets offsets;
  for (const RouteSource& s : sources) {
    const auto [it, fresh] = offsets.emplace(Digraph::id(s.node), s.offset);
    if (!fresh && s.offset.length_deg() < it->second.length_deg()) it->second = s.offset;
  }
  return offsets;
}

Route dijkstra(const ViewGraph& graph, const SourceOffsets& offsets, Node target) {
  lemon::Dijkstra<Digraph, Digraph::ArcMap<double>> search(graph.digraph(), graph.lengthMap());
  search.init();
  for (const auto& [id, offset] : offsets) {
    search.addSource(graph.nodeFromId(id), offset.length_deg());
  }
  Route r;
  // An arc of infinite length (inactive: ViewGraph's weighting) joins nothing.
  while (!search.emptyQueue() && search.currentDist(search.nextNode()) < kUnreached) {
    const Node n = search.processNextNode();
    ++r.settled;
    if (n == target) break;
  }
  if (!search.processed(target)) return r;
  r.length_deg = search.dist(target);
  tracePath(
      graph.digraph(), graph.rotationMap(), target, [&](Node v) { return search.predArc(v); },
      offsets, r);
  return r;
}

Route noTarget() {
  Route r;
  r.why = Route::Unreachable::NoTarget;
  return r;
}

}  // namespace

void SearchState::begin(std::size_t nodes) {
  if (labels_.size() < nodes) labels_.resize(nodes, Label{0.0, -1, 0, false});
  if (++query_ == 0) {  // the stamp wrapped: forget everything once
    for (Label& l : labels_) l.stamp = 0;
    query_ = 1;
  }
}

void BiSearchState::begin(std::size_t nodes) {
  if (labels_.size() < nodes) labels_.resize(nodes, Label{{0.0, 0.0}, {-1, -1}, 0, {false, false}});
  if (++query_ == 0) {
    for (Label& l : labels_) l.stamp = 0;
    query_ = 1;
  }
}

Route RoutePlanner::find(const ViewGraph& graph, const std::vector<RouteSource>& sources,
                         Node target, RouteAlgorithm algorithm) {
  if (target == lemon::INVALID) return noTarget();
  if (sources.empty()) return Route{};  // nothing in view
  const SourceOffsets offsets = offsetsById(sources);
  const BearingDegMap bearing(graph.bearingMap());
  const RouteMaps maps(graph.digraph(), graph.lengthMap(), graph.rotationMap(), bearing,
                       graph.heuristicScale());
  Route r;
  switch (algorithm) {
    case RouteAlgorithm::Dijkstra:
      r = dijkstra(graph, offsets, target);
      break;
    case RouteAlgorithm::AStar:
      r = aStar(maps, offsets, target, state_);
      break;
    case RouteAlgorithm::Bidirectional:
      r = bidirectionalAStar(maps, offsets, target, biState_);
      break;
  }
  if (!r.reachable) r.why = Route::Unreachable::NotJoined;
  return r;
}

RouteSnapshot::RouteSnapshot(const ViewGraph& graph, int landmarks, bool pruneDominated)
    : length_(g_), rotation_(g_), bearing_(g_), heuristicScale_(graph.heuristicScale()) {
  // Built from the arc list in id order rather than copied with
  // StaticDigraph::build(digraph, nodeRef, arcRef): that copy numbers the nodes
  // as ListDigraph lists them, newest first, and A* settles equal priorities in
  // id order, so ties would go the other way.  Keeping the ids keeps the routes.
  const lemon::ListDigraph& from = graph.digraph();
  const lemon::ListDigraph::ArcMap<double>& length = graph.lengthMap();
  const int n = graph.nodeCount();
  std::vector<std::pair<int, int>> arcs;  // (source, target), grouped by source
  std::vector<lemon::ListDigraph::Arc> kept;
  arcs.reserve(static_cast<std::size_t>(graph.arcCount()));
  kept.reserve(static_cast<std::size_t>(graph.arcCount()));
  // An arc longer than a path of two arcs between its ends is on no shortest
  // route (every arc of a shortest route is a shortest route itself), so
  // leaving all such arcs out keeps every distance.  "Longer" with a margin of
  // 1e-12 relative, above the sum's rounding.  (A search from each node to
  // its longest arc's length finds all arcs longer than their ends' distance:
  // on a 4449-node map 217,028 arcs kept instead of 264,230, in 5 s instead
  // of 0.3 s, for routes 4% faster.)
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> direct, twoArcs;
  if (pruneDominated) {
    direct.assign(static_cast<std::size_t>(n), kInf);
    twoArcs.assign(static_cast<std::size_t>(n), kInf);
  }
  for (int id = 0; id < n; ++id) {
    const Node u = graph.nodeFromId(id);
    if (pruneDominated) {
      for (lemon::ListDigraph::OutArcIt a(from, u); a != lemon::INVALID; ++a) {
        direct[graph.id(from.target(a))] = length[a];
      }
      for (lemon::ListDigraph::OutArcIt a(from, u); a != lemon::INVALID; ++a) {
        for (lemon::ListDigraph::OutArcIt b(from, from.target(a)); b != lemon::INVALID; ++b) {
          const int v = graph.id(from.target(b));
          if (direct[v] < kInf) twoArcs[v] = std::min(twoArcs[v], length[a] + length[b]);
        }
      }
    }
    for (lemon::ListDigraph::OutArcIt a(from, u); a != lemon::INVALID; ++a) {
      const int v = graph.id(from.target(a));
      if (pruneDominated && length[a] > twoArcs[v] * (1.0 + 1e-12)) continue;
      arcs.emplace_back(id, v);
      kept.push_back(a);
    }
    if (pruneDominated) {
      for (lemon::ListDigraph::OutArcIt a(from, u); a != lemon::INVALID; ++a) {
        direct[graph.id(from.target(a))] = twoArcs[graph.id(from.target(a))] = kInf;
      }
    }
  }
  g_.build(n, arcs.begin(), arcs.end());
  // The copy's arcs are numbered in the list's order.
  for (int id = 0; id < n; ++id)
    bearing_[Digraph::node(id)] = degreesOf(graph.bearing(graph.nodeFromId(id)));
  for (std::size_t index = 0; index < kept.size(); ++index) {
    length_[Digraph::arc(static_cast<int>(index))] = length[kept[index]];
    rotation_[Digraph::arc(static_cast<int>(index))] = graph.rotation(kept[index]);
  }
  if (landmarks > 0) chooseLandmarks(landmarks);
}

void RouteSnapshot::chooseLandmarks(int count) {
  // Farthest-first: the first landmark is the node farthest from the first
  // node with arcs, each next the node farthest (by the smaller of the two
  // directions) from every landmark before it; nodes without arcs (merged
  // ones) are never chosen.  Nodes another landmark does not reach count as
  // farthest, so a part of the graph apart from the rest gets its own.
  const int n = g_.nodeNum();
  std::vector<int> chosen;
  std::vector<double> nearest(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  std::vector<double> from, to, fromTo;
  auto hasArcs = [&](int id) { return Digraph::OutArcIt(g_, Digraph::node(id)) != lemon::INVALID; };
  int start = 0;
  while (start < n && !hasArcs(start)) ++start;
  if (start == n) return;
  distancesOf(g_, length_, start, false, from);
  std::vector<std::vector<double>> rows;
  for (int l = 0; l < count; ++l) {
    int next = -1;
    double farthest = -1.0;
    for (int id = 0; id < n; ++id) {
      const double d = l == 0 ? from[id] : nearest[id];
      if (!hasArcs(id) || std::find(chosen.begin(), chosen.end(), id) != chosen.end()) continue;
      if (d > farthest) {
        farthest = d;
        next = id;
      }
    }
    if (next < 0 || farthest <= 0.0) break;
    chosen.push_back(next);
    distancesOf(g_, length_, next, false, from);
    distancesOf(g_, length_, next, true, to);
    for (int id = 0; id < n; ++id) nearest[id] = std::min({nearest[id], from[id], to[id]});
    rows.push_back(from);
    rows.push_back(to);
  }
  const int k = static_cast<int>(chosen.size());
  fromTo.resize(static_cast<std::size_t>(n) * 2 * static_cast<std::size_t>(k));
  for (int id = 0; id < n; ++id) {
    for (int r = 0; r < 2 * k; ++r) fromTo[static_cast<std::size_t>(id) * 2 * k + r] = rows[r][id];
  }
  landmarks_ = Landmarks(k, std::move(fromTo));
  landmarks_.setNodes(std::move(chosen));
}

Route RoutePlanner::find(const RouteSnapshot& snapshot, const std::vector<RouteSource>& sources,
                         int targetId, RouteAlgorithm algorithm) {
  if (targetId < 0 || targetId >= snapshot.nodeCount()) return noTarget();
  SourceOffsets offsets = offsetsById(sources);
  std::erase_if(offsets, [&](const auto& s) { return s.first >= snapshot.nodeCount(); });
  if (offsets.empty()) return Route{};  // nothing in view that the snapshot holds
  const bool dijkstra = algorithm == RouteAlgorithm::Dijkstra;
  const RouteMaps maps(snapshot.digraph(), snapshot.lengthMap(), snapshot.rotationMap(),
                       snapshot.bearingMap(), dijkstra ? 0.0 : snapshot.heuristicScale(),
                       dijkstra ? nullptr : snapshot.landmarks());
  const RouteSnapshot::Digraph::Node target = RouteSnapshot::Digraph::node(targetId);
  Route r = algorithm == RouteAlgorithm::Bidirectional
                ? bidirectionalAStar(maps, offsets, target, biState_)
                : aStar(maps, offsets, target, state_);
  if (!r.reachable) r.why = Route::Unreachable::NotJoined;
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
