#include "graph/microsnapshot.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "graph/orientation_tracker.h"

namespace microsnap::graph {

namespace {

constexpr int kCell_px = 32;

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

}  // namespace

MicrosnapshotStage::MicrosnapshotStage(const features::PinholeCamera& camera,
                                       const MicrosnapshotParams& params)
    : camera_(camera),
      params_(params),
      // The image's half diagonal as an angle, plus the margin.
      localRadius_deg_(features::radToDeg(std::atan(
                           0.5 * std::hypot(camera.width / camera.fx, camera.height / camera.fy))) +
                       params.localMargin_deg),
      index_(5.0),
      rng_(params.seed) {}

features::Bearing MicrosnapshotStage::bearingOf(const Frame& f, const cv::Point2f& p) const {
  return features::bearingOf(f.cameraToWorld * camera_.ray(cv::Point2d(p.x, p.y)));
}

Rotation2 MicrosnapshotStage::offsetOf(const Frame& f, const features::Bearing& b) const {
  const features::Bearing axis = features::bearingOf(f.cameraToWorld * cv::Vec3d(0, 0, 1));
  return rotationBetween(axis, b);
}

template <typename Visit>
void MicrosnapshotStage::forDetectionsNear(const Frame& f, const cv::Point2f& p, double radius,
                                           Visit visit) const {
  const int c0 = std::max(0, static_cast<int>((p.x - radius) / kCell_px));
  const int c1 = std::min(f.gridCols - 1, static_cast<int>((p.x + radius) / kCell_px));
  const int r0 = std::max(0, static_cast<int>((p.y - radius) / kCell_px));
  const int r1 = std::min(f.gridRows - 1, static_cast<int>((p.y + radius) / kCell_px));
  const double r2 = radius * radius;
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) {
      for (const int i : f.grid[static_cast<std::size_t>(r) * f.gridCols + c]) {
        const cv::Point2f d = f.detections[i].pt - p;
        if (d.x * d.x + d.y * d.y <= r2) visit(i);
      }
    }
  }
}

void MicrosnapshotStage::setParams(const MicrosnapshotParams& params) {
  const std::uint64_t seed = params_.seed;
  params_ = params;
  params_.seed = seed;
}

void MicrosnapshotStage::loadDetections(const FrameInput& in, Frame& f) const {
  const auto n = static_cast<int>(in.keypoints.size());
  if (n > 0 && (in.descriptors.rows != n || in.descriptors.cols != kDescriptorLength ||
                in.descriptors.type() != CV_32F)) {
    throw std::invalid_argument("MicrosnapshotStage: frame " + std::to_string(in.frame) +
                                " needs one CV_32F row of 64 per keypoint");
  }
  f.index = in.frame;
  f.t_ns = in.t_ns;
  f.cameraToWorld = in.cameraToWorld;
  f.gridCols = (camera_.width + kCell_px - 1) / kCell_px;
  f.gridRows = (camera_.height + kCell_px - 1) / kCell_px;
  f.grid.assign(static_cast<std::size_t>(f.gridCols) * f.gridRows, {});
  f.detections.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Detection& d = f.detections[i];
    const cv::KeyPoint& kp = in.keypoints[i];
    d.pt = kp.pt;
    d.response = kp.response;
    d.laplacian = kp.class_id >= 0 ? 1 : -1;
    std::copy_n(in.descriptors.ptr<float>(i), kDescriptorLength, d.descriptor.begin());
    const int c = std::clamp(static_cast<int>(kp.pt.x) / kCell_px, 0, f.gridCols - 1);
    const int r = std::clamp(static_cast<int>(kp.pt.y) / kCell_px, 0, f.gridRows - 1);
    f.grid[static_cast<std::size_t>(r) * f.gridCols + c].push_back(i);
  }
}

// Frame-to-frame tracking for the persistence filter: each detection of the
// previous frame is moved by the gyro's rotation (H = K R_now^T R_prev K^-1)
// and paired one-to-one, closest descriptors first, with a detection of the
// current frame near that prediction.
void MicrosnapshotStage::trackFromPrevious(Frame& f) const {
  if (previous_.index < 0) return;
  const cv::Matx33d h =
      camera_.K() * f.cameraToWorld.t() * previous_.cameraToWorld * camera_.K().inv();
  const float maxD2 = static_cast<float>(params_.persistenceDistance * params_.persistenceDistance);
  struct Pair {
    float d2;
    int now, before;
  };
  std::vector<Pair> pairs;
  for (int j = 0; j < static_cast<int>(previous_.detections.size()); ++j) {
    const Detection& old = previous_.detections[j];
    const cv::Vec3d q = h * cv::Vec3d(old.pt.x, old.pt.y, 1.0);
    if (!(q[2] > 0.0)) continue;
    const cv::Point2f predicted(static_cast<float>(q[0] / q[2]), static_cast<float>(q[1] / q[2]));
    forDetectionsNear(f, predicted, params_.persistenceGate_px, [&](int i) {
      const Detection& now = f.detections[i];
      if (now.laplacian != old.laplacian) return;
      const float d2 = distanceSquared(now.descriptor, old.descriptor);
      if (d2 < maxD2) pairs.push_back({d2, i, j});
    });
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.d2 != b.d2 ? a.d2 < b.d2 : (a.now != b.now ? a.now < b.now : a.before < b.before);
  });
  std::vector<char> usedBefore(previous_.detections.size(), 0);
  std::vector<char> pairedNow(f.detections.size(), 0);
  for (const Pair& p : pairs) {
    if (pairedNow[p.now] || usedBefore[p.before]) continue;
    pairedNow[p.now] = usedBefore[p.before] = 1;
    const Detection& old = previous_.detections[p.before];
    Detection& now = f.detections[p.now];
    now.age = std::min(old.age + 1, params_.persistenceFrames);
    now.node = old.node;  // the node it continues, if the old one had one
  }
}

std::vector<int> MicrosnapshotStage::selectPersistent(const Frame& f, FrameReport& report) const {
  std::vector<int> keep;
  for (int i = 0; i < static_cast<int>(f.detections.size()); ++i) {
    if (f.detections[i].age >= params_.persistenceFrames) keep.push_back(i);
  }
  report.persistent = static_cast<int>(keep.size());
  report.persistentKeypoints = keep;
  std::stable_sort(keep.begin(), keep.end(), [&](int a, int b) {
    return f.detections[a].response > f.detections[b].response;
  });
  if (static_cast<int>(keep.size()) > params_.maxPerFrame) keep.resize(params_.maxPerFrame);
  report.considered = static_cast<int>(keep.size());
  return keep;
}

// The guard of thesis section 4.2, made geometric: if `d` really is
// `candidate`, the candidate's graph neighbours keep their bearings relative
// to it, so those that fall inside the image must be found there again.
bool MicrosnapshotStage::contextAgrees(const Frame& f, const features::Bearing& b,
                                       Node candidate) const {
  // The correction the closure implies: the smallest rotation taking the node's
  // direction onto the feature's (the gyro's drift since), applied to every
  // neighbour as a rigid rotation.
  const cv::Vec3d to = features::directionOf(b);
  const cv::Vec3d from = features::directionOf(graph_.bearing(candidate));
  const cv::Vec3d axis = from.cross(to);
  const double angle = std::atan2(cv::norm(axis), from.dot(to));
  cv::Matx33d correction = cv::Matx33d::eye();
  if (cv::norm(axis) > 1e-12) {  // Rodrigues: I + sin(a) K + (1 - cos(a)) K^2
    const cv::Vec3d u = axis / cv::norm(axis);
    const cv::Matx33d k(0, -u[2], u[1], u[2], 0, -u[0], -u[1], u[0], 0);
    correction += std::sin(angle) * k + (1.0 - std::cos(angle)) * (k * k);
  }
  const cv::Matx33d toImage = f.cameraToWorld.t() * correction;
  const Digraph& g = graph_.digraph();
  const float maxD2 = static_cast<float>(params_.matchDistance * params_.matchDistance);
  const double margin = 4.0;
  int expected = 0, seen = 0;
  for (Digraph::OutArcIt a(g, candidate); a != lemon::INVALID; ++a) {
    const Node k = g.target(a);
    const auto px = camera_.project(toImage * features::directionOf(graph_.bearing(k)));
    if (!px || px->x < margin || px->y < margin || px->x > camera_.width - 1 - margin ||
        px->y > camera_.height - 1 - margin) {
      continue;
    }
    ++expected;
    bool found = false;
    forDetectionsNear(f, cv::Point2f(static_cast<float>(px->x), static_cast<float>(px->y)),
                      params_.guardRadius_px, [&](int i) {
                        const Detection& other = f.detections[i];
                        found = found ||
                                (other.laplacian == graph_.laplacian(k) &&
                                 distanceSquared(other.descriptor, graph_.descriptor(k)) < maxD2);
                      });
    seen += found ? 1 : 0;
  }
  return expected >= params_.guardMinExpected &&
         static_cast<double>(seen) > params_.guardThreshold * expected;
}

// A track may slide along a ridge a few pixels per frame; anchored to its
// node's bearing it cannot wander off to another place.
bool MicrosnapshotStage::staysWithItsNode(const features::Bearing& b, int node,
                                          std::int64_t t_ns) const {
  const Node n = graph_.nodeFromId(node);
  const double since_s = secondsBetween(graph_.lastSeen_ns(n), t_ns);
  return bearingDistance_deg(b, graph_.bearing(n)) <=
         params_.refindRadius_deg + params_.gyroDrift_deg_s * std::max(0.0, since_s);
}

int MicrosnapshotStage::matchGraph(const Frame& f, const Detection& d, const features::Bearing& b,
                                   const std::vector<int>& local, const std::vector<char>& claimed,
                                   FrameReport& report) {
  lastMatchClosed_ = false;
  float best = std::numeric_limits<float>::infinity(), second = best;
  int bestId = -1;
  auto consider = [&](int id) {
    if (claimed[id]) return;
    const Node n = graph_.nodeFromId(id);
    if (graph_.laplacian(n) != d.laplacian) return;
    const float d2 = distanceSquared(d.descriptor, graph_.descriptor(n));
    if (d2 < best) {
      second = best;
      best = d2;
      bestId = id;
    } else if (d2 < second) {
      second = d2;
    }
  };
  for (const int id : local) consider(id);
  // The wide pass: a slice of the whole graph, for closures far from the estimate.
  if (framesProcessed_ % params_.wideEvery == 0 && graph_.nodeCount() > 0 &&
      params_.wideSlice > 0) {
    const int n = graph_.nodeCount();
    const int slice = std::min(params_.wideSlice, n);
    const features::Bearing axis = features::bearingOf(f.cameraToWorld * cv::Vec3d(0, 0, 1));
    for (int k = 0; k < slice; ++k) {
      const int id = (wideCursor_ + k) % n;
      if (bearingDistance_deg(graph_.bearing(graph_.nodeFromId(id)), axis) <= localRadius_deg_) {
        continue;  // already among the local candidates
      }
      consider(id);
    }
  }
  const float maxD2 = static_cast<float>(params_.matchDistance * params_.matchDistance);
  if (bestId < 0 || !(best < maxD2)) return -1;
  const double ratio2 = params_.matchRatio * params_.matchRatio;
  if (std::isfinite(second) && best > ratio2 * second) return -1;  // ambiguous

  const Node n = graph_.nodeFromId(bestId);
  // Seen a moment ago and only its track broke: it must be where it was (up to
  // the drift since); no loop to close, so no guard.  Otherwise a loop closure:
  // the gyro's estimate may have drifted further, and the guard must agree.
  const bool recent = graph_.lastFrame(n) >= previous_.index - params_.persistenceFrames;
  const double since_s = secondsBetween(graph_.lastSeen_ns(n), f.t_ns);
  const double allowed = params_.refindRadius_deg +
                         params_.gyroDrift_deg_s * std::max(0.0, since_s) +
                         (recent ? 0.0 : params_.closureSlack_deg);
  if (bearingDistance_deg(b, graph_.bearing(n)) > allowed) {
    ++report.closuresImplausible;
    return -1;
  }
  if (recent) return bestId;
  if (!contextAgrees(f, b, n)) {
    ++report.closuresRejected;
    return -1;
  }
  ++report.closuresAccepted;
  lastMatchClosed_ = true;
  return bestId;
}

bool MicrosnapshotStage::bridgeable(std::int64_t t_ns) const {
  return lastSeen_.index >= 0 && secondsBetween(lastSeen_.t_ns, t_ns) <= params_.gapBridge_s;
}

void MicrosnapshotStage::connectToPrevious(const Frame& f, FrameReport& report) {
  // After a featureless stretch the last frame that saw nodes stands for the
  // previous one: its nodes are joined to this frame's by the rotation between
  // their bearings, which across the gap is the gyro's alone.  Without this
  // the map splits into islands a route cannot cross.
  const bool acrossGap = previous_.observations.empty() && bridgeable(f.t_ns);
  if (previous_.index < 0 && !acrossGap) return;
  const std::vector<Observation>& before =
      acrossGap ? lastSeen_.observations : previous_.observations;
  std::vector<char> visibleNow(static_cast<std::size_t>(graph_.nodeCount()), 0);
  for (const Observation& o : f.observations) visibleNow[o.node] = 1;
  std::vector<const Observation*> gone;
  for (const Observation& o : before) {
    if (!visibleNow[o.node]) gone.push_back(&o);
  }
  if (gone.empty()) return;
  const int k = std::min<int>(params_.connections, static_cast<int>(gone.size()));
  for (const Observation& now : f.observations) {
    // k of the departed features, chosen at random (a partial Fisher-Yates shuffle).
    for (int j = 0; j < k; ++j) {
      std::uniform_int_distribution<int> pick(j, static_cast<int>(gone.size()) - 1);
      std::swap(gone[j], gone[pick(rng_)]);
      const Observation& departed = *gone[j];
      const bool fresh =
          graph_.connect(graph_.nodeFromId(departed.node), graph_.nodeFromId(now.node),
                         rotationBetween(departed.bearing, now.bearing));
      (fresh ? report.arcsAdded : report.arcsUpdated) += 2;
      if (acrossGap) report.arcsAcrossGap += 2;
    }
  }
}

FrameReport MicrosnapshotStage::process(const FrameInput& in) {
  const auto t0 = std::chrono::steady_clock::now();
  FrameReport report;
  report.frame = in.frame;
  current_ = Frame{};
  loadDetections(in, current_);
  report.raw = static_cast<int>(current_.detections.size());
  trackFromPrevious(current_);
  const std::vector<int> persistent = selectPersistent(current_, report);
  report.persistence_ms = elapsed_ms(t0);

  const auto t1 = std::chrono::steady_clock::now();
  const features::Bearing axis = features::bearingOf(current_.cameraToWorld * cv::Vec3d(0, 0, 1));
  std::vector<int> local;
  index_.query(axis, localRadius_deg_, local);
  std::erase_if(local, [&](int id) {
    return bearingDistance_deg(graph_.bearing(graph_.nodeFromId(id)), axis) > localRadius_deg_;
  });
  std::vector<char> claimed(static_cast<std::size_t>(graph_.nodeCount()), 0);
  auto associate = [&](int i, int node, Association kind, const features::Bearing& b) {
    Detection& d = current_.detections[i];
    d.node = node;
    claimed[node] = 1;
    current_.observations.push_back({i, node, kind, b, offsetOf(current_, b)});
  };
  // Only detections associated in this frame carry a node to the next one: a
  // track that drops out of the cap for a frame must be matched again.
  std::vector<int> inherited(current_.detections.size(), -1);
  for (std::size_t i = 0; i < current_.detections.size(); ++i) {
    std::swap(inherited[i], current_.detections[i].node);
  }
  // Features that continue a node of the preceding frame claim it first.
  std::vector<int> unmatched;
  for (const int i : persistent) {
    const Detection& d = current_.detections[i];
    const features::Bearing b = bearingOf(current_, d.pt);
    if (inherited[i] >= 0 && !claimed[inherited[i]] && staysWithItsNode(b, inherited[i], in.t_ns)) {
      associate(i, inherited[i], Association::Continued, b);
      ++report.continued;
    } else {
      unmatched.push_back(i);
    }
  }
  for (const int i : unmatched) {
    Detection& d = current_.detections[i];
    const features::Bearing b = bearingOf(current_, d.pt);
    const int found = matchGraph(current_, d, b, local, claimed, report);
    if (found >= 0) {
      associate(i, found, Association::Refound, b);
      current_.observations.back().loopClosure = lastMatchClosed_;
      ++report.refound;
    } else {
      const Node n = graph_.addNode(d.descriptor, d.laplacian, b, in.frame, in.t_ns);
      claimed.push_back(0);
      index_.place(graph_.id(n), b);
      associate(i, graph_.id(n), Association::New, b);
      ++report.added;
    }
  }
  for (const Observation& o : current_.observations) {
    if (o.kind == Association::New) continue;
    const Node n = graph_.nodeFromId(o.node);
    graph_.observe(n, o.bearing, in.frame, in.t_ns);
    index_.place(o.node, graph_.bearing(n));
  }
  if (framesProcessed_ % params_.wideEvery == 0 && graph_.nodeCount() > 0) {
    wideCursor_ = (wideCursor_ + params_.wideSlice) % graph_.nodeCount();
  }
  report.matching_ms = elapsed_ms(t1);

  const auto t2 = std::chrono::steady_clock::now();
  connectToPrevious(current_, report);
  report.insertion_ms = elapsed_ms(t2);
  report.observations = current_.observations;
  if (current_.observations.empty() && !previous_.observations.empty()) {
    // A featureless stretch begins: the frame before it stands for it.
    lastSeen_.index = previous_.index;
    lastSeen_.t_ns = previous_.t_ns;
    lastSeen_.observations = std::move(previous_.observations);
  }
  previous_ = std::move(current_);
  framesWithoutNodes_ = previous_.observations.empty() ? framesWithoutNodes_ + 1 : 0;
  ++framesProcessed_;
  return report;
}

bool MicrosnapshotStage::sourcesAcrossGap() const {
  return previous_.index >= 0 && previous_.observations.empty() && bridgeable(previous_.t_ns);
}

std::vector<RouteSource> MicrosnapshotStage::routeSources() const {
  std::vector<RouteSource> s;
  if (sourcesAcrossGap()) {
    // Where the last nodes seen are now: from this view's axis (the gyro's
    // orientation) to the bearings they were seen at.
    for (const Observation& o : lastSeen_.observations) {
      s.push_back({graph_.nodeFromId(o.node), offsetOf(previous_, o.bearing)});
    }
    return s;
  }
  for (const Observation& o : previous_.observations) {
    s.push_back({graph_.nodeFromId(o.node), o.offset});
  }
  return s;
}

void MicrosnapshotStage::addPriorNodes(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> azimuth(-features::kPi, features::kPi);
  std::uniform_real_distribution<double> sinElevation(-std::sin(features::degToRad(60.0)),
                                                      std::sin(features::degToRad(60.0)));
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int i = 0; i < count; ++i) {
    Descriptor d;
    float norm = 0.0f;
    for (float& v : d) {
      v = g(rng);
      norm += v * v;
    }
    for (float& v : d) v /= std::sqrt(norm);
    const features::Bearing b{azimuth(rng), std::asin(sinElevation(rng))};
    const Node n = graph_.addNode(d, i % 2 == 0 ? 1 : -1, b, -1, -1'000'000'000'000);
    index_.place(graph_.id(n), b);
  }
}

Node MicrosnapshotStage::nearestNode(const features::Bearing& b) const {
  Node best = lemon::INVALID;
  double bestD = std::numeric_limits<double>::infinity();
  for (int id = 0; id < graph_.nodeCount(); ++id) {
    const Node n = graph_.nodeFromId(id);
    const double d = bearingDistance_deg(graph_.bearing(n), b);
    if (d < bestD) {
      bestD = d;
      best = n;
    }
  }
  return best;
}

}  // namespace microsnap::graph
