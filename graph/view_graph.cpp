#include "graph/view_graph.h"

#include <algorithm>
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
    : descriptor_(g_),
      laplacian_(g_),
      directionSum_(g_),
      bearing_(g_),
      firstFrame_(g_),
      lastFrame_(g_),
      lastSeen_ns_(g_),
      observations_(g_),
      mergedInto_(g_),
      rotation_(g_),
      count_(g_),
      length_(g_) {}

Node ViewGraph::addNode(const Descriptor& descriptor, int laplacian,
                        const features::Bearing& bearing, FrameIndex frame, std::int64_t t_ns) {
  const Node n = g_.addNode();
  ++nodes_;
  descriptor_[n] = descriptor;
  laplacian_[n] = static_cast<std::int8_t>(laplacian);
  directionSum_[n] = features::directionOf(bearing);
  bearing_[n] = bearing;
  firstFrame_[n] = frame;
  lastFrame_[n] = frame;
  lastSeen_ns_[n] = t_ns;
  observations_[n] = 1;
  mergedInto_[n] = -1;
  return n;
}

void ViewGraph::observe(Node n, const features::Bearing& bearing, FrameIndex frame,
                        std::int64_t t_ns) {
  directionSum_[n] += features::directionOf(bearing);
  bearing_[n] = features::bearingOf(directionSum_[n]);
  lastFrame_[n] = std::max(lastFrame_[n], frame);
  lastSeen_ns_[n] = std::max(lastSeen_ns_[n], t_ns);
  ++observations_[n];
  // The bearing moved: the heuristic bound must hold for n's arcs again
  // (each arc has its reverse, of the same length, among the out-arcs).
  for (Digraph::OutArcIt a(g_, n); a != lemon::INVALID; ++a) tightenHeuristicScale(a);
}

void ViewGraph::reanchor(Node n, const features::Bearing& bearing, FrameIndex frame,
                         std::int64_t t_ns) {
  directionSum_[n] = cv::Vec3d(0, 0, 0);
  observe(n, bearing, frame, t_ns);
}

std::optional<Arc> ViewGraph::findArc(Node from, Node to) const {
  for (Digraph::OutArcIt a(g_, from); a != lemon::INVALID; ++a) {
    if (g_.target(a) == to) return Arc(a);
  }
  return std::nullopt;
}

void ViewGraph::setArc(Arc a, const Rotation2& value) {
  rotation_[a] = value;
  length_[a] = value.length_deg();
  tightenHeuristicScale(a);
}

void ViewGraph::tightenHeuristicScale(Arc a) {
  const double between = bearingDistance_deg(bearing_[g_.source(a)], bearing_[g_.target(a)]);
  if (between > 1e-9) heuristicScale_ = std::min(heuristicScale_, length_[a] / between);
}

bool ViewGraph::connect(Node from, Node to, const Rotation2& value) {
  return connect(from, to, value, 1);
}

bool ViewGraph::connect(Node from, Node to, const Rotation2& value, int count) {
  if (from == to || count < 1) return false;
  if (const auto existing = findArc(from, to)) {
    const Arc forward = *existing;
    const Arc backward = *findArc(to, from);
    const int n = count_[forward];
    const int total = n + count;
    const Rotation2 mean{(rotation_[forward].dyaw_deg * n + value.dyaw_deg * count) / total,
                         (rotation_[forward].dpitch_deg * n + value.dpitch_deg * count) / total};
    setArc(forward, mean);
    setArc(backward, mean.inverse());
    count_[forward] = count_[backward] = total;
    return false;
  }
  const Arc forward = g_.addArc(from, to);
  const Arc backward = g_.addArc(to, from);
  arcs_ += 2;
  setArc(forward, value);
  setArc(backward, value.inverse());
  count_[forward] = count_[backward] = count;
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
    if (k != keep) moved.push_back({k, rotation_[a], count_[a]});
    erased.push_back(a);
    erased.push_back(*findArc(k, gone));
  }
  for (const Arc a : erased) g_.erase(a);
  arcs_ -= static_cast<int>(erased.size());
  for (const Moved& m : moved) connect(keep, m.to, m.value, m.count);
  directionSum_[keep] += directionSum_[gone];
  bearing_[keep] = features::bearingOf(directionSum_[keep]);
  firstFrame_[keep] = std::min(firstFrame_[keep], firstFrame_[gone]);
  lastFrame_[keep] = std::max(lastFrame_[keep], lastFrame_[gone]);
  lastSeen_ns_[keep] = std::max(lastSeen_ns_[keep], lastSeen_ns_[gone]);
  observations_[keep] += observations_[gone];
  mergedInto_[gone] = id(keep);
  ++mergedNodes_;
  for (Digraph::OutArcIt a(g_, keep); a != lemon::INVALID; ++a) tightenHeuristicScale(a);
  return true;
}

ViewGraph::NodeState ViewGraph::state(Node n) const {
  return {descriptor_[n], laplacian_[n],   directionSum_[n], bearing_[n],   firstFrame_[n],
          lastFrame_[n],  lastSeen_ns_[n], observations_[n], mergedInto_[n]};
}

Node ViewGraph::restoreNode(const NodeState& s) {
  const Node n = g_.addNode();
  ++nodes_;
  descriptor_[n] = s.descriptor;
  laplacian_[n] = static_cast<std::int8_t>(s.laplacian);
  directionSum_[n] = s.directionSum;
  bearing_[n] = s.bearing;
  firstFrame_[n] = s.firstFrame;
  lastFrame_[n] = s.lastFrame;
  lastSeen_ns_[n] = s.lastSeen_ns;
  observations_[n] = s.observations;
  mergedInto_[n] = s.mergedInto;
  if (s.mergedInto >= 0) ++mergedNodes_;
  return n;
}

Arc ViewGraph::restoreArc(Node from, Node to, const Rotation2& value, int count) {
  const Arc a = g_.addArc(from, to);
  ++arcs_;
  rotation_[a] = value;
  length_[a] = value.length_deg();
  count_[a] = count;
  return a;
}

int ViewGraph::representative(int id) const {
  if (!valid(id)) return id;
  // Chains stay short: a merged node is never merged again, only its keeper.
  while (mergedInto_[nodeFromId(id)] >= 0) id = mergedInto_[nodeFromId(id)];
  return id;
}

}  // namespace microsnap::graph
