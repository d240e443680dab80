#include "app/stream/stream_processor.h"

#include <cmath>
#include <sstream>

#include "app/recording/recording.h"
#include "app/report/json.h"
#include "app/stream/frame_json.h"

namespace microsnap::app {

namespace {

constexpr int kMaxWarnings = 20;  // then one "and more" line; the counts keep counting

}  // namespace

features::PinholeCamera cameraOf(const net::Hello& h) {
  features::PinholeCamera c;
  copyIntrinsics(h, c);
  return c;
}

StreamOrigin originOf(const net::Hello& h) {
  StreamOrigin o;
  o.origin_ns = h.origin_ns;
  o.start = Eigen::Quaterniond(h.start[0], h.start[1], h.start[2], h.start[3]).normalized();
  o.frameRate_hz = h.frameRate_hz;
  o.gyroRate_hz = h.gyroRate_hz;
  return o;
}

net::Hello helloOf(const Recording& r) {
  const CameraInfo& c = r.camera();
  net::Hello h;
  copyIntrinsics(c, h);
  h.radtan = c.radtan;
  h.distortion = c.distortion;
  h.k3 = c.k3;
  h.frameRate_hz = c.rate_hz;
  h.gyroRate_hz = r.hasGyro() ? r.gyroRate_hz() : 0.0;
  // Our recordings keep the live run's world frame; others start at the
  // identity with the first frame.
  h.origin_ns = c.origin_ns.value_or(r.frames().empty() ? 0 : r.frames().front().t_ns);
  h.start = c.start;
  h.name = "replay";
  return h;
}

StreamProcessor::StreamProcessor(PipelineParams params, TargetPlan targets, LineSink frameLine,
                                 LineSink warning)
    : params_(std::move(params)),
      targets_(std::move(targets)),
      frameLine_(std::move(frameLine)),
      warning_(std::move(warning)) {}

bool StreamProcessor::consume(net::StreamItem&& item) {
  if (auto* h = std::get_if<net::HelloItem>(&item)) {
    onHello(*h);
  } else if (auto* f = std::get_if<net::FrameItem>(&item)) {
    onFrame(*f);
  } else if (auto* g = std::get_if<net::GyroItem>(&item)) {
    if (!pipeline_) {
      ++counts_.beforeHello;
      return true;
    }
    if (rule_.item() == SessionRule::Item::OtherCamera) {
      ++counts_.otherCamera;
      return true;
    }
    for (const net::GyroReading& r : g->readings) {
      pipeline_->addGyro(
          {r.t_ns, Eigen::Vector3d(r.rate_rad_s[0], r.rate_rad_s[1], r.rate_rad_s[2])});
    }
  } else if (auto* e = std::get_if<net::EndItem>(&item)) {
    endReason_ = e->reason;
    return false;
  }
  return true;
}

void StreamProcessor::onHello(const net::HelloItem& item) {
  ++counts_.hellos;
  const net::Hello& h = item.hello;
  const SessionRule::Decision d = rule_.onHello(item, counts_.frames > 0);
  auto warn = [&](const std::string& what) {
    if (warning_) warning_(what);
  };
  const std::string session =
      "session " + std::to_string(item.session) + " of '" + h.name + "' (" + item.sender + ")";
  switch (d.verdict) {
    case SessionRule::Hello::Ignored:
      // The graph is in the first hello's camera and world frame; a sender that
      // changes camera mid-stream gets its frames checked against the first.
      warn("the sender's hello changed mid-stream; keeping the first camera");
      return;
    case SessionRule::Hello::Refused:
      ++counts_.badHellos;  // the frames that follow wait for a usable hello, or stay out
      warn("hello from " + item.sender + " refused: " + d.why +
           (pipeline_ ? "; its frames and gyro are not mapped" : ""));
      return;
    case SessionRule::Hello::Continue:
      ++counts_.sessions;
      warn("sender '" + h.name + "' (" + item.sender + ") started session " +
           std::to_string(item.session) + ": the map continues");
      return;
    case SessionRule::Hello::OtherCamera:
      ++counts_.sessions;
      warn(session + " has another camera (" + std::to_string(h.width) + "x" +
           std::to_string(h.height) + "): its frames and gyro are not mapped; the map keeps " +
           std::to_string(hello_->width) + "x" + std::to_string(hello_->height));
      return;
    case SessionRule::Hello::Restart:
      ++counts_.sessions;  // nothing mapped yet: the map is made anew for the new camera
      pipeline_.reset();
      hello_.reset();
      break;
    case SessionRule::Hello::Start:
      break;
  }
  try {
    auto pipeline = std::make_unique<Pipeline>(cameraOf(h), params_, originOf(h));
    if (h.radtan) pipeline->setLensDistortion(h.distortion, h.k3);
    if (startHook_) startHook_(*pipeline);
    pipeline_ = std::move(pipeline);
  } catch (const std::invalid_argument& e) {
    ++counts_.badHellos;  // helloProblem let it through; the stage refused it
    warn("hello from " + item.sender + " refused: " + e.what());
    return;
  }
  hello_ = h;
  pipeline_->setTargetPlan(targets_);
  if (h.gyroRate_hz <= 0) {
    warn("sender '" + h.name + "' (" + item.sender +
         ") has no gyroscope: the orientation comes from vision, frame to frame");
  }
}

void StreamProcessor::onFrame(const net::FrameItem& item) {
  if (!pipeline_) {
    ++counts_.beforeHello;
    return;
  }
  if (rule_.item() == SessionRule::Item::OtherCamera) {
    ++counts_.otherCamera;
    return;
  }
  auto warn = [&](const std::string& what) {
    if (!warning_) return;
    if (++warnings_ <= kMaxWarnings) {
      warning_((item.source.empty() ? "" : item.source + ": ") + "frame " +
               std::to_string(item.frameId) + " (t=" + std::to_string(item.capture_ns) +
               " ns): " + what);
    } else if (warnings_ == kMaxWarnings + 1) {
      warning_("more frame problems follow; see the summary's counts");
    }
  };
  PipelineResult r = pipeline_->processEncoded(item.bytes, item.capture_ns);
  if (r.refusal == FrameRefusal::NotAnImage) {
    ++counts_.undecodable;
    warn("not a decodable image (" + r.cause + "); skipped");
    return;
  }
  if (!r) {
    ++counts_.rejected;
    warn(r.cause + "; skipped");
    return;
  }
  PipelineFrame* f = &*r;
  ++counts_.frames;
  if (f->gyroGap) ++counts_.gyroGapFrames;
  timeSums_.decode_ms += f->ms.decode_ms;
  timeSums_.features_ms += f->ms.features_ms;
  timeSums_.vision_ms += f->ms.vision_ms;
  timeSums_.persistence_ms += f->ms.persistence_ms;
  timeSums_.matching_ms += f->ms.matching_ms;
  timeSums_.insertion_ms += f->ms.insertion_ms;
  timeSums_.route_ms += f->ms.route_ms;
  if (frameLine_) frameLine_(frameJson(*f));
  if (frameHook_) frameHook_(*pipeline_, *f);
  last_ = std::move(*f);
}

const PipelineFrame* StreamProcessor::reroute() {
  if (!pipeline_ || !last_) return nullptr;
  pipeline_->reroute(*last_);
  return &*last_;
}

void StreamProcessor::setStageParam(const std::string& name, const std::string& value) {
  params_.stage.set(name, value);  // throws before anything changes
  if (pipeline_) pipeline_->setStageParam(name, value);
}

void StreamProcessor::requestTarget(int node) {
  targets_ = TargetPlan::node(node);  // a new session's map starts with it
  if (pipeline_) pipeline_->setTarget(node);
}

std::string StreamProcessor::frameJson(const PipelineFrame& f) const {
  std::ostringstream o;
  o.precision(6);
  const features::Bearing axis = features::bearingOf(f.cameraToWorld * cv::Vec3d(0, 0, 1));
  o << "{\"frame\": " << f.index
    << ", \"t\": " << 1e-9 * (static_cast<double>(f.t_ns) - static_cast<double>(hello_->origin_ns))
    << ", \"view_azimuth_deg\": " << features::radToDeg(axis.azimuth_rad)
    << ", \"view_elevation_deg\": " << features::radToDeg(axis.elevation_rad)
    << ", \"gyro_gap\": " << (f.gyroGap ? "true" : "false") << ", ";
  reportMembers(o, f);
  o << ", \"arcs_across_gap\": " << f.report.arcsAcrossGap << ", ";
  routeMember(o, f, true);
  o << ", ";
  stageTimesMember(o, f.ms);
  o << "}";
  return o.str();
}

std::string StreamProcessor::summaryMembers() const {
  std::ostringstream o;
  o.precision(6);
  const double n = counts_.frames > 0 ? static_cast<double>(counts_.frames) : 1.0;
  o << "\"frames\": " << counts_.frames << ", \"undecodable\": " << counts_.undecodable
    << ", \"rejected\": " << counts_.rejected << ", \"before_hello\": " << counts_.beforeHello
    << ", \"bad_hellos\": " << counts_.badHellos << ", \"sessions_followed\": " << counts_.sessions
    << ", \"other_camera\": " << counts_.otherCamera
    << ", \"gyro_gap_frames\": " << counts_.gyroGapFrames;
  if (pipeline_) {
    const graph::ViewGraph& g = pipeline_->stage().graph();
    o << ", \"camera\": {\"width\": " << hello_->width << ", \"height\": " << hello_->height
      << ", \"fx\": " << hello_->fx << ", \"fy\": " << hello_->fy
      << ", \"distortion\": " << (hello_->radtan ? "\"radial-tangential\"" : "null")
      << ", \"sender_name\": " << jsonString(hello_->name) << "}"
      << ", \"gyro_readings\": " << pipeline_->gyroReadings()
      << ", \"gyro_gaps\": " << pipeline_->gyroGaps()
      << ", \"gyro_bridged\": " << pipeline_->gyroBridged()
      << ", \"gyro_unbridged\": " << pipeline_->gyroUnbridged()
      << ", \"gyro_implausible\": " << pipeline_->gyroImplausible()
      << ", \"gyro_rejected\": " << pipeline_->gyroRejected();
    if (!pipeline_->visionOrientation()) gyroCalibrationMember(o, pipeline_->gyroCalibration());
    if (pipeline_->clockOffset()) {
      clockOffsetMember(o, *pipeline_->clockOffset(), pipeline_->clockShift_ms());
    }
    const LocalizationState& l = pipeline_->localization();
    o << ", \"nodes\": " << g.liveNodeCount() << ", \"arcs\": " << g.arcCount()
      << ", \"keyframes\": " << pipeline_->keyframes().size() << ", \"localization\": \""
      << localizationName(l.state) << "\", \"relocalization_answers\": " << l.queries
      << ", \"relocalizations\": " << l.relocalizations << ", \"target\": " << pipeline_->target()
      << ", \"graph_digest\": \"" << graphDigest(g) << "\"";
  } else {
    o << ", \"camera\": null, \"nodes\": 0, \"arcs\": 0";
  }
  o << ", \"mean_ms\": {\"decode\": " << timeSums_.decode_ms / n
    << ", \"features\": " << timeSums_.features_ms / n
    << ", \"vision\": " << timeSums_.vision_ms / n
    << ", \"persistence\": " << timeSums_.persistence_ms / n
    << ", \"matching\": " << timeSums_.matching_ms / n
    << ", \"insertion\": " << timeSums_.insertion_ms / n
    << ", \"route\": " << timeSums_.route_ms / n << "}";
  return o.str();
}

}  // namespace microsnap::app
