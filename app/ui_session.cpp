#include "app/ui_session.h"

#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "app/cli.h"
#include "app/experiment.h"
#include "app/recording.h"
#include "app/scripted_camera.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kHistory = 300;

// Source time against the wall clock, at the UI's speed, paused and stepped.
class Player {
 public:
  explicit Player(ui::Controls& c) : c_(c), last_(Clock::now()) {}

  // Waits until source time t_s is due; false when the UI quit.
  bool waitFor(double t_s) {
    while (!c_.quit) {
      const auto now = Clock::now();
      const double dt = std::chrono::duration<double>(now - last_).count();
      last_ = now;
      if (c_.paused) {
        if (c_.steps > 0) {
          --c_.steps;
          virtual_s_ = std::max(virtual_s_, t_s);
          return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      const double speed = c_.speed;
      if (speed <= 0 || !started_) {
        started_ = true;
        virtual_s_ = t_s;
        return true;
      }
      virtual_s_ += dt * speed;
      if (virtual_s_ >= t_s) return true;
      std::this_thread::sleep_for(
          std::chrono::duration<double>(std::min(0.005, (t_s - virtual_s_) / speed)));
    }
    return false;
  }

 private:
  ui::Controls& c_;
  Clock::time_point last_;
  double virtual_s_ = 0;
  bool started_ = false;
};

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

// The stage's parameters the Settings panel offers, with bounds for its sliders.
struct SettingSpec {
  const char* name;
  double min, max;
  bool integer;
  const char* help;
};
constexpr SettingSpec kSettings[] = {
    {"persistenceFrames", 1, 10, true, "frames in a row a feature must be seen"},
    {"persistenceGate_px", 1, 50, false, "frame-to-frame search radius, px"},
    {"persistenceDistance", 0.05, 1, false, "descriptor distance, frame to frame"},
    {"maxPerFrame", 1, 200, true, "hard cap of persistent features per frame"},
    {"matchDistance", 0.05, 1, false, "descriptor distance for the same feature in the graph"},
    {"matchRatio", 0.5, 1, false, "best match must beat the second by this ratio"},
    {"connections", 1, 20, true, "arcs per new feature to features that left the view"},
    {"guardThreshold", 0, 1, false, "context agreement a re-found feature needs"},
    {"guardMinExpected", 0, 20, true, "fewer expected neighbours: not enough context"},
    {"guardRadius_px", 0.5, 10, false, "a neighbour is seen this close to a detection, px"},
    {"refindRadius_deg", 0, 10, false, "how far a re-found node may sit from its bearing"},
    {"gyroDrift_deg_s", 0, 10, false, "plus this per second since it was seen"},
    {"closureSlack_deg", 0, 60, false, "plus this when it closes a loop"},
    {"localMargin_deg", 0, 60, false, "nodes this far beyond the view are matched every frame"},
    {"wideEvery", 1, 100, true, "a pass over the whole graph every this many frames"},
};

double valueOf(const graph::MicrosnapshotParams& p, const std::string& name) {
  if (name == "persistenceFrames") return p.persistenceFrames;
  if (name == "persistenceGate_px") return p.persistenceGate_px;
  if (name == "persistenceDistance") return p.persistenceDistance;
  if (name == "maxPerFrame") return p.maxPerFrame;
  if (name == "matchDistance") return p.matchDistance;
  if (name == "matchRatio") return p.matchRatio;
  if (name == "connections") return p.connections;
  if (name == "guardThreshold") return p.guardThreshold;
  if (name == "guardMinExpected") return p.guardMinExpected;
  if (name == "guardRadius_px") return p.guardRadius_px;
  if (name == "refindRadius_deg") return p.refindRadius_deg;
  if (name == "gyroDrift_deg_s") return p.gyroDrift_deg_s;
  if (name == "closureSlack_deg") return p.closureSlack_deg;
  if (name == "localMargin_deg") return p.localMargin_deg;
  if (name == "wideEvery") return p.wideEvery;
  return 0;
}

std::vector<ui::Setting> settingsOf(const graph::MicrosnapshotParams& now) {
  const graph::MicrosnapshotParams defaults;
  std::vector<ui::Setting> out;
  for (const SettingSpec& s : kSettings) {
    out.push_back(
        {s.name, s.help, valueOf(now, s.name), valueOf(defaults, s.name), s.min, s.max, s.integer});
  }
  return out;
}

// Applies the Settings panel's changes; returns the last refusal, if any.
std::string applySettings(Pipeline& p, ui::Controls& c) {
  std::string error;
  for (const auto& [name, value] : c.takeSettings()) {
    try {
      p.setStageParam(name, value);
    } catch (const std::invalid_argument& e) {
      error = e.what();
    }
  }
  return error;
}

// Builds the snapshots: the graph copied as plain arrays, the frame's
// features by state, and a rolling history.
class SnapshotBuilder {
 public:
  explicit SnapshotBuilder(std::string source) : source_(std::move(source)) {}

  std::shared_ptr<const ui::ViewSnapshot> build(const Pipeline& p, const PipelineFrame& f,
                                                const cv::Mat& image, double t_s, double progress,
                                                std::vector<std::string> lines) {
    auto s = std::make_shared<ui::ViewSnapshot>();
    s->sequence = ++sequence_;
    s->source = source_;
    s->sourceLines = std::move(lines);
    s->progress = progress;
    s->frame = f.index;
    s->t_s = t_s;
    s->image = image.clone();
    frameOf(f, *s);
    graphOf(p, *s);
    viewOf(p.camera(), f.cameraToWorld, *s);
    routeOf(f, *s);
    closuresAccepted_ += f.report.closuresAccepted;
    closuresRejected_ += f.report.closuresRejected;
    closuresImplausible_ += f.report.closuresImplausible;
    s->closuresAccepted = closuresAccepted_;
    s->closuresRejected = closuresRejected_;
    s->closuresImplausible = closuresImplausible_;
    historyOf(f, *s);
    s->settings = settingsOf(p.stage().params());
    s->settingsError = settingsError;
    return s;
  }

  std::string settingsError;  // set by the processing loop

 private:
  static void frameOf(const PipelineFrame& f, ui::ViewSnapshot& s) {
    const graph::FrameReport& r = f.report;
    s.raw = r.raw;
    s.persistent = r.persistent;
    s.considered = r.considered;
    s.added = r.added;
    s.continued = r.continued;
    s.refound = r.refound;
    s.gyroGap = f.gyroGap;
    s.features.resize(f.keypoints.size());
    for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
      s.features[i] = {f.keypoints[i].pt.x, f.keypoints[i].pt.y, f.keypoints[i].size * 0.5f,
                       ui::FeatureState::Raw};
    }
    for (const graph::Observation& o : r.observations) {
      if (o.keypoint >= 0 && static_cast<std::size_t>(o.keypoint) < s.features.size()) {
        s.features[static_cast<std::size_t>(o.keypoint)].state = stateOf(o.kind);
      }
    }
  }

  static void graphOf(const Pipeline& p, ui::ViewSnapshot& s) {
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
    }
    s.arcCount = static_cast<std::size_t>(g.arcCount());
    s.arcs.reserve(s.arcCount / 2);
    for (graph::Digraph::ArcIt a(d); a != lemon::INVALID; ++a) {
      const int from = d.id(d.source(a)), to = d.id(d.target(a));
      ++s.nodes[static_cast<std::size_t>(from)].degree;
      if (from < to) s.arcs.emplace_back(from, to);
    }
  }

  static void viewOf(const features::PinholeCamera& c, const cv::Matx33d& R, ui::ViewSnapshot& s) {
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

  static void routeOf(const PipelineFrame& f, ui::ViewSnapshot& s) {
    s.route.targetSet = f.target >= 0;
    s.route.target = f.target;
    s.route.reachable = f.route.reachable;
    s.route.length_deg = f.route.length_deg;
    s.route.dyaw_deg = f.route.net.dyaw_deg;
    s.route.dpitch_deg = f.route.net.dpitch_deg;
    s.route.path = f.route.path;
  }

  void historyOf(const PipelineFrame& f, ui::ViewSnapshot& s) {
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

  template <typename T>
  static void push(std::deque<T>& d, T v) {
    d.push_back(v);
    if (d.size() > kHistory) d.pop_front();
  }

  std::string source_;
  std::uint64_t sequence_ = 0;
  std::int64_t closuresAccepted_ = 0, closuresRejected_ = 0, closuresImplausible_ = 0;
  Clock::time_point lastFrame_ = Clock::now();
  std::deque<float> routeLength_, fps_;
  std::deque<ui::StageMs> stageMs_;
};

// Takes the UI's target request (or the command line's choice) before routing.
void applyTarget(Pipeline& p, ui::Controls& c, const TargetChoice& initial, bool& initialDone) {
  int node = -1;
  if (c.takeTarget(node)) {
    p.setTarget(node);
    initialDone = true;
    return;
  }
  if (initialDone) return;
  if (initial.node >= 0) {
    p.setTarget(initial.node);
    initialDone = true;
  } else if (initial.bearing) {
    initialDone = p.setTargetNear(*initial.bearing);
  } else {
    initialDone = true;
  }
}

void runScript(const UiSource& src, ui::SnapshotSlot& slot, ui::Controls& c) {
  const HeadlessScript script = loadScript(src.path);
  ScriptedCamera world(script);
  StreamOrigin origin;
  origin.start = graph::toQuaternion(world.start());
  origin.frameRate_hz = script.fps;
  origin.gyroRate_hz = script.gyro.rate_hz;
  PipelineParams params = src.params;
  Pipeline p(world.camera(), params, origin);
  SnapshotBuilder builder("headless script " + script.path);
  Player player(c);
  bool targetDone = false;
  while (auto step = world.next()) {
    for (const graph::GyroSample& g : step->gyro) p.addGyro(g);
    if (step->dropped) continue;
    if (!player.waitFor(step->t_s)) return;
    if (auto e = applySettings(p, c); !e.empty()) builder.settingsError = e;
    const cv::Mat view = world.render(step->t_s);
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", view, jpeg,
                 {cv::IMWRITE_JPEG_QUALITY, script.jpegQuality > 0 ? script.jpegQuality : 90});
    auto f = p.processEncoded(jpeg, std::llround(step->t_s * 1e9));
    if (!f) continue;
    applyTarget(p, c, src.target, targetDone);
    p.route(*f);
    const double progress = step->k / std::max(1.0, static_cast<double>(world.frames() - 1));
    slot.publish(builder.build(
        p, *f, view, step->t_s, progress,
        {"frame " + std::to_string(step->k) + " of " + std::to_string(world.frames()),
         "true view yaw " +
             std::to_string(
                 static_cast<int>(std::lround(world.motion().yawTurned_deg(step->t_s)))) +
             " deg turned"}));
  }
}

void runReplay(const UiSource& src, ui::SnapshotSlot& slot, ui::Controls& c) {
  const Recording r = Recording::open(src.path);
  if (r.frames().empty()) throw std::runtime_error(src.path + ": no frame can be replayed");
  const net::Hello hello = helloOf(r);  // as `microsnap replay` reads it
  Pipeline p(cameraOf(hello), src.params, originOf(hello));
  if (hello.radtan) p.setLensDistortion(hello.distortion);
  SnapshotBuilder builder("replay " + r.root());
  Player player(c);
  bool targetDone = false;
  std::size_t g = 0;
  const std::int64_t first_ns = r.frames().front().t_ns;
  int skipped = 0;
  for (std::size_t i = 0; i < r.frames().size(); ++i) {
    const FrameEntry& e = r.frames()[i];
    while (g < r.gyro().size() && r.gyro()[g].t_ns <= e.t_ns) {
      p.addGyro({r.gyro()[g].t_ns, r.gyro()[g].rate_rad_s});
      ++g;
    }
    const double t_s = 1e-9 * static_cast<double>(e.t_ns - first_ns);
    if (!player.waitFor(t_s)) return;
    if (auto e = applySettings(p, c); !e.empty()) builder.settingsError = e;
    auto bytes = r.readFrame(i, nullptr);
    if (!bytes) {
      ++skipped;
      continue;
    }
    std::optional<PipelineFrame> f;
    try {
      f = p.processEncoded(*bytes, e.t_ns);
    } catch (const std::invalid_argument&) {
      f.reset();
    }
    if (!f) {
      ++skipped;
      continue;
    }
    applyTarget(p, c, src.target, targetDone);
    p.route(*f);
    const cv::Mat image = cv::imdecode(*bytes, cv::IMREAD_GRAYSCALE);
    const double progress = static_cast<double>(i) / std::max<double>(1, r.frames().size() - 1);
    slot.publish(builder.build(
        p, *f, image, t_s, progress,
        {"frame " + std::to_string(i + 1) + " of " + std::to_string(r.frames().size()),
         std::to_string(r.problems().size()) + " problems in the recording, " +
             std::to_string(skipped) + " frames skipped",
         r.hasGyro() ? "gyro " + std::to_string(static_cast<int>(r.gyroRate_hz())) + " Hz"
                     : "no gyro"}));
  }
}

}  // namespace

const std::vector<std::string> kUiOptionNames = {"screenshot", "after-frames", "click-bearing",
                                                 "state"};

ui::WindowOptions windowOptionsFrom(const Options& o) {
  ui::WindowOptions w;
  w.screenshotPath = o.text("screenshot", "");
  w.statePath = o.text("state", "");
  const int after = o.integer("after-frames", 60, 1, 10000000);
  if (!w.screenshotPath.empty()) w.screenshotAfterFrames = after;
  if (o.has("click-bearing")) {
    const std::string s = o.text("click-bearing", "");
    float az = 0, el = 0;
    char comma = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%f%c%f%c", &az, &comma, &el, &extra) != 3 || comma != ',' ||
        !(az >= -360 && az <= 360) || !(el >= -90 && el <= 90)) {
      throw UsageError("--click-bearing expects AZ,EL in degrees, got '" + s + "'");
    }
    w.clickBearing_deg = std::make_pair(az, el);
    // Click halfway, so the route has frames to update in before the screenshot.
    w.clickAfterFrames = std::max<std::int64_t>(1, after / 2);
    w.settleFrames = std::max<std::int64_t>(1, after / 4);
  }
  return w;
}

int runStreamWithUi(StreamProcessor& processor, net::HandoffQueue& queue,
                    const std::string& sourceName,
                    const std::function<std::vector<std::string>()>& sourceLines,
                    const ui::WindowOptions& window) {
  ui::SnapshotSlot slot;
  ui::Controls controls;
  SnapshotBuilder builder(sourceName);
  bool frameDone = false;
  processor.setFrameHook([&](const Pipeline& p, const PipelineFrame& f) {
    const double t_s =
        processor.hello() ? 1e-9 * static_cast<double>(f.t_ns - processor.hello()->origin_ns) : 0;
    slot.publish(builder.build(p, f, f.image, t_s, -1, sourceLines()));
    frameDone = true;
  });
  std::thread processing([&] {
    while (!controls.quit) {
      int node = -1;
      if (controls.takeTarget(node)) processor.requestTarget(node);
      for (const auto& [name, value] : controls.takeSettings()) {
        try {
          processor.setStageParam(name, value);
        } catch (const std::invalid_argument& e) {
          builder.settingsError = e.what();
        }
      }
      if (controls.paused && controls.steps <= 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      auto item = queue.pop(std::chrono::milliseconds(100));
      if (!item) continue;
      frameDone = false;
      if (!processor.consume(std::move(*item))) break;
      if (frameDone && controls.paused && controls.steps > 0) --controls.steps;
    }
    controls.finished = true;
  });
  const int code = ui::runWindow(slot, controls, window);
  controls.quit = true;
  processing.join();
  processor.setFrameHook({});
  return code;
}

int runWithUi(const UiSource& source, const ui::WindowOptions& window) {
  ui::SnapshotSlot slot;
  ui::Controls controls;
  controls.speed = source.speed;
  std::string error;
  std::thread processing([&] {
    try {
      if (source.kind == UiSource::Kind::Script) {
        runScript(source, slot, controls);
      } else {
        runReplay(source, slot, controls);
      }
    } catch (const std::exception& e) {
      error = e.what();
      controls.quit = true;
    }
    controls.finished = true;
  });
  const int code = ui::runWindow(slot, controls, window);
  controls.quit = true;
  processing.join();
  if (!error.empty()) throw std::runtime_error(error);
  return code;
}

}  // namespace microsnap::app
