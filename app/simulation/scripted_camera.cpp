#include "app/simulation/scripted_camera.h"

#include <cmath>

namespace microsnap::app {

ScriptedCamera::ScriptedCamera(const HeadlessScript& script)
    : script_(script),
      camera_(
          features::PinholeCamera::fromHorizontalFov(script.width, script.height, script.hfov_deg)),
      pano_(PanoramaCamera::load(script.panorama, camera_)),
      start_(features::Orientation::fromDegrees(script.startYaw_deg, script.startPitch_deg,
                                                script.startRoll_deg)),
      motion_(start_, script.motion, script.kidnaps),
      frames_(static_cast<int>(std::floor(motion_.duration_s() * script.fps + 1e-9)) + 1) {
  restart();
}

void ScriptedCamera::restart() {
  gyroRng_.seed(script_.seed * 2654435761u + 1);
  dropRng_.seed(script_.seed + 99);
  unit_.reset();
  k_ = 0;
  lastGyro_s_ = 0;
}

std::optional<ScriptedCamera::Step> ScriptedCamera::next() {
  if (k_ >= frames_) return std::nullopt;
  Step s;
  s.k = k_++;
  s.t_s = s.k / script_.fps;
  // The gyro keeps streaming whether or not the frame gets through.
  if (script_.gyro.rate_hz > 0) s.gyro = simulateGyro(motion_, script_.gyro, lastGyro_s_, s.t_s, gyroRng_);
  lastGyro_s_ = s.t_s;
  s.dropped = s.k > 0 && unit_(dropRng_) < script_.frameDropProbability;
  return s;
}

}  // namespace microsnap::app
