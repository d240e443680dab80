// The virtual camera's motion over time, from a script's segments, and the
// gyroscope that would measure it.
#pragma once

#include <opencv2/core/matx.hpp>
#include <random>
#include <vector>

#include "app/simulation/script.h"
#include "features/camera_model.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

// Orientation as a function of time: yaw, pitch and roll follow the segments
// one after another from the start orientation (yaw unwrapped, may pass 360
// degrees).
class MotionProfile {
 public:
  // Kidnaps (in time order) put the camera at their orientation at once,
  // from their time on; the motion goes on from there.
  MotionProfile(const features::Orientation& start, std::vector<MotionSegment> segments,
                const std::vector<Kidnap>& kidnaps = {});

  [[nodiscard]] double duration_s() const;
  // Clamped to [0, duration]: before the start the start, after the end the end.
  [[nodiscard]] features::Orientation orientationAt(double t_s) const;
  // Angular velocity in the camera frame (x right, y down, z forward), rad/s:
  // R(t + dt) = R(t) * exp([w]x dt) for R = features::cameraToWorld.
  [[nodiscard]] Eigen::Vector3d bodyRate_rad_s(double t_s) const;
  // Where the camera's centre is, metres from where it started, in the world
  // frame (x right, y down, z forward at yaw 0): `move` segments go there in
  // a straight line at a constant speed.
  [[nodiscard]] cv::Vec3d positionAt_m(double t_s) const;
  // Total yaw turned since the start (signed, unwrapped), degrees.
  [[nodiscard]] double yawTurned_deg(double t_s) const;

 private:
  features::Orientation start_;
  std::vector<MotionSegment> segments_;
  std::vector<double> segmentStart_s_;  // start time of each segment
  std::vector<double> yawAtStart_deg_, pitchAtStart_deg_, rollAtStart_deg_;
  std::vector<cv::Vec3d> positionAtStart_m_;
  struct Jump {
    double at_s = 0, yaw_deg = 0, pitch_deg = 0, roll_deg = 0;  // added from at_s on
  };
  std::vector<Jump> jumps_;
  [[nodiscard]] features::Orientation segmentsAt(double t_s) const;  // without the jumps
};

// Gyro readings of `motion` for times in (t0_s, t1_s], at the model's rate on
// a fixed grid (k / rate_hz), with scale, bias, white noise and drops from
// `rng`.  Timestamps in ns.
std::vector<graph::GyroSample> simulateGyro(const MotionProfile& motion, const GyroModel& model,
                                            double t0_s, double t1_s, std::mt19937_64& rng);

}  // namespace microsnap::app
