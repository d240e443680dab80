// The world of a headless script, stepped frame by frame: the camera's true
// motion inside the panorama, what its simulated gyro reads, and which frames
// the link loses.  `microsnap headless` and `microsnap-send --script` both
// step it, so a live run of a script is handed exactly what headless sees.
#pragma once

#include <optional>
#include <random>
#include <vector>

#include "app/simulation/motion.h"
#include "app/simulation/panorama_camera.h"
#include "app/simulation/script.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

class ScriptedCamera {
 public:
  // Loads the script's panorama: std::runtime_error naming it when unreadable.
  explicit ScriptedCamera(const HeadlessScript& script);

  struct Step {
    int k = 0;                            // frame number on the script's clock
    double t_s = 0;                       // k / fps
    std::vector<graph::GyroSample> gyro;  // readings in (previous step, t_s]
    bool dropped = false;                 // the link lost this frame (never frame 0)
  };
  // The next frame time; nullopt after the last.
  std::optional<Step> next();
  // Back to frame 0 with the seeds' first draws, as constructed (the panorama stays loaded).
  void restart();

  // The view at t_s: the panorama, or flat grey while the script says the
  // view is featureless.
  [[nodiscard]] cv::Mat render(double t_s) const {
    if (script_.isFeatureless(t_s)) return cv::Mat(camera_.height, camera_.width, CV_8UC1, 128);
    const int place = script_.placeAt(t_s);
    cv::Mat view = panos_[static_cast<std::size_t>(place)].render(
        inPanorama(motion_.orientationAt(t_s), place), motion_.positionAt_m(t_s),
        script_.roomRadius_m);
    paintPersons(view, t_s);
    return view;
  }
  [[nodiscard]] const features::PinholeCamera& camera() const { return camera_; }
  [[nodiscard]] const MotionProfile& motion() const { return motion_; }
  [[nodiscard]] const features::Orientation& start() const { return start_; }
  [[nodiscard]] int frames() const { return frames_; }
  [[nodiscard]] const HeadlessScript& script() const { return script_; }

 private:
  // The script's persons in view at t_s, each its own texture (seeded by its line).
  void paintPersons(cv::Mat& view, double t_s) const;
  // A world orientation as the place's panorama sees it (turned by its yaw offset).
  [[nodiscard]] features::Orientation inPanorama(features::Orientation o, int place) const {
    if (!script_.places.empty()) {
      o.yaw_rad -=
          features::degToRad(script_.places[static_cast<std::size_t>(place)].yawOffset_deg);
    }
    return o;
  }

  HeadlessScript script_;
  std::vector<cv::Mat> personTextures_;
  features::PinholeCamera camera_;
  std::vector<PanoramaCamera> panos_;  // by place (one without places)
  features::Orientation start_;
  MotionProfile motion_;
  std::mt19937_64 gyroRng_, dropRng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  int frames_;
  int k_ = 0;
  double lastGyro_s_ = 0;
};

}  // namespace microsnap::app
