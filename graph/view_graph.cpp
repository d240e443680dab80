#include "graph/view_graph.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <vector>

namespace microsnap::graph {

float distanceSquared(const Descriptor& a, const Descriptor& b) {
  float s = 0.0f;
  for (int i = 0; i < kDescriptorLength; ++i) {
    const float d = a[i] - b[i];
    s += d * d;
  }
  return s;
}

ViewGraph::ViewGraph()
    : nodeMaps_(std::make_unique<NodeMaps>(g_)), arcMaps_(std::make_unique<ArcMaps>(g_)) {}

Node ViewGraph::addNode(const Descriptor& descriptor, int laplacian,
                        const features::Bearing& bearing, FrameIndex frame, std::int64_t t_ns) {
  const Node n = g_.addNode();
  ++nodes_;
  nodeMaps_->descriptor[n] = descriptor;
  nodeMaps_->laplacian[n] = static_cast<std::int8_t>(laplacian);
  nodeMaps_->directionSum[n] = features::directionOf(bearing);
  nodeMaps_->bearing[n] = bearing;
  nodeMaps_->firstFrame[n] = frame;
  nodeMaps_->lastFrame[n] = frame;
  nodeMaps_->lastSeen_ns[n] = t_ns;
  nodeMaps_->observations[n] = 1;
  nodeMaps_->mergedInto[n] = -1;
  nodeMaps_->active[n] = 1;
  return n;
}

void ViewGraph::observe(Node n, const features::Bearing& bearing, FrameIndex frame,
                        std::int64_t t_ns) {
  nodeMaps_->directionSum[n] += features::directionOf(bearing);
  nodeMaps_->bearing[n] = features::bearingOf(nodeMaps_->directionSum[n]);
  nodeMaps_->lastFrame[n] = std::max(nodeMaps_->lastFrame[n], frame);
  nodeMaps_->lastSeen_ns[n] = std::max(nodeMaps_->lastSeen_ns[n], t_ns);
  ++nodeMaps_->observations[n];
  // The bearing moved: the heuristic bound must hold for n's arcs again
  // (each arc has its reverse, of the same length, among the out-arcs).
  for (Digraph::OutArcIt a(g_, n); a != lemon::INVALID; ++a) tightenHeuristicScale(a);
}

void ViewGraph::reanchor(Node n, const features::Bearing& bearing, FrameIndex frame,
                         std::int64_t t_ns) {
  nodeMaps_->directionSum[n] = cv::Vec3d(0, 0, 0);
  observe(n, bearing, frame, t_ns);
}

std::optional<Arc> ViewGraph::findArc(Node from, Node to) const {
  for (Digraph::OutArcIt a(g_, from); a != lemon::INVALID; ++a) {
    if (g_.target(a) == to) return Arc(a);
  }
  return std::nullopt;
}

void ViewGraph::logArcChanges(bool on) {
  logging_ = on;
  if (!on) log_ = {};
}

ViewGraph::ArcChanges ViewGraph::takeArcChanges() {
  return std::exchange(log_, {});
}

void ViewGraph::logArc(Arc a) {
  if (!logging_ || log_.everything) return;
  if (log_.arcs.size() > 2 * static_cast<std::size_t>(arcs_) + 1024) {
    log_ = {{}, true};
    return;
  }
  log_.arcs.emplace_back(id(g_.source(a)), id(g_.target(a)));
}

void ViewGraph::setArc(Arc a, const Rotation2& value) {
  logArc(a);
  arcMaps_->rotation[a] = value;
  arcMaps_->length[a] =
      arcMaps_->weight[a] > 0.0f ? value.length_deg() : std::numeric_limits<double>::infinity();
  tightenHeuristicScale(a);
}

void ViewGraph::setWeight(Arc a, float w) {
  const bool was = arcMaps_->weight[a] > 0.0f;
  arcMaps_->weight[a] = w;
  if ((w > 0.0f) != was) setArc(a, arcMaps_->rotation[a]);  // its length and the log
}

void ViewGraph::deactivateIfIsolated(Node n, int& deactivated) {
  if (!active(n) || merged(n)) return;
  for (Digraph::OutArcIt a(g_, n); a != lemon::INVALID; ++a) {
    if (arcMaps_->weight[a] > 0.0f) return;
  }
  nodeMaps_->active[n] = 0;
  ++inactiveNodes_;
  ++deactivated;
}

int ViewGraph::weaken(Node n, float by) {
  int deactivated = 0;
  std::vector<Node> touched;
  for (Digraph::OutArcIt a(g_, n); a != lemon::INVALID; ++a) {
    if (!(arcMaps_->weight[a] > 0.0f)) continue;
    const Node v = g_.target(a);
    const float w = std::max(0.0f, arcMaps_->weight[a] - by);
    setWeight(a, w);
    setWeight(*findArc(v, n), w);
    if (w == 0.0f) touched.push_back(v);
  }
  for (const Node v : touched) deactivateIfIsolated(v, deactivated);
  if (!touched.empty()) deactivateIfIsolated(n, deactivated);
  return deactivated;
}

bool ViewGraph::markActive(Node n) {
  if (active(n)) return false;
  nodeMaps_->active[n] = 1;
  --inactiveNodes_;
  return true;
}

bool ViewGraph::reactivate(Node n) {
  if (merged(n) || !markActive(n)) return false;
  for (Digraph::OutArcIt a(g_, n); a != lemon::INVALID; ++a) {
    if (!active(g_.target(a))) continue;
    const float w = std::max(1.0f, arcMaps_->weight[a]);
    setWeight(a, w);
    setWeight(*findArc(g_.target(a), n), w);
  }
  return true;
}

void ViewGraph::tightenHeuristicScale(Arc a) {
  const double between =
      bearingDistance_deg(nodeMaps_->bearing[g_.source(a)], nodeMaps_->bearing[g_.target(a)]);
  if (between > 1e-9) heuristicScale_ = std::min(heuristicScale_, arcMaps_->length[a] / between);
}

bool ViewGraph::connect(Node from, Node to, const Rotation2& value) {
  return connect(from, to, value, 1);
}

bool ViewGraph::connect(Node from, Node to, const Rotation2& value, int count) {
  if (from == to || count < 1) return false;
  if (const auto existing = findArc(from, to)) {
    const Arc forward = *existing;
    const Arc backward = *findArc(to, from);
    const int n = arcMaps_->count[forward];
    const int total = n + count;
    // Observed again: both nodes are alive, and the pair gains weight.
    markActive(from);
    markActive(to);
    const float w = std::min(weightCap_, arcMaps_->weight[forward] + static_cast<float>(count));
    arcMaps_->weight[forward] = arcMaps_->weight[backward] = w;
    const Rotation2 mean{
        (arcMaps_->rotation[forward].dyaw_deg * n + value.dyaw_deg * count) / total,
        (arcMaps_->rotation[forward].dpitch_deg * n + value.dpitch_deg * count) / total};
    setArc(forward, mean);
    setArc(backward, mean.inverse());
    arcMaps_->count[forward] = arcMaps_->count[backward] = total;
    return false;
  }
  const Arc forward = g_.addArc(from, to);
  const Arc backward = g_.addArc(to, from);
  arcs_ += 2;
  markActive(from);
  markActive(to);
  arcMaps_->weight[forward] = arcMaps_->weight[backward] =
      std::min(weightCap_, static_cast<float>(count));
  setArc(forward, value);
  setArc(backward, value.inverse());
  arcMaps_->count[forward] = arcMaps_->count[backward] = count;
  return true;
}

bool ViewGraph::merge(Node keep, Node gone) {
  if (keep == gone || merged(keep) || merged(gone)) return false;
  struct Moved {
    Node to;
    Rotation2 value;
    int count;
  };
  std::vector<Moved> moved;
  std::vector<Arc> erased;
  for (Digraph::OutArcIt a(g_, gone); a != lemon::INVALID; ++a) {
    const Node k = g_.target(a);
    if (k != keep) moved.push_back({k, arcMaps_->rotation[a], arcMaps_->count[a]});
    erased.push_back(a);
    erased.push_back(*findArc(k, gone));
  }
  for (const Arc a : erased) {
    logArc(a);
    g_.erase(a);
  }
  arcs_ -= static_cast<int>(erased.size());
  for (const Moved& m : moved) connect(keep, m.to, m.value, m.count);
  nodeMaps_->directionSum[keep] += nodeMaps_->directionSum[gone];
  nodeMaps_->bearing[keep] = features::bearingOf(nodeMaps_->directionSum[keep]);
  nodeMaps_->firstFrame[keep] = std::min(nodeMaps_->firstFrame[keep], nodeMaps_->firstFrame[gone]);
  nodeMaps_->lastFrame[keep] = std::max(nodeMaps_->lastFrame[keep], nodeMaps_->lastFrame[gone]);
  nodeMaps_->lastSeen_ns[keep] =
      std::max(nodeMaps_->lastSeen_ns[keep], nodeMaps_->lastSeen_ns[gone]);
  nodeMaps_->observations[keep] += nodeMaps_->observations[gone];
  nodeMaps_->mergedInto[gone] = id(keep);
  ++mergedNodes_;
  markActive(gone);  // counted as merged now, not as inactive
  for (Digraph::OutArcIt a(g_, keep); a != lemon::INVALID; ++a) tightenHeuristicScale(a);
  return true;
}

ViewGraph::NodeState ViewGraph::state(Node n) const {
  return {nodeMaps_->descriptor[n],  nodeMaps_->laplacian[n],    nodeMaps_->directionSum[n],
          nodeMaps_->bearing[n],     nodeMaps_->firstFrame[n],   nodeMaps_->lastFrame[n],
          nodeMaps_->lastSeen_ns[n], nodeMaps_->observations[n], nodeMaps_->mergedInto[n]};
}

void ViewGraph::restore(const std::vector<NodeState>& nodes, const ArcStates& arcs) {
  if (g_.maxNodeId() != -1 || g_.maxArcId() != -1)
    throw std::logic_error("ViewGraph::restore: the graph is not new");
  const std::size_t n = nodes.size();
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
      arcs.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
      arcs.first.size() != n + 1 || arcs.first.front() != 0 || arcs.first.back() != arcs.size() ||
      arcs.value.size() != arcs.size() || arcs.count.size() != arcs.size() ||
      !std::is_sorted(arcs.first.begin(), arcs.first.end()) ||
      std::any_of(arcs.target.begin(), arcs.target.end(),
                  [&](std::int32_t t) { return t < 0 || static_cast<std::size_t>(t) >= n; })) {
    throw std::invalid_argument("ViewGraph::restore: the arc lists do not fit the nodes");
  }
  // The structure first, with no map to tell: a LEMON map made on a built
  // graph is allocated once, at its size, where one beside it grows by
  // doubling, node after node and arc after arc (10 million arcs one by one
  // spent most of a map's load in page faults on the grown vectors).  The
  // graph is new, so ids are handed out 0, 1, 2, ... in the order added.
  nodeMaps_.reset();
  arcMaps_.reset();
  g_.reserveNode(static_cast<int>(n));
  g_.reserveArc(static_cast<int>(arcs.size()));
  for (std::size_t v = 0; v < n; ++v) g_.addNode();
  // ListDigraph puts a new arc first among its source's out-arcs: each
  // node's arcs go in backwards, and come out of OutArcIt (and so ArcIt, node
  // by node) in the order given.
  for (std::size_t v = 0; v < n; ++v) {
    const Node from = nodeFromId(static_cast<int>(v));
    for (std::uint32_t e = arcs.first[v + 1]; e-- > arcs.first[v];)
      g_.addArc(from, nodeFromId(arcs.target[e]));
  }
  nodeMaps_ = std::make_unique<NodeMaps>(g_);
  arcMaps_ = std::make_unique<ArcMaps>(g_);
  nodes_ = static_cast<int>(n);
  for (std::size_t v = 0; v < n; ++v) {
    const NodeState& s = nodes[v];
    const Node x = nodeFromId(static_cast<int>(v));
    nodeMaps_->descriptor[x] = s.descriptor;
    nodeMaps_->laplacian[x] = static_cast<std::int8_t>(s.laplacian);
    nodeMaps_->directionSum[x] = s.directionSum;
    nodeMaps_->bearing[x] = s.bearing;
    nodeMaps_->firstFrame[x] = s.firstFrame;
    nodeMaps_->lastFrame[x] = s.lastFrame;
    nodeMaps_->lastSeen_ns[x] = s.lastSeen_ns;
    nodeMaps_->observations[x] = s.observations;
    nodeMaps_->mergedInto[x] = s.mergedInto;
    nodeMaps_->active[x] = 1;
    if (s.mergedInto >= 0) ++mergedNodes_;
  }
  int a = 0;
  for (std::size_t v = 0; v < n; ++v) {
    for (std::uint32_t e = arcs.first[v + 1]; e-- > arcs.first[v]; ++a) {
      const Arc arc = Digraph::arcFromId(a);
      arcMaps_->rotation[arc] = arcs.value[e];
      arcMaps_->length[arc] = arcs.value[e].length_deg();
      arcMaps_->count[arc] = arcs.count[e];
      arcMaps_->weight[arc] = std::min(weightCap_, static_cast<float>(arcs.count[e]));
    }
  }
  arcs_ = a;
  if (logging_) log_ = {{}, true};
}

int ViewGraph::representative(int id) const {
  if (!valid(id)) return id;
  // Chains stay short: a merged node is never merged again, only its keeper.
  while (nodeMaps_->mergedInto[nodeFromId(id)] >= 0) id = nodeMaps_->mergedInto[nodeFromId(id)];
  return id;
}

}  // namespace microsnap::graph
