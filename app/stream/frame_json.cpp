#include "app/stream/frame_json.h"

#include "app/report/json.h"

namespace microsnap::app {

void reportMembers(std::ostream& o, const PipelineFrame& f) {
  const graph::FrameReport& r = f.report;
  o << "\"raw\": " << r.raw << ", \"persistent\": " << r.persistent
    << ", \"considered\": " << r.considered << ", \"nodes\": " << f.nodes
    << ", \"arcs\": " << f.arcs << ", \"new\": " << r.added << ", \"continued\": " << r.continued
    << ", \"refound\": " << r.refound << ", \"closures_accepted\": " << r.closuresAccepted
    << ", \"closures_rejected\": " << r.closuresRejected
    << ", \"closures_unconfirmed\": " << r.closuresUnconfirmed
    << ", \"closures_pending\": " << r.closuresPending
    << ", \"closures_implausible\": " << r.closuresImplausible
    << ", \"merged\": " << r.merges.size() << ", \"duplicates_skipped\": " << r.duplicatesSkipped;
  if (f.derolled_deg != 0) o << ", \"derolled_deg\": " << f.derolled_deg;
  // Places (stage parameter `places`), once there is more than one.
  if (f.places > 1) o << ", \"place\": " << f.place << ", \"places\": " << f.places;
  // A stream without a gyroscope: what vision measured of the turn since the
  // previous frame (held: it could not, and why).
  if (f.vision) {
    const graph::VisionRotation& v = *f.vision;
    o << ", \"vision\": {\"ok\": " << (v.ok ? "true" : "false") << ", \"matches\": " << v.matches
      << ", \"inliers\": " << v.inliers;
    if (v.ok) {
      o << ", \"turn_deg\": "
        << features::radToDeg(v.previousFromCurrent.angularDistance(Eigen::Quaterniond::Identity()))
        << ", \"sigma_deg\": " << v.sigma_deg;
    } else {
      o << ", \"why\": " << jsonString(v.why)
        << ", \"coasted\": " << (f.visionCoasted ? "true" : "false");
    }
    o << "}";
  }
  if (f.gyroCalibration) gyroCalibrationMember(o, *f.gyroCalibration);
  if (f.fusion) {
    const graph::FusedTurn& u = *f.fusion;
    o << ", \"fusion\": {\"vision_used\": " << (u.visionUsed ? "true" : "false")
      << ", \"gain\": " << u.gain << ", \"innovation_deg\": " << u.innovation_deg
      << ", \"gyro_sigma_deg\": " << u.gyroSigma_deg << "}";
  }
}

void gyroCalibrationMember(std::ostream& o, const graph::GyroCalibrationState& c) {
  const Eigen::Vector3d b = c.bias_rad_s * (180.0 / features::kPi);
  o << ", \"gyro_calibration\": {\"applied\": " << (c.applied ? "true" : "false")
    << ", \"intervals\": " << c.intervals << ", \"skipped\": " << c.skipped
    << ", \"restarts\": " << c.restarts
    << ", \"last_skipped\": " << (c.lastSkipped ? "true" : "false") << ", \"bias_deg_s\": ["
    << b.x() << ", " << b.y() << ", " << b.z() << "], \"scale\": [" << c.scale.x() << ", "
    << c.scale.y() << ", " << c.scale.z() << "], \"scale_sigma\": [" << c.scaleSigma.x() << ", "
    << c.scaleSigma.y() << ", " << c.scaleSigma.z() << "]}";
}

void clockOffsetMember(std::ostream& o, const graph::ClockOffset& c, double applied_ms) {
  o << ", \"clock_offset\": {\"ok\": " << (c.ok ? "true" : "false");
  if (c.ok) {
    o << ", \"offset_ms\": " << c.offset_ms << ", \"residual_deg\": " << c.residual_deg
      << ", \"applied_ms\": " << applied_ms;
  } else {
    o << ", \"why\": " << jsonString(c.why);
  }
  o << ", \"intervals\": " << c.intervals << "}";
}

void routeMember(std::ostream& o, const PipelineFrame& f, bool across,
                 const std::function<void(std::ostream&)>& truth) {
  o << "\"route\": ";
  if (f.target < 0) {
    o << "null";
    return;
  }
  o << "{\"target\": " << f.target;
  if (!f.route.reachable) {
    o << ", \"reachable\": false, \"why\": " << jsonString(f.routeWhy) << "}";
    return;
  }
  o << ", \"reachable\": true";
  if (f.routeDoors > 0) o << ", \"doors\": " << f.routeDoors;  // places it goes through into
  if (across) o << ", \"across_gap\": " << (f.routeAcrossGap ? "true" : "false");
  o << ", \"length_deg\": " << f.route.length_deg << ", \"net_yaw_deg\": " << f.route.net.dyaw_deg
    << ", \"net_pitch_deg\": " << f.route.net.dpitch_deg;
  if (truth) truth(o);
  o << ", \"hops\": " << f.route.path.size() - 1 << ", \"settled\": " << f.route.settled << "}";
}

void stageTimesMember(std::ostream& o, const StageTimes& ms) {
  o << "\"ms\": {\"decode\": " << ms.decode_ms << ", \"features\": " << ms.features_ms
    << ", \"vision\": " << ms.vision_ms << ", \"persistence\": " << ms.persistence_ms
    << ", \"matching\": " << ms.matching_ms << ", \"insertion\": " << ms.insertion_ms
    << ", \"route\": " << ms.route_ms << "}";
}

}  // namespace microsnap::app
