#include "app/window_session/snapshot_builder.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace microsnap::app {

namespace {

constexpr std::size_t kHistory = 300;  // frames of the plots

ui::FeatureState stateOf(graph::Association a) {
  switch (a) {
    case graph::Association::Continued:
      return ui::FeatureState::Continued;
    case graph::Association::Refound:
      return ui::FeatureState::Refound;
    case graph::Association::New:
      return ui::FeatureState::New;
  }
  return ui::FeatureState::Raw;
}

void frameOf(const PipelineFrame& f, ui::ViewSnapshot& s) {
  const graph::FrameReport& r = f.report;
  s.raw = r.raw;
  s.persistent = r.persistent;
  s.considered = r.considered;
  s.gyroGap = f.gyroGap;
  s.features.resize(f.keypoints.size());
  for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
    s.features[i] = {f.keypoints[i].pt.x, f.keypoints[i].pt.y, f.keypoints[i].size * 0.5f,
                     ui::FeatureState::Raw};
  }
  for (const int i : r.persistentKeypoints) {
    if (i >= 0 && static_cast<std::size_t>(i) < s.features.size()) {
      s.features[static_cast<std::size_t>(i)].state = ui::FeatureState::Persistent;
    }
  }
  for (const graph::Observation& o : r.observations) {
    if (o.keypoint >= 0 && static_cast<std::size_t>(o.keypoint) < s.features.size()) {
      s.features[static_cast<std::size_t>(o.keypoint)].state = stateOf(o.kind);
    }
  }
}

void graphOf(const Pipeline& p, ui::ViewSnapshot& s) {
  const graph::ViewGraph& g = p.stage().graph();
  const graph::Digraph& d = g.digraph();
  s.nodes.resize(static_cast<std::size_t>(g.nodeCount()));
  for (int id = 0; id < g.nodeCount(); ++id) {
    const graph::Node n = g.nodeFromId(id);
    ui::NodeView& v = s.nodes[static_cast<std::size_t>(id)];
    v.id = id;
    v.azimuth_deg = static_cast<float>(features::radToDeg(g.bearing(n).azimuth_rad));
    v.elevation_deg = static_cast<float>(features::radToDeg(g.bearing(n).elevation_rad));
    v.observations = g.observations(n);
    v.merged = g.merged(n);
    v.inactive = !v.merged && !g.active(n);
    v.place = p.stage().placeOf(id);
  }
  s.place = p.stage().currentPlace();
  s.places = p.stage().placeCount();
  s.liveNodes = static_cast<std::size_t>(g.liveNodeCount());
  s.arcCount = static_cast<std::size_t>(g.arcCount());
  s.arcs.reserve(s.arcCount / 2);
  for (graph::Digraph::ArcIt a(d); a != lemon::INVALID; ++a) {
    const int from = d.id(d.source(a)), to = d.id(d.target(a));
    ++s.nodes[static_cast<std::size_t>(from)].degree;
    if (from < to) s.arcs.emplace_back(from, to);
  }
}

void viewOf(const features::PinholeCamera& c, const cv::Matx33d& R, ui::ViewSnapshot& s) {
  auto bearing = [&](double x, double y) {
    const features::Bearing b = features::bearingOf(R * c.ray({x, y}));
    return std::pair<float, float>(static_cast<float>(features::radToDeg(b.azimuth_rad)),
                                   static_cast<float>(features::radToDeg(b.elevation_rad)));
  };
  const auto axis = bearing(c.cx, c.cy);
  s.viewAzimuth_deg = axis.first;
  s.viewElevation_deg = axis.second;
  constexpr int kPerEdge = 8;
  const double w = c.width - 1, h = c.height - 1;
  for (int i = 0; i < kPerEdge; ++i) s.footprint.push_back(bearing(w * i / kPerEdge, 0));
  for (int i = 0; i < kPerEdge; ++i) s.footprint.push_back(bearing(w, h * i / kPerEdge));
  for (int i = 0; i < kPerEdge; ++i) s.footprint.push_back(bearing(w - w * i / kPerEdge, h));
  for (int i = 0; i < kPerEdge; ++i) s.footprint.push_back(bearing(0, h - h * i / kPerEdge));
}

// The nodes the frame observed, each once: the route's sources.
void inViewOf(const PipelineFrame& f, ui::ViewSnapshot& s) {
  for (const graph::Observation& o : f.report.observations) s.inView.push_back(o.node);
  std::sort(s.inView.begin(), s.inView.end());
  s.inView.erase(std::unique(s.inView.begin(), s.inView.end()), s.inView.end());
}

void routeOf(const PipelineFrame& f, ui::ViewSnapshot& s) {
  s.route.targetSet = f.target >= 0;
  s.route.target = f.target;
  s.route.reachable = f.route.reachable;
  s.route.length_deg = f.route.length_deg;
  s.route.dyaw_deg = f.route.net.dyaw_deg;
  s.route.dpitch_deg = f.route.net.dpitch_deg;
  s.route.path = f.route.path;
  s.route.acrossGap = f.routeAcrossGap;
  s.route.why = f.routeWhy;
  s.route.doors = f.routeDoors;
  s.localization = localizationName(f.localization.state);
  s.localizationLine = describe(f.localization);
}

template <typename T>
void push(std::deque<T>& d, T v) {
  d.push_back(v);
  if (d.size() > kHistory) d.pop_front();
}

}  // namespace

std::vector<ui::Setting> settingsOf(const graph::MicrosnapshotParams& now) {
  const graph::MicrosnapshotParams defaults;
  std::vector<ui::Setting> out;
  for (const graph::ParamRow<graph::MicrosnapshotParams>& r : graph::stageParamTable()) {
    const graph::ParamInfo& i = r.info;
    if (!i.inSettings()) continue;
    out.push_back({std::string(i.name), std::string(i.description), graph::valuesOf(i), r.get(now),
                   r.get(defaults), i.min, i.max, i.sliderMin, i.sliderMax,
                   i.type == graph::ParamType::Integer});
  }
  return out;
}

void SnapshotBuilder::reset(std::string source) {
  source_ = std::move(source);
  closuresAccepted_ = closuresRejected_ = closuresImplausible_ = 0;
  routeLength_.clear();
  fps_.clear();
  stageMs_.clear();
  settingsError.clear();
  thumbnails_ = {};
  last_.reset();
  trueBearing_.clear();
}

std::shared_ptr<ui::ViewSnapshot> SnapshotBuilder::build(const Pipeline& p, const PipelineFrame& f,
                                                         const cv::Mat& image, double t_s,
                                                         double progress,
                                                         std::vector<std::string> lines,
                                                         const std::optional<FrameTruth>& truth) {
  auto s = std::make_shared<ui::ViewSnapshot>();
  s->sequence = ++sequence_;
  s->processed = ++processed_;
  s->source = source_;
  s->sourceLines = std::move(lines);
  s->progress = progress;
  s->frame = f.index;
  s->t_s = t_s;
  s->image = image.clone();
  frameOf(f, *s);
  graphOf(p, *s);
  viewOf(p.camera(), f.cameraToWorld, *s);
  inViewOf(f, *s);
  routeOf(f, *s);
  truthOf(p, f, truth, *s);
  closuresAccepted_ += f.report.closuresAccepted;
  closuresRejected_ += f.report.closuresRejected;
  closuresImplausible_ += f.report.closuresImplausible;
  s->closuresAccepted = closuresAccepted_;
  s->closuresRejected = closuresRejected_;
  s->closuresImplausible = closuresImplausible_;
  historyOf(f, *s);
  thumbnailsOf(f);
  s->thumbnails = thumbnails_;
  s->settings = settingsOf(p.stage().params());
  s->settingsError = settingsError;
  last_ = s;
  return s;
}

std::shared_ptr<ui::ViewSnapshot> SnapshotBuilder::rerouted(const PipelineFrame& f) {
  if (!last_) return nullptr;
  auto s = std::make_shared<ui::ViewSnapshot>(*last_);
  s->sequence = ++sequence_;
  routeOf(f, *s);
  targetTruthOf(*s);
  const float length = f.route.reachable ? static_cast<float>(f.route.length_deg)
                                         : std::numeric_limits<float>::quiet_NaN();
  if (!routeLength_.empty()) routeLength_.back() = length;
  if (!s->routeLength_deg.empty()) s->routeLength_deg.back() = length;
  last_ = s;
  return s;
}

void SnapshotBuilder::truthOf(const Pipeline& p, const PipelineFrame& f,
                              const std::optional<FrameTruth>& truth, ui::ViewSnapshot& s) {
  if (!truth) return;
  for (const graph::Observation& o : f.report.observations) {
    if (o.kind != graph::Association::New || o.node < 0 || o.keypoint < 0 ||
        static_cast<std::size_t>(o.keypoint) >= f.keypoints.size()) {
      continue;
    }
    const auto id = static_cast<std::size_t>(o.node);
    if (trueBearing_.size() <= id) trueBearing_.resize(id + 1);
    const cv::Point2d pixel(f.keypoints[static_cast<std::size_t>(o.keypoint)].pt);
    trueBearing_[id] = p.camera().bearingAt(pixel, truth->camera);
  }
  const features::Bearing axis =
      features::bearingOf(features::cameraToWorld(truth->camera) * cv::Vec3d(0, 0, 1));
  ui::ViewTruth t;
  t.viewAzimuth_deg = features::radToDeg(axis.azimuth_rad);
  t.viewElevation_deg = features::radToDeg(axis.elevation_rad);
  t.yawTurned_deg = truth->yawTurned_deg;
  s.truth = t;
  targetTruthOf(s);
}

void SnapshotBuilder::targetTruthOf(ui::ViewSnapshot& s) const {
  if (!s.truth) return;
  const int target = s.route.target;
  const bool known = target >= 0 && static_cast<std::size_t>(target) < trueBearing_.size() &&
                     trueBearing_[static_cast<std::size_t>(target)].has_value();
  s.truth->targetKnown = known;
  if (!known) return;
  const features::Bearing& b = *trueBearing_[static_cast<std::size_t>(target)];
  s.truth->targetAzimuth_deg = features::radToDeg(b.azimuth_rad);
  s.truth->targetElevation_deg = features::radToDeg(b.elevation_rad);
}

void SnapshotBuilder::historyOf(const PipelineFrame& f, ui::ViewSnapshot& s) {
  const auto now = Clock::now();
  const double dt = std::chrono::duration<double>(now - lastFrame_).count();
  lastFrame_ = now;
  push(routeLength_, f.route.reachable ? static_cast<float>(f.route.length_deg)
                                       : std::numeric_limits<float>::quiet_NaN());
  push(fps_, dt > 0 && dt < 10 ? static_cast<float>(1.0 / dt) : 0.0f);
  push(stageMs_,
       ui::StageMs{static_cast<float>(f.ms.decode_ms), static_cast<float>(f.ms.features_ms),
                   static_cast<float>(f.ms.persistence_ms), static_cast<float>(f.ms.matching_ms),
                   static_cast<float>(f.ms.insertion_ms), static_cast<float>(f.ms.route_ms)});
  s.routeLength_deg.assign(routeLength_.begin(), routeLength_.end());
  s.framesPerSecond.assign(fps_.begin(), fps_.end());
  s.stageMs.assign(stageMs_.begin(), stageMs_.end());
}

void SnapshotBuilder::thumbnailsOf(const PipelineFrame& f) {
  using T = ui::Thumbnails;
  std::shared_ptr<T::Chunk> growing;  // a private copy of the chunk being written
  std::size_t growingIndex = 0;
  for (const graph::Observation& o : f.report.observations) {
    if (o.kind != graph::Association::New || o.node < 0 || o.keypoint < 0 ||
        static_cast<std::size_t>(o.keypoint) >= f.keypoints.size() || f.image.empty()) {
      continue;
    }
    const auto c = static_cast<std::size_t>(o.node / T::kPerChunk);
    while (thumbnails_.chunks.size() <= c) {
      thumbnails_.chunks.push_back(std::make_shared<const T::Chunk>());
    }
    if (!growing || growingIndex != c) {
      if (growing) thumbnails_.chunks[growingIndex] = growing;
      growing = std::make_shared<T::Chunk>(*thumbnails_.chunks[c]);
      growingIndex = c;
    }
    // The feature's support (its U-SURF size, at least the patch's), scaled down.
    const cv::KeyPoint& k = f.keypoints[static_cast<std::size_t>(o.keypoint)];
    const int side = std::clamp(static_cast<int>(std::lround(k.size)), T::kSize, 96);
    cv::Mat region, patch;
    cv::getRectSubPix(f.image, cv::Size(side, side), k.pt, region);
    cv::resize(region, patch, cv::Size(T::kSize, T::kSize), 0, 0, cv::INTER_AREA);
    const auto i = static_cast<std::size_t>(o.node % T::kPerChunk);
    std::copy(patch.datastart, patch.dataend, growing->pixels.begin() + i * T::kSize * T::kSize);
    growing->stored[i] = 1;
  }
  if (growing) thumbnails_.chunks[growingIndex] = growing;
}

}  // namespace microsnap::app
