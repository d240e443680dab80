#include "app/pipeline/pipeline.h"

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "app/pipeline/derolled_features.h"
#include "app/pipeline/image_decode.h"
#include "app/report/statistics.h"
#include "net/limits.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;

// Tracking is lost on a frame with this many features or more, that the map
// has this many nodes in view of, re-finding at most kLostFoundAtMost of
// them (a track or two may continue by chance in a new view); at once when
// the frame before re-found kLostAfterFound or more (a view cannot change
// that much in a frame unless the camera was moved unseen).
constexpr int kLostMinFeatures = 40;
constexpr int kLostMinInView = 10;
constexpr int kLostFoundAtMost = 2;
constexpr int kLostAfterFound = 10;

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

}  // namespace

Pipeline::Pipeline(const features::PinholeCamera& camera, const PipelineParams& params,
                   const StreamOrigin& origin)
    : camera_(camera),
      params_(params),
      origin_(origin),
      tracker_(origin.start, origin.origin_ns),
      rawTracker_(origin.start, origin.origin_ns),
      usurf_(params.usurf),
      stage_(camera, params.stage),
      memory_(params.keyframes) {
  if (const std::string why = problemWith(camera, origin); !why.empty()) {
    throw std::invalid_argument(why);
  }
  stage_.addPriorNodes(params_.priorNodes, params_.stage.seed + 7);
  stage_.logArcChanges(params_.routeTree != 0);
  // Vision measures every frame's turn: without a gyroscope it gives the
  // orientation; with one, the gyro's bias and scale are estimated from it.
  vision_.emplace(camera_);
  visionDrives_ = !(origin.gyroRate_hz > 0);
  visionOrientation_ = origin.start.normalized();
}

std::string Pipeline::problemWith(const features::PinholeCamera& camera, const StreamOrigin& origin,
                                  const std::array<double, 4>* distortion) {
  if (const std::string why = net::cameraProblem(camera.width, camera.height, camera.fx, camera.fy,
                                                 camera.cx, camera.cy, distortion);
      !why.empty()) {
    return "camera: " + why;
  }
  if (origin.frameRate_hz != 0) {
    if (const std::string why = net::rateProblem(origin.frameRate_hz, net::kMaxFrameRate_hz);
        !why.empty()) {
      return "frame " + why;
    }
  }
  if (origin.gyroRate_hz != 0) {
    if (const std::string why = net::rateProblem(origin.gyroRate_hz, net::kMaxGyroRate_hz);
        !why.empty()) {
      return "gyro " + why;
    }
  }
  return {};
}

void Pipeline::setLensDistortion(const std::array<double, 4>& k1k2p1p2, double k3) {
  if (const std::string why = problemWith(camera_, origin_, &k1k2p1p2); !why.empty()) {
    throw std::invalid_argument(why);
  }
  if (!(std::abs(k3) <= net::kMaxRadial)) {
    throw std::invalid_argument("camera: distortion k3 " + fmt(k3) + " is not within +-" +
                                fmt(net::kMaxRadial));
  }
  // Undistorting onto the same K keeps the pinhole model the stage uses; the
  // maps are computed once, each frame costs one remap.
  const cv::Matx33d K = camera_.K();
  const cv::Mat d =
      (cv::Mat_<double>(1, 5) << k1k2p1p2[0], k1k2p1p2[1], k1k2p1p2[2], k1k2p1p2[3], k3);
  cv::initUndistortRectifyMap(K, d, cv::noArray(), K, cv::Size(camera_.width, camera_.height),
                              CV_16SC2, undistortX_, undistortY_);
}

void Pipeline::addGyro(const graph::GyroSample& sample) {
  const bool rateOk = (sample.rate_rad_s.array().abs() <= net::kMaxAngularRate_rad_s).all();
  std::int64_t clock_ns = origin_.origin_ns;  // the stream's clock so far
  if (lastGyro_) clock_ns = std::max(clock_ns, lastGyro_->t_ns);
  if (lastFrame_ns_) clock_ns = std::max(clock_ns, *lastFrame_ns_);
  // As a difference in double: int64 subtraction of hostile times may overflow.
  const double ahead_s = graph::secondsBetween(clock_ns, sample.t_ns);
  if (!rateOk || ahead_s > kMaxTimeJump_s ||
      !(std::abs(graph::secondsBetween(origin_.origin_ns, sample.t_ns)) <= kMaxOriginOffset_s)) {
    ++gyroImplausible_;
    return;
  }
  if (lastGyro_ && origin_.gyroRate_hz > 0 && sample.t_ns > lastGyro_->t_ns) {
    const double period_ns = 1e9 / origin_.gyroRate_hz;
    const double gap_ns = 1e9 * graph::secondsBetween(lastGyro_->t_ns, sample.t_ns);
    if (gap_ns > 1.5 * period_ns) {
      ++gyroGaps_;
      gapSinceFrame_ = true;
      if (gap_ns > kMaxBridge_s * 1e9) {
        ++gyroUnbridged_;  // too long to guess at: the tracker interpolates, the frame is flagged
      } else {
        // Lost readings: the last rate holds up to the last grid point before
        // this reading.  One held reading there integrates exactly as the
        // missing ones would (rotations about one axis add); they are counted.
        const auto missing = static_cast<std::int64_t>(std::ceil(gap_ns / period_ns - 0.5)) - 1;
        if (missing > 0) {
          graph::GyroSample bridge = *lastGyro_;
          bridge.t_ns = lastGyro_->t_ns + std::llround(static_cast<double>(missing) * period_ns);
          feedTrackers(bridge);
          gyroBridged_ += missing;
        }
      }
    }
  }
  if (!lastGyro_ || sample.t_ns > lastGyro_->t_ns) lastGyro_ = sample;
  feedTrackers(sample);
  ++gyroReadings_;
  if (estimatingClockOffset() && offsetGyro_.size() < kMaxClockOffsetReadings) {
    offsetGyro_.push_back(sample);
  }
}

void Pipeline::collectClockOffset(const PipelineFrame& f, std::int64_t t_ns) {
  if (!estimatingClockOffset()) return;
  if (f.vision && f.vision->ok && visionFrom_ns_) {
    offsetVision_.push_back(
        {*visionFrom_ns_, t_ns, graph::rotationVectorOf(f.vision->previousFromCurrent)});
  }
  if (f.vision && f.vision->reference) visionFrom_ns_ = t_ns;
  // The window is complete after kClockOffsetWindow_s, or after as many
  // intervals as the estimate takes (frames closer than 24 fps apart).
  if (offsetVision_.empty() ||
      (graph::secondsBetween(offsetVision_.front().from_ns, t_ns) < kClockOffsetWindow_s &&
       offsetVision_.size() < graph::kMaxClockOffsetIntervals)) {
    return;
  }
  clockOffset_ = graph::estimateClockOffset(offsetGyro_, offsetVision_);
  offsetGyro_.clear();
  offsetVision_.clear();
  if (clockOffset_->ok && std::abs(clockOffset_->offset_ms) >= kApplyClockOffset_ms) {
    // From the next frame on, its orientation is the gyro's at the frame's
    // time on the gyro's clock: the readings stay in their order, and the
    // next frame takes in what the offset had left out.
    clockShift_ns_ = std::llround(clockOffset_->offset_ms * 1e6);
    clockShiftedSinceFrame_ = true;
  }
}

std::int64_t Pipeline::onGyroClock(std::int64_t t_ns) const {
  std::int64_t out = 0;
  // Frames are within a day of the origin and the shift within 250 ms: an
  // overflow cannot come from a stream the pipeline took; saturate anyway.
  if (__builtin_add_overflow(t_ns, clockShift_ns_, &out)) {
    return clockShift_ns_ > 0 ? std::numeric_limits<std::int64_t>::max()
                              : std::numeric_limits<std::int64_t>::min();
  }
  return out;
}

graph::FrameIndex Pipeline::indexFor(std::int64_t t_ns) {
  if (origin_.frameRate_hz <= 0) return lastIndex_ + 1;
  const double periods =
      graph::secondsBetween(lastFrame_ns_ ? *lastFrame_ns_ : origin_.origin_ns, t_ns) *
      origin_.frameRate_hz;
  const auto steps = static_cast<graph::FrameIndex>(std::llround(periods));
  // A jittery clock may put two frames within one period: they still count as two.
  return lastFrame_ns_ ? lastIndex_ + std::max<graph::FrameIndex>(1, steps)
                       : std::max<graph::FrameIndex>(0, steps);
}

void Pipeline::feedTrackers(const graph::GyroSample& raw) {
  rawTracker_.addGyro(raw);
  tracker_.addGyro(calibration_.corrected(raw));
}

PipelineResult Pipeline::processEncoded(std::span<const std::uint8_t> bytes, std::int64_t t_ns) {
  const auto t0 = Clock::now();
  DecodedImage d = decodeGray(bytes, cv::Size(camera_.width, camera_.height));
  if (d.gray.empty()) {
    return {d.refusal == DecodedImage::Refusal::WrongSize ? FrameRefusal::WrongSize
                                                          : FrameRefusal::NotAnImage,
            d.why, std::nullopt};
  }
  const double decode_ms = msSince(t0);
  PipelineResult r = process(d.gray, t_ns);
  if (r) r->ms.decode_ms = decode_ms;
  return r;
}

PipelineResult Pipeline::process(const cv::Mat& gray, std::int64_t t_ns,
                                 std::optional<graph::FrameIndex> index) {
  if (gray.type() != CV_8UC1 || gray.cols != camera_.width || gray.rows != camera_.height) {
    return {FrameRefusal::WrongSize,
            "frame is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                ", the camera " + std::to_string(camera_.width) + "x" +
                std::to_string(camera_.height) + " 8-bit gray",
            std::nullopt};
  }
  // Every time of a stream lies within a day of its origin: so no difference
  // of two of them overflows, whatever a sender claims.
  const double fromOrigin_s = graph::secondsBetween(origin_.origin_ns, t_ns);
  if (!(std::abs(fromOrigin_s) <= kMaxOriginOffset_s)) {
    return {FrameRefusal::BadTime,
            "frame time " + std::to_string(t_ns) + " ns is " + fmt(fromOrigin_s) +
                " s from the stream's origin " + std::to_string(origin_.origin_ns) +
                " ns (more than a day): not a time of this stream",
            std::nullopt};
  }
  if (lastFrame_ns_ && t_ns <= *lastFrame_ns_) {
    return {FrameRefusal::BadTime,
            "frame time " + std::to_string(t_ns) + " ns is not after " +
                std::to_string(*lastFrame_ns_) + " ns",
            std::nullopt};
  }
  PipelineResult result;
  PipelineFrame& f = result.frame.emplace();
  f.index = index ? *index : indexFor(t_ns);
  f.t_ns = t_ns;
  f.gyroGap = gapSinceFrame_;
  gapSinceFrame_ = false;
  const std::optional<std::int64_t> previousFrame_ns = lastFrame_ns_;
  lastFrame_ns_ = t_ns;
  lastIndex_ = f.index;

  // remap cannot work in place: the undistorted frame gets its own buffer.
  cv::Mat image;
  auto t0 = Clock::now();
  if (undistortX_.empty()) {
    image = gray;
  } else {
    cv::remap(gray, image, undistortX_, undistortY_, cv::INTER_LINEAR);
  }
  f.image = image;
  graph::FrameInput in;
  in.frame = f.index;
  in.t_ns = t_ns;
  // The features are described in the view turned upright by the roll
  // predicted for this frame: the last estimate turned on by the gyro, or
  // without one the last estimate (roll changes little in a frame).
  Eigen::Quaterniond predicted = visionOrientation_;
  if (!visionDrives_) {
    const Eigen::Quaterniond gyroNow = tracker_.orientationAt(onGyroClock(t_ns));
    predicted = fusedOrientation_ && gyroAtLastFrame_
                    ? *fusedOrientation_ * (gyroAtLastFrame_->conjugate() * gyroNow)
                    : gyroNow;
  }
  const double roll = rollOf(graph::toMatx((mapFromOdometry_ * predicted).normalized()));
  if (detectDerolled(usurf_, image, camera_, roll, features::degToRad(params_.derollFrom_deg),
                     in.keypoints, in.descriptors)) {
    f.derolled_deg = features::radToDeg(roll);
  }
  f.ms.features_ms = msSince(t0);
  // The turn since the previous frame, measured on the features.
  const auto t1 = Clock::now();
  f.vision = vision_->next(in.keypoints, in.descriptors);
  f.ms.vision_ms = msSince(t1);
  if (visionDrives_) {
    // Vision measures from its reference frame (the last with features
    // enough).  When it cannot (too few matches: a featureless or blurred
    // view), the turn goes on at the last measured rate for up to
    // visionCoast_s (a camera keeps turning as it turned), then is held; the
    // frame says why.
    if (f.vision->ok) {
      visionOrientation_ = (visionReference_ * f.vision->previousFromCurrent).normalized();
      const double dt = graph::secondsBetween(visionReference_ns_, t_ns);
      if (dt > 0) {
        const Eigen::AngleAxisd turn(f.vision->previousFromCurrent);
        visionRate_ = turn.axis() * (turn.angle() / dt);
      }
      visionMeasured_ns_ = t_ns;
    } else if (visionMeasured_ns_ && previousFrame_ns &&
               graph::secondsBetween(*visionMeasured_ns_, t_ns) <= params_.visionCoast_s) {
      const double dt = graph::secondsBetween(*previousFrame_ns, t_ns);
      const Eigen::Vector3d step = visionRate_ * dt;
      if (step.norm() > 0) {
        visionOrientation_ = (visionOrientation_ *
                              Eigen::Quaterniond(Eigen::AngleAxisd(step.norm(), step.normalized())))
                                 .normalized();
      }
      f.visionCoasted = true;
    }
    if (f.vision->reference) {
      visionReference_ = visionOrientation_;
      visionReference_ns_ = t_ns;
    }
  } else {
    // The raw gyro's turn over the same interval against vision's: the
    // calibration's measure.  The orientation is the corrected readings'.
    const Eigen::Quaterniond raw = rawTracker_.orientationAt(onGyroClock(t_ns));
    // The frame after the clock's shift took in the offset's readings too:
    // its interval is not vision's.
    if (rawAtLastFrame_ && f.vision->ok && previousFrame_ns && !clockShiftedSinceFrame_) {
      calibration_.addInterval(rawAtLastFrame_->conjugate() * raw, f.vision->previousFromCurrent,
                               graph::secondsBetween(*previousFrame_ns, t_ns));
    }
    rawAtLastFrame_ = raw;
    f.gyroCalibration = calibration_.state();
    // The calibrated gyro predicts the interval's turn, vision measures it:
    // fused on SO(3), unless fusion is off (the gyro's alone).
    const Eigen::Quaterniond gyro = tracker_.orientationAt(onGyroClock(t_ns));
    if (!fusedOrientation_ || !params_.fuseVision) {
      fusedOrientation_ = gyro;
    } else {
      const Eigen::Quaterniond gyroTurn = gyroAtLastFrame_->conjugate() * gyro;
      // Vision the calibrated gyro cannot explain (the calibration skipped
      // it: parallax of a moving camera read as a turn) is not fused either.
      const bool measured = f.vision->ok && !calibration_.state().lastSkipped;
      f.fusion = fusion_.fuse(gyroTurn, measured ? &f.vision->previousFromCurrent : nullptr,
                              f.vision->sigma_deg);
      fusedOrientation_ = (*fusedOrientation_ * f.fusion->previousFromCurrent).normalized();
    }
    gyroAtLastFrame_ = gyro;
    clockShiftedSinceFrame_ = false;
    collectClockOffset(f, t_ns);  // after every lookup of this frame: a shift applies from the next
  }
  // The odometry (the gyro's, fused with vision's, or vision's alone) is in
  // its own frame; the map's is that re-anchored by the last relocalization.
  const Eigen::Quaterniond odometry = visionDrives_ ? visionOrientation_ : *fusedOrientation_;
  takeAnswer(f);
  in.cameraToWorld = graph::toMatx((mapFromOdometry_ * odometry).normalized());
  f.cameraToWorld = in.cameraToWorld;
  if (localization_.state == Localization::Tracking) {
    f.report = stage_.process(in);
    f.ms.persistence_ms = f.report.persistence_ms;
    f.ms.matching_ms = f.report.matching_ms;
    f.ms.insertion_ms = f.report.insertion_ms;
    watchTracking(f, in, odometry);
  } else {
    f.mapped = false;
    f.report.frame = f.index;
    f.report.raw = static_cast<int>(in.keypoints.size());
    if (!query_) askWhere(f, in, odometry);
  }
  f.localization = localization_;
  f.keyframes = memory_.size();
  f.place = stage_.currentPlace();
  f.places = stage_.placeCount();
  f.nodes = stage_.graph().liveNodeCount();
  f.arcs = stage_.graph().arcCount();

  f.keypoints = std::move(in.keypoints);
  applyPlan(fromOrigin_s);
  route(f);
  return result;
}

const char* localizationName(Localization l) {
  switch (l) {
    case Localization::Tracking:
      return "localized";
    case Localization::Relocalizing:
      return "relocalizing";
    case Localization::Lost:
      return "lost";
  }
  return "?";
}

std::string describe(const LocalizationState& l) {
  char certainty[32] = "";
  if (l.last) std::snprintf(certainty, sizeof certainty, "certainty %.2f", l.last->certainty);
  switch (l.state) {
    case Localization::Tracking:
      if (l.relocalizations == 0) return "localized";
      return std::string("localized (") + certainty + ", relocalized " +
             std::to_string(l.relocalizations) + (l.relocalizations == 1 ? " time)" : " times)");
    case Localization::Relocalizing:
      return "relocalizing: " + l.lostBecause;
    case Localization::Lost:
      return std::string("lost: the last answer was unknown (") + certainty + "; " +
             (l.last ? l.last->why : std::string()) + ")";
  }
  return {};
}

void Pipeline::restoreMap(
    const std::function<void(graph::ViewGraph&, place::KeyframeMemory&)>& load) {
  if (lastFrame_ns_ || memory_.size() != 0) {
    throw std::logic_error("Pipeline: a map is restored before the first frame only");
  }
  stage_.restoreGraph([&](graph::ViewGraph& g) { load(g, memory_); });
  if (memory_.size() > 0) {
    localization_.state = Localization::Relocalizing;
    localization_.lostBecause = "a saved map was loaded";
  }
}

place::Keyframe Pipeline::keyframeOf(const graph::FrameInput& in) const {
  place::Keyframe k;
  k.frame = in.frame;
  k.t_ns = in.t_ns;
  k.cameraToWorld = graph::toQuaternion(in.cameraToWorld);
  k.place = stage_.currentPlace();
  const auto n = std::min<std::size_t>(in.keypoints.size(), place::kMaxKeyframeFeatures);
  k.rays.reserve(n);
  k.laplacians.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::KeyPoint& p = in.keypoints[i];
    const cv::Vec3d r = camera_.ray(cv::Point2d(p.pt.x, p.pt.y));
    k.rays.push_back(Eigen::Vector3d(r[0], r[1], r[2]).normalized().cast<float>());
    k.laplacians.push_back(
        static_cast<std::int8_t>(p.class_id > 0 ? 1 : (p.class_id < 0 ? -1 : 0)));
  }
  k.descriptors = in.descriptors.rowRange(0, static_cast<int>(n)).clone();
  return k;
}

void Pipeline::askWhere(const PipelineFrame& f, const graph::FrameInput& in,
                        const Eigen::Quaterniond& odometry) {
  Query q;
  q.frame = f.index;
  q.answerAt = f.index + std::max(0, params_.relocalizeFrames);
  q.odometry = odometry;
  // The memory does not change while the query runs: keyframes are kept only
  // while tracking, and the answer is taken before tracking resumes.
  q.answer = std::async(std::launch::async, [memory = &memory_, query = keyframeOf(in),
                                             fx = camera_.fx, params = params_.place] {
    const auto t0 = Clock::now();
    place::PlaceEstimate e = place::recognize(*memory, query, fx, params);
    return std::make_pair(std::move(e), msSince(t0));
  });
  query_ = std::move(q);
  // A query made at once is answered within this frame (relocalizeFrames 0).
  if (params_.relocalizeFrames <= 0) takeAnswer(f);
}

void Pipeline::takeAnswer(const PipelineFrame& f) {
  if (!query_ || f.index < query_->answerAt) return;
  auto [estimate, ms] = query_->answer.get();
  const Query q = std::move(*query_);
  query_.reset();
  ++localization_.queries;
  localization_.lastQuery_ms = ms;
  localization_.answered = q.frame;
  estimate.candidates.clear();  // what each frame carries stays small
  if (estimate.known) {
    // The answer holds for the query's frame; the odometry has turned on
    // since, and that turn carries over: the map's frame from the
    // odometry's is the answer against the odometry at that frame.
    const Eigen::Quaterniond before = (mapFromOdometry_ * q.odometry).normalized();
    mapFromOdometry_ = (estimate.cameraToWorld * q.odometry.conjugate()).normalized();
    localization_.lastCorrection_deg = place::angleBetween_deg(before, estimate.cameraToWorld);
    ++localization_.relocalizations;
    localization_.state = Localization::Tracking;
    stage_.resetTracks();
    // The keyframe's place is where the camera is (a door walked back through).
    if (stage_.params().places && estimate.keyframe >= 0 && estimate.keyframe < memory_.size()) {
      stage_.enterPlace(memory_[estimate.keyframe].place, q.frame);
    }
    unfound_ = 0;
    lastFound_ = 0;
  } else if (stage_.params().places) {
    // No place known looks like this view, and the orientation went on
    // (the gyro saw the camera turn, not jump): a new place, a door walked
    // through.  It is mapped in a sub-graph of its own from the frame the
    // view was lost at, whose nodes were made in the old place's; the arcs
    // that frame made to the one before are the door's, which routes cross.
    stage_.beginPlace(q.frame);
    localization_.state = Localization::Tracking;
    localization_.lostBecause.clear();
    unfound_ = 0;
    lastFound_ = 0;
  } else {
    localization_.state = Localization::Lost;
  }
  localization_.last = std::move(estimate);
}

void Pipeline::watchTracking(PipelineFrame& f, const graph::FrameInput& in,
                             const Eigen::Quaterniond& odometry) {
  const graph::FrameReport& r = f.report;
  const int found = r.continued + r.refound;
  // A view with features, that the map has nodes in, re-finding none: the
  // orientation is not where the map thinks (the camera was moved without
  // the gyro seeing it, or the view is covered by something new).
  const bool unfound =
      r.raw >= kLostMinFeatures && r.inView >= kLostMinInView && found <= kLostFoundAtMost;
  unfound_ = unfound ? unfound_ + 1 : 0;
  const int foundBefore = lastFound_;
  const bool suddenly = unfound && foundBefore >= kLostAfterFound;
  lastFound_ = found;
  if (unfound && memory_.size() > 0 && (suddenly || unfound_ >= params_.lostAfterFrames)) {
    localization_.state = Localization::Relocalizing;
    localization_.lostBecause =
        std::to_string(r.inView) + " nodes in view, none re-found" +
        (suddenly ? " (the frame before re-found " + std::to_string(foundBefore) + ")" : "");
    askWhere(f, in, odometry);
    return;
  }
  if (!unfound && memory_.offer(keyframeOf(in))) f.keyframe = true;
}

void Pipeline::setTargetPlan(TargetPlan plan) {
  plan_ = std::move(plan);
  nextRequest_ = 0;
  pending_.reset();
}

void Pipeline::setTarget(int nodeId) {
  target_ = nodeId;
  nextRequest_ = plan_.requests().size();
  pending_.reset();
}

// The latest request due by t_s replaces what came before it; a bearing waits
// for a frame with nodes to choose from.
void Pipeline::applyPlan(double t_s) {
  const std::vector<TargetRequest>& requests = plan_.requests();
  while (nextRequest_ < requests.size() && requests[nextRequest_].at_s <= t_s + 1e-9) {
    pending_ = requests[nextRequest_++];
  }
  if (!pending_) return;
  if (!pending_->bearing) {
    target_ = pending_->node;
    pending_.reset();
    return;
  }
  const graph::Node n = stage_.nearestNode(*pending_->bearing);
  if (n == lemon::INVALID) return;
  target_ = stage_.graph().id(n);
  pending_.reset();
}

void Pipeline::route(PipelineFrame& f) {
  f.target = -1;
  f.route = {};
  f.routeDoors = 0;
  f.routeWhy.clear();
  f.routeAcrossGap = false;
  f.ms.route_ms = 0;
  const auto t0 = Clock::now();
  // Taken every frame, so that the log holds one frame's changes; a frame
  // that routes nothing leaves the tree behind them, to be built anew.
  const graph::ViewGraph::ArcChanges changes = stage_.takeArcChanges();
  const bool routed = target_ >= 0 && stage_.graph().valid(target_) &&
                      localization_.state == Localization::Tracking;
  if (!routed && (changes.everything || !changes.arcs.empty())) routeTree_.clear();
  if (target_ < 0 || !stage_.graph().valid(target_)) return;
  if (localization_.state != Localization::Tracking) {
    f.target = target_;
    f.routeWhy = "where the camera looks in the map is not known yet (" +
                 std::string(localizationName(localization_.state)) + ")";
    return;
  }
  // A target merged into another node (one point seen twice) is that node.
  target_ = stage_.graph().representative(target_);
  // An inactive target (weighting: the view kept missing it) is stood in for
  // by the active node nearest its bearing, until it is found again.
  graph::Node target = stage_.graph().nodeFromId(target_);
  if (!stage_.graph().active(target)) {
    if (standIn_ < 0 || !stage_.graph().active(stage_.graph().nodeFromId(standIn_))) {
      const graph::Node n = stage_.nearestNode(stage_.graph().bearing(target));
      standIn_ = n == lemon::INVALID ? -1 : stage_.graph().id(n);
    }
    if (standIn_ >= 0) target = stage_.graph().nodeFromId(standIn_);
  }
  f.target = stage_.graph().id(target);
  if (params_.routeTree) {
    f.route = routeTree_.find(stage_.graph(), stage_.routeSources(), target, changes);
  }
  // Searched: without the tree, and where the view is not joined to the
  // target, to say how large the view's part of the graph is.
  if (!params_.routeTree || f.route.why == graph::Route::Unreachable::NotJoined) {
    f.route = planner_.find(stage_.graph(), stage_.routeSources(), target, params_.routeAlgorithm);
  }
  f.routeAcrossGap = stage_.sourcesAcrossGap();
  for (std::size_t k = 1; k < f.route.path.size(); ++k) {
    if (stage_.placeOf(f.route.path[k - 1]) != stage_.placeOf(f.route.path[k])) ++f.routeDoors;
  }
  f.routeWhy = whyUnreachable(f.route);
  f.ms.route_ms = msSince(t0);
}

std::string Pipeline::whyUnreachable(const graph::Route& r) const {
  using Why = graph::Route::Unreachable;
  switch (r.reachable ? Why::No : r.why) {
    case Why::No:
      return {};
    case Why::NoTarget:
      return "the target is not a node of the graph";
    case Why::NothingInView: {
      const int frames = stage_.framesWithoutNodes();
      if (stage_.graph().nodeCount() == 0 || frames == 0) return "no node has been seen yet";
      return "no node in view for " + std::to_string(frames) +
             " frame(s) (a featureless view), longer than the gyro bridges (gapBridge_s " +
             fmt(stage_.params().gapBridge_s) + " s)";
    }
    case Why::NotJoined:
      return "no arcs join the view's part of the graph (" + std::to_string(r.settled) +
             " nodes) to the target's";
  }
  return {};
}

void Pipeline::setStageParam(const std::string& name, const std::string& value) {
  graph::MicrosnapshotParams p = stage_.params();
  p.set(name, value);
  stage_.setParams(p);
}

std::string graphDigest(const graph::ViewGraph& g) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a, 64 bit
  auto mix = [&](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) {
      h ^= (v >> (8 * i)) & 0xFF;
      h *= 1099511628211ull;
    }
  };
  const graph::Digraph& d = g.digraph();
  mix(static_cast<std::uint64_t>(g.nodeCount()));
  mix(static_cast<std::uint64_t>(g.arcCount()));
  for (int id = 0; id < g.nodeCount(); ++id) {
    const graph::Node n = g.nodeFromId(id);
    mix(std::bit_cast<std::uint64_t>(g.bearing(n).azimuth_rad));
    mix(std::bit_cast<std::uint64_t>(g.bearing(n).elevation_rad));
    mix(static_cast<std::uint64_t>(g.laplacian(n)));
    mix(static_cast<std::uint64_t>(g.firstFrame(n)));
    mix(static_cast<std::uint64_t>(g.observations(n)));
    mix(static_cast<std::uint64_t>(g.representative(id)));
    for (float v : g.descriptor(n)) mix(std::bit_cast<std::uint32_t>(v));
  }
  for (graph::Digraph::ArcIt a(d); a != lemon::INVALID; ++a) {
    mix(static_cast<std::uint64_t>(d.id(d.source(a))));
    mix(static_cast<std::uint64_t>(d.id(d.target(a))));
    mix(std::bit_cast<std::uint64_t>(g.rotation(a).dyaw_deg));
    mix(std::bit_cast<std::uint64_t>(g.rotation(a).dpitch_deg));
    mix(static_cast<std::uint64_t>(g.count(a)));
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

}  // namespace microsnap::app
