#include "graph/microsnapshot.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "graph/descriptor_match.h"
#include "graph/orientation_tracker.h"

namespace microsnap::graph {

namespace {

constexpr int kCell_px = 32;

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

// The smallest rotation taking the unit vector `from` onto `to` (Rodrigues:
// I + sin(a) K + (1 - cos(a)) K^2 about their common normal).
cv::Matx33d smallestRotation(const cv::Vec3d& from, const cv::Vec3d& to) {
  const cv::Vec3d axis = from.cross(to);
  const double s = cv::norm(axis);
  cv::Matx33d r = cv::Matx33d::eye();
  if (s > 1e-12) {
    const double angle = std::atan2(s, from.dot(to));
    const cv::Vec3d u = axis / s;
    const cv::Matx33d k(0, -u[2], u[1], u[2], 0, -u[0], -u[1], u[0], 0);
    r += std::sin(angle) * k + (1.0 - std::cos(angle)) * (k * k);
  }
  return r;
}

// The angle of the rotation taking `a` onto `b`, degrees.
double angleBetween_deg(const cv::Matx33d& a, const cv::Matx33d& b) {
  const double c = 0.5 * (cv::trace(a.t() * b) - 1.0);
  return features::radToDeg(std::acos(std::clamp(c, -1.0, 1.0)));
}

// The rotation R minimising the sum of |R from_i - to_i|^2 (Kabsch).
cv::Matx33d kabsch(const std::vector<cv::Vec3d>& from, const std::vector<cv::Vec3d>& to) {
  cv::Matx33d h = cv::Matx33d::zeros();
  for (std::size_t i = 0; i < from.size(); ++i) h += to[i] * from[i].t();
  cv::Mat w, u, vt;
  cv::SVD::compute(cv::Mat(h), w, u, vt);
  const cv::Matx33d uu(u), vv(vt);
  const double d = cv::determinant(uu * vv) < 0 ? -1.0 : 1.0;
  return uu * cv::Matx33d(1, 0, 0, 0, 1, 0, 0, 0, d) * vv;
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
      index_(graph_, 5.0),
      rng_(params.seed) {
  graph_.setWeightCap(static_cast<float>(params.weightCap));
}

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
  graph_.setWeightCap(static_cast<float>(params.weightCap));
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
  return contextAgrees(
      f, candidate,
      smallestRotation(features::directionOf(graph_.bearing(candidate)), features::directionOf(b)));
}

bool MicrosnapshotStage::contextAgrees(const Frame& f, Node candidate,
                                       const cv::Matx33d& correction) const {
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

MatchRule MicrosnapshotStage::matchRule() const {
  return {static_cast<float>(params_.matchDistance * params_.matchDistance),
          params_.matchRatio * params_.matchRatio, params_.samePlace_deg};
}

MicrosnapshotStage::GraphMatch MicrosnapshotStage::matchGraph(
    const Frame& f, const Detection& d, const features::Bearing& b, const LocalCandidates& local,
    std::span<const MatchIndex::Open> open, const std::vector<char>& claimed, FrameReport& report,
    bool wide) const {
  // The closest few candidates by descriptor, closest first: the local ones,
  // through their lower bounds where the rule allows one (descriptor_match.h).
  const MatchRule rule = matchRule();
  const float bound = rule.irrelevantFrom();
  const bool bounded = std::isfinite(bound);
  ClosestCandidates top;
  if (bounded) {
    considerOpen(graph_, d.descriptor, open, claimed, bound, top);
  } else {
    for (const int id : local.ids)
      considerPlain(graph_, d.descriptor, d.laplacian, id, claimed, top);
  }
  // The wide pass: a slice of the whole graph, for closures far from the estimate.
  if (wide && framesProcessed_ % params_.wideEvery == 0 && graph_.nodeCount() > 0 &&
      params_.wideSlice > 0) {
    const int n = graph_.nodeCount();
    const int slice = std::min(params_.wideSlice, n);
    const features::Bearing axis = features::bearingOf(f.cameraToWorld * cv::Vec3d(0, 0, 1));
    if (local.nearAxis.size() < static_cast<std::size_t>(n)) {
      local.nearAxis.resize(static_cast<std::size_t>(n), -1);
    }
    for (int k = 0; k < slice; ++k) {
      const int id = (wideCursor_ + k) % n;
      // Bearings stay as they are while a frame is matched: each is measured once.
      signed char& near = local.nearAxis[static_cast<std::size_t>(id)];
      if (near < 0) {
        near = bearingWithin_deg(graph_.bearing(graph_.nodeFromId(id)), axis, localRadius_deg_) ? 1
                                                                                                : 0;
      }
      if (near != 0) continue;  // already among the local candidates
      if (params_.places && placeOf(id) != currentPlace_) continue;
      if (bounded) {
        // After every local candidate in the plain scan's order.
        const std::int64_t key = (std::int64_t{1} << 62) + k;
        considerBounded(graph_, d.descriptor, d.laplacian, id, key, claimed, bound, top);
      } else {
        considerPlain(graph_, d.descriptor, d.laplacian, id, claimed, top);
      }
    }
  }
  const MatchVerdict verdict = decide(graph_, top, rule);
  if (verdict.node < 0) return {};
  const int bestId = verdict.node;
  const std::vector<int>& samePlace = verdict.samePlace;

  const Node n = graph_.nodeFromId(bestId);
  // Seen a moment ago and only its track broke: it must be where it was (up to
  // the drift since); no loop to close, so no guard.  Otherwise a loop closure:
  // the gyro's estimate may have drifted further, and the guard must agree.
  const bool recent = graph_.lastFrame(n) >= previous_.index - params_.persistenceFrames;
  const double since_s = secondsBetween(graph_.lastSeen_ns(n), f.t_ns);
  const double drift = params_.refindRadius_deg + params_.gyroDrift_deg_s * std::max(0.0, since_s);
  const double moved = bearingDistance_deg(b, graph_.bearing(n));
  if (moved > drift + (recent ? 0.0 : params_.closureSlack_deg)) {
    ++report.closuresImplausible;
    return {};
  }
  if (recent) return {bestId, false, false, samePlace};
  // Beyond the drift the correction is large, and one feature's smallest
  // rotation onto its node is not the estimate's error (it leaves the roll
  // about the feature open): the joint test fits the correction first and
  // checks each node's context with it.
  if (moved > drift) return {bestId, true, true, {}};
  if (!contextAgrees(f, b, n)) {
    ++report.closuresRejected;
    return {};
  }
  return {bestId, true, false, samePlace};
}

// The joint test of the closures that would move the estimate further than the
// drift allows.  One feature and its neighbours can agree by chance (a scene
// repeats itself, a copied poster), and nothing bounds such a closure but the
// slack.  So each proposes the correction it implies; the one most of them
// share (within guardJointTol_deg), refitted on them all, needs guardJointMin
// supporters, and the same correction must have been found so in each of
// guardConfirmFrames consecutive frames.  A supporter of a correction not yet
// found in enough frames waits: its feature gets no node this frame and is
// tested again in the next.  Those that support nothing are refused.
std::vector<MicrosnapshotStage::Verdict> MicrosnapshotStage::confirmFarClosures(
    const std::vector<FarClosure>& far, FrameIndex frame) {
  std::vector<Verdict> verdict(far.size(), Verdict::Refused);
  if (far.empty()) return verdict;
  std::vector<cv::Vec3d> from, to;
  for (const FarClosure& c : far) {
    from.push_back(features::directionOf(graph_.bearing(graph_.nodeFromId(c.node))));
    to.push_back(features::directionOf(c.bearing));
  }
  const double tol = params_.guardJointTol_deg;
  auto supporters = [&](const cv::Matx33d& r) {
    std::vector<int> in;
    for (std::size_t j = 0; j < far.size(); ++j) {
      const cv::Vec3d moved = r * from[j];
      const double angle = std::atan2(cv::norm(moved.cross(to[j])), moved.dot(to[j]));
      if (features::radToDeg(angle) <= tol) in.push_back(static_cast<int>(j));
    }
    return in;
  };
  // Hypotheses from pairs of closures (two directions fix a rotation; one
  // leaves its roll about itself open), at most about 2000 of them: each with
  // its next few in order.
  std::vector<int> best;
  const std::size_t n = far.size();
  const std::size_t reach = std::max<std::size_t>(1, 2000 / n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < std::min(n, i + 1 + reach); ++j) {
      std::vector<int> in = supporters(kabsch({from[i], from[j]}, {to[i], to[j]}));
      if (in.size() > best.size()) best = std::move(in);
    }
  }
  cv::Matx33d correction = smallestRotation(from[0], to[0]);
  if (best.empty()) best = supporters(correction);
  if (best.size() == 1) correction = smallestRotation(from[best[0]], to[best[0]]);
  if (best.size() >= 2) {
    std::vector<cv::Vec3d> f, t;
    for (const int j : best) {
      f.push_back(from[j]);
      t.push_back(to[j]);
    }
    correction = kabsch(f, t);
    best = supporters(correction);
  }
  // Each supporter's graph neighbours, turned by the joint correction, must be
  // found again (the guard of thesis section 4.2 as for closures within the drift).
  std::erase_if(best, [&](int j) {
    return !contextAgrees(current_, graph_.nodeFromId(far[static_cast<std::size_t>(j)].node),
                          correction);
  });
  if (static_cast<int>(best.size()) < std::max(1, params_.guardJointMin)) {
    farHypothesis_ = {};
    return verdict;
  }
  const bool continues = farHypothesis_.frame >= 0 && farHypothesis_.frame == previous_.index &&
                         angleBetween_deg(farHypothesis_.correction, correction) <= tol;
  farHypothesis_ = {correction, frame, continues ? farHypothesis_.frames + 1 : 1};
  const Verdict v =
      farHypothesis_.frames >= params_.guardConfirmFrames ? Verdict::Confirmed : Verdict::Pending;
  for (const int j : best) verdict[static_cast<std::size_t>(j)] = v;
  return verdict;
}

bool MicrosnapshotStage::bridgeable(std::int64_t t_ns) const {
  return lastSeen_.index >= 0 && secondsBetween(lastSeen_.t_ns, t_ns) <= params_.gapBridge_s;
}

void MicrosnapshotStage::weigh(const Frame& f, const std::vector<int>& local,
                               const std::vector<char>& claimed, FrameReport& report) {
  // The place is being seen: enough of its nodes were continued or re-found.
  // Their detections also say how far the estimate's projection is off.
  int tracked = 0;
  cv::Point2d shift(0, 0);
  const cv::Matx33d toImage = f.cameraToWorld.t();
  for (const Observation& o : f.observations) {
    if (o.kind == Association::New) continue;
    const auto px =
        camera_.project(toImage * features::directionOf(graph_.bearing(graph_.nodeFromId(o.node))));
    if (!px) continue;
    const cv::Point2f& at = f.detections[static_cast<std::size_t>(o.keypoint)].pt;
    shift += cv::Point2d(at.x - px->x, at.y - px->y);
    ++tracked;
  }
  if (tracked < params_.weighMinTracked) return;
  shift *= 1.0 / tracked;
  if (lastMiss_ns_.size() < static_cast<std::size_t>(graph_.nodeCount())) {
    lastMiss_ns_.resize(static_cast<std::size_t>(graph_.nodeCount()),
                        std::numeric_limits<std::int64_t>::min());
  }
  const float maxD2 = static_cast<float>(params_.matchDistance * params_.matchDistance);
  const double margin = 2.0 * params_.persistenceGate_px;
  const auto interval_ns = static_cast<std::int64_t>(params_.missInterval_s * 1e9);
  for (const int id : local) {
    const Node n = graph_.nodeFromId(id);
    if (claimed[static_cast<std::size_t>(id)] || graph_.merged(n)) continue;
    const auto px = camera_.project(toImage * features::directionOf(graph_.bearing(n)));
    if (!px) continue;
    const cv::Point2d p = *px + shift;
    if (p.x < margin || p.y < margin || p.x > camera_.width - 1 - margin ||
        p.y > camera_.height - 1 - margin) {
      continue;
    }
    bool seen = false;
    forDetectionsNear(f, cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y)),
                      params_.missRadius_px, [&](int i) {
                        const Detection& d = f.detections[static_cast<std::size_t>(i)];
                        seen =
                            seen || (d.laplacian == graph_.laplacian(n) &&
                                     distanceSquared(d.descriptor, graph_.descriptor(n)) < maxD2);
                      });
    if (seen) {
      if (graph_.reactivate(n)) ++report.reactivated;
      continue;
    }
    std::int64_t& last = lastMiss_ns_[static_cast<std::size_t>(id)];
    if (!graph_.active(n) ||
        (last != std::numeric_limits<std::int64_t>::min() && f.t_ns - last < interval_ns)) {
      continue;
    }
    last = f.t_ns;
    ++report.missed;
    report.deactivated += graph_.weaken(n, 1.0f);
  }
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
  // A node merged since it was seen stands for the node it was merged into.
  std::vector<Observation> gone;
  for (Observation o : before) {
    o.node = graph_.representative(o.node);
    if (!visibleNow[o.node]) gone.push_back(o);
  }
  if (gone.empty()) return;
  const int k = std::min<int>(params_.connections, static_cast<int>(gone.size()));
  for (const Observation& now : f.observations) {
    // k of the departed features, chosen at random (a partial Fisher-Yates shuffle).
    for (int j = 0; j < k; ++j) {
      std::uniform_int_distribution<int> pick(j, static_cast<int>(gone.size()) - 1);
      std::swap(gone[j], gone[pick(rng_)]);
      const Observation& departed = gone[j];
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
  // The cells near the view, and their nodes in query()'s order.
  std::vector<int> cells;
  index_.cellsNear(axis, localRadius_deg_, cells);
  std::vector<int> local;
  for (const int c : cells) {
    const std::vector<int>& ids = index_.bearings().cell(c);
    local.insert(local.end(), ids.begin(), ids.end());
  }
  std::erase_if(local, [&](int id) {
    return !bearingWithin_deg(graph_.bearing(graph_.nodeFromId(id)), axis, localRadius_deg_);
  });
  if (params_.places) {
    // The other places' nodes near the view are looked at only in the
    // whole-graph check; the frame is matched within its place.
    if (livePlaces_ > 1 && framesProcessed_ % params_.placeCheckEvery == 0) {
      checkOtherPlaces(current_, persistent, local, cells, axis);
    }
    std::erase_if(local, [&](int id) { return placeOf(id) != currentPlace_; });
  }
  {
    const double inscribed_deg = features::radToDeg(std::atan(0.5 * camera_.height / camera_.fy));
    for (const int id : local) {
      const Node n = graph_.nodeFromId(id);
      if (!graph_.merged(n) && graph_.lastFrame(n) < in.frame &&
          bearingWithin_deg(graph_.bearing(n), axis, inscribed_deg)) {
        ++report.inView;
      }
    }
  }
  const LocalCandidates candidates{local, {cells, axis, localRadius_deg_, graph_.nodeCount()}, {}};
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
  auto refound = [&](int i, int node, bool closure, const features::Bearing& b) {
    associate(i, node, Association::Refound, b);
    current_.observations.back().loopClosure = closure;
    ++report.refound;
    if (closure) ++report.closuresAccepted;
  };
  // A point has one node per frame: a second detection of it (SURF finds
  // some blobs at two scales) would otherwise become its duplicate.
  const float maxD2 = static_cast<float>(params_.matchDistance * params_.matchDistance);
  auto observedHere = [&](const Detection& d, const features::Bearing& b) {
    return std::any_of(current_.observations.begin(), current_.observations.end(),
                       [&](const Observation& o) {
                         const Node n = graph_.nodeFromId(o.node);
                         return graph_.laplacian(n) == d.laplacian &&
                                bearingDistance_deg(o.bearing, b) <= params_.samePlace_deg &&
                                distanceSquared(d.descriptor, graph_.descriptor(n)) < maxD2;
                       });
  };
  auto addNew = [&](int i, const features::Bearing& b) {
    const Detection& d = current_.detections[i];
    if (observedHere(d, b)) {
      ++report.duplicatesSkipped;
      return;
    }
    const Node n = graph_.addNode(d.descriptor, d.laplacian, b, in.frame, in.t_ns);
    placeOf_.resize(static_cast<std::size_t>(graph_.id(n)), 0);
    placeOf_.push_back(currentPlace_);
    claimed.push_back(0);
    index_.place(graph_.id(n), b);
    associate(i, graph_.id(n), Association::New, b);
    ++report.added;
  };
  // The local candidates each unmatched feature's lower bounds leave open,
  // read from the index once for all of them (graph/match_index.h).
  std::vector<std::vector<MatchIndex::Open>> open(unmatched.size());
  if (const float bound = matchRule().irrelevantFrom(); std::isfinite(bound)) {
    std::vector<MatchIndex::Query> queries;
    for (const int i : unmatched) {
      queries.push_back({&current_.detections[i].descriptor, current_.detections[i].laplacian});
    }
    index_.openCandidates(candidates.near, queries, bound, open);
    // The index holds every place's nodes; the frame is matched within its own.
    if (params_.places) {
      for (std::vector<MatchIndex::Open>& o : open) {
        std::erase_if(o, [&](const MatchIndex::Open& c) { return placeOf(c.id) != currentPlace_; });
      }
    }
  }
  std::vector<FarClosure> far;
  for (std::size_t k = 0; k < unmatched.size(); ++k) {
    const int i = unmatched[k];
    const features::Bearing b = bearingOf(current_, current_.detections[i].pt);
    const GraphMatch m =
        matchGraph(current_, current_.detections[i], b, candidates, open[k], claimed, report);
    if (m.beyondDrift) {
      far.push_back({i, m.node, b});
    } else if (m.node >= 0) {
      refound(i, m.node, m.closure, b);
      for (const int other : m.samePlace) {
        claimed[other] = 1;  // no other feature of this frame may take it
        report.merges.emplace_back(other, m.node);
      }
    } else {
      addNew(i, b);
    }
  }
  const std::vector<Verdict> verdict = confirmFarClosures(far, in.frame);
  std::vector<std::size_t> reanchored;  // ascending indices into current_.observations
  for (std::size_t k = 0; k < far.size(); ++k) {
    const FarClosure& c = far[k];
    if (verdict[k] == Verdict::Confirmed && !claimed[c.node]) {
      // The estimate had drifted from the frame the node was seen in: its
      // bearing follows the estimate's frame from now on.
      reanchored.push_back(current_.observations.size());
      refound(c.detection, c.node, true, c.bearing);
    } else if (verdict[k] == Verdict::Pending) {
      ++report.closuresPending;
    } else {
      ++report.closuresRejected;
      ++report.closuresUnconfirmed;
      addNew(c.detection, c.bearing);
    }
  }
  for (std::size_t k = 0; k < current_.observations.size(); ++k) {
    const Observation& o = current_.observations[k];
    if (o.kind == Association::New) continue;
    const Node n = graph_.nodeFromId(o.node);
    // A node tracked on while its neighbours' misses left it inactive is alive.
    if (graph_.reactivate(n)) ++report.reactivated;
    if (std::binary_search(reanchored.begin(), reanchored.end(), k)) {
      graph_.reanchor(n, o.bearing, in.frame, in.t_ns);
    } else {
      graph_.observe(n, o.bearing, in.frame, in.t_ns);
    }
    index_.place(o.node, graph_.bearing(n));
  }
  for (const auto& [gone, keep] : report.merges) {
    graph_.merge(graph_.nodeFromId(keep), graph_.nodeFromId(gone));
    index_.remove(gone);
    index_.place(keep, graph_.bearing(graph_.nodeFromId(keep)));
  }
  if (framesProcessed_ % params_.wideEvery == 0 && graph_.nodeCount() > 0) {
    wideCursor_ = (wideCursor_ + params_.wideSlice) % graph_.nodeCount();
  }
  report.matching_ms = elapsed_ms(t1);
  // A view that kept none of the map (every observation new): where the
  // camera may have left the place it was in (see checkOtherPlaces).
  if (!current_.observations.empty() && report.continued + report.refound == 0) {
    viewBroke_ = in.frame;
  }

  if (params_.weighting) weigh(current_, local, claimed, report);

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

void MicrosnapshotStage::resetTracks() {
  previous_ = Frame{};
  current_ = Frame{};
  lastSeen_ = Seen{};
  framesWithoutNodes_ = 0;
  farHypothesis_ = Hypothesis{};
}

void MicrosnapshotStage::reindex() {
  for (int id = 0; id < graph_.nodeCount(); ++id) {
    const Node n = graph_.nodeFromId(id);
    if (!graph_.merged(n)) index_.place(id, graph_.bearing(n));
  }
  wideCursor_ = 0;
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
      s.push_back(
          {graph_.nodeFromId(graph_.representative(o.node)), offsetOf(previous_, o.bearing)});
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

int MicrosnapshotStage::placeRepresentative(int place) const {
  if (place < 0 || static_cast<std::size_t>(place) >= placeParent_.size()) {
    throw std::invalid_argument("MicrosnapshotStage: no place " + std::to_string(place));
  }
  while (placeParent_[static_cast<std::size_t>(place)] != place) {
    place = placeParent_[static_cast<std::size_t>(place)];
  }
  return place;
}

void MicrosnapshotStage::relabelSince(FrameIndex since, int place) {
  placeOf_.resize(static_cast<std::size_t>(graph_.nodeCount()), 0);
  for (int id = 0; id < graph_.nodeCount(); ++id) {
    int& p = placeOf_[static_cast<std::size_t>(id)];
    if (p == currentPlace_ && graph_.firstFrame(graph_.nodeFromId(id)) >= since) p = place;
  }
}

int MicrosnapshotStage::beginPlace(FrameIndex since) {
  const int p = static_cast<int>(placeParent_.size());
  placeParent_.push_back(p);
  ++livePlaces_;
  relabelSince(since, p);
  currentPlace_ = p;
  placeConfirmed_ = since;
  ++placeChanges_;
  return p;
}

void MicrosnapshotStage::enterPlace(int place, FrameIndex since) {
  place = placeRepresentative(place);
  if (place == currentPlace_) return;
  relabelSince(since, place);
  currentPlace_ = place;
  placeConfirmed_ = since;
  ++placeChanges_;
}

// Thesis 6.4: a camera back in a room it knows, without the change being
// noticed, matches only the new room's sub-graph, so the loop would never
// close; the sub-graphs are compared at intervals instead.  The frame's
// persistent features are matched against the other places' nodes near the
// view, as any closure is (within the drift, the context guard agreeing).
// When placeMergeMin of them re-find one place, and more than the previous
// frame re-found of the current place's nodes from before its last
// confirmation (the last check at which the view re-found the current
// place), the camera is in that place: the nodes the current place made
// since that confirmation, or since the view last broke (a frame that kept
// none of the map) if that is later, are its, and a place left without
// nodes (begun as new when it was not) is merged into it.
void MicrosnapshotStage::checkOtherPlaces(const Frame& f, const std::vector<int>& persistent,
                                          const std::vector<int>& near,
                                          const std::vector<int>& cells,
                                          const features::Bearing& axis) {
  int own = 0, ownBefore = 0;
  for (const Observation& o : previous_.observations) {
    if (placeOf(o.node) != currentPlace_) continue;
    ++own;
    if (graph_.firstFrame(graph_.nodeFromId(o.node)) < placeConfirmed_) ++ownBefore;
  }
  std::vector<int> others;
  for (const int id : near) {
    if (placeOf(id) != currentPlace_) others.push_back(id);
  }
  std::vector<int> found(placeParent_.size(), 0);
  std::vector<char> claimed(static_cast<std::size_t>(graph_.nodeCount()), 0);
  FrameReport scratch;
  const LocalCandidates candidates{others, {cells, axis, localRadius_deg_, graph_.nodeCount()}, {}};
  std::vector<std::vector<MatchIndex::Open>> open(persistent.size());
  if (const float bound = matchRule().irrelevantFrom(); std::isfinite(bound) && !others.empty()) {
    std::vector<MatchIndex::Query> queries;
    for (const int i : persistent) {
      queries.push_back({&f.detections[static_cast<std::size_t>(i)].descriptor,
                         f.detections[static_cast<std::size_t>(i)].laplacian});
    }
    index_.openCandidates(candidates.near, queries, bound, open);
    for (std::vector<MatchIndex::Open>& o : open) {
      std::erase_if(o, [&](const MatchIndex::Open& c) { return placeOf(c.id) == currentPlace_; });
    }
  }
  for (std::size_t k = 0; k < persistent.size(); ++k) {
    if (others.empty()) break;
    const Detection& d = f.detections[static_cast<std::size_t>(persistent[k])];
    const GraphMatch m =
        matchGraph(f, d, bearingOf(f, d.pt), candidates, open[k], claimed, scratch, false);
    if (m.node < 0 || m.beyondDrift) continue;
    claimed[static_cast<std::size_t>(m.node)] = 1;
    ++found[static_cast<std::size_t>(placeOf(m.node))];
  }
  const auto best = std::max_element(found.begin(), found.end());
  if (*best < params_.placeMergeMin || *best <= ownBefore) {
    if (own >= params_.placeMergeMin) placeConfirmed_ = f.index;
    return;
  }
  const int to = static_cast<int>(best - found.begin());
  const int from = currentPlace_;
  relabelSince(std::max(placeConfirmed_, viewBroke_), to);
  currentPlace_ = to;
  placeConfirmed_ = f.index;
  ++placeChanges_;
  if (std::find(placeOf_.begin(), placeOf_.end(), from) == placeOf_.end() && from != 0) {
    placeParent_[static_cast<std::size_t>(from)] = to;
    --livePlaces_;
  }
}

Node MicrosnapshotStage::nearestNode(const features::Bearing& b) const {
  Node best = lemon::INVALID;
  double bestD = std::numeric_limits<double>::infinity();
  for (int id = 0; id < graph_.nodeCount(); ++id) {
    const Node n = graph_.nodeFromId(id);
    // A benchmark's prior nodes (never seen in a frame, no arcs) are no target.
    if (graph_.merged(n) || !graph_.active(n) || graph_.firstFrame(n) < 0) continue;
    const double d = bearingDistance_deg(graph_.bearing(n), b);
    if (d < bestD) {
      bestD = d;
      best = n;
    }
  }
  return best;
}

}  // namespace microsnap::graph
