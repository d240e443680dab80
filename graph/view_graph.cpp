#include "graph/view_graph.h"

#include <algorithm>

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
  if (from == to) return false;
  if (const auto existing = findArc(from, to)) {
    const Arc forward = *existing;
    const Arc backward = *findArc(to, from);
    const int n = count_[forward];
    const Rotation2 mean{(rotation_[forward].dyaw_deg * n + value.dyaw_deg) / (n + 1),
                         (rotation_[forward].dpitch_deg * n + value.dpitch_deg) / (n + 1)};
    setArc(forward, mean);
    setArc(backward, mean.inverse());
    count_[forward] = count_[backward] = n + 1;
    return false;
  }
  const Arc forward = g_.addArc(from, to);
  const Arc backward = g_.addArc(to, from);
  arcs_ += 2;
  setArc(forward, value);
  setArc(backward, value.inverse());
  count_[forward] = count_[backward] = 1;
  return true;
}

}  // namespace microsnap::graph
