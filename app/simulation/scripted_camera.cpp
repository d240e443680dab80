#include "app/simulation/scripted_camera.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace microsnap::app {

ScriptedCamera::ScriptedCamera(const HeadlessScript& script)
    : script_(script),
      camera_(
          features::PinholeCamera::fromHorizontalFov(script.width, script.height, script.hfov_deg)),
      start_(features::Orientation::fromDegrees(script.startYaw_deg, script.startPitch_deg,
                                                script.startRoll_deg)),
      motion_(start_, script.motion, script.kidnaps),
      frames_(static_cast<int>(std::floor(motion_.duration_s() * script.fps + 1e-9)) + 1) {
  if (script.places.empty()) {
    panos_.push_back(PanoramaCamera::load(script.panorama, camera_));
  } else {
    for (const HeadlessScript::Place& p : script.places) {
      panos_.push_back(PanoramaCamera::load(p.panorama, camera_));
    }
  }
  // One walks through a door facing it: the camera's heading at a passage
  // must be within kDoorWidth_deg of the door's azimuth.
  constexpr double kDoorWidth_deg = 45.0;
  for (const HeadlessScript::Passage& p : script.passages) {
    double off =
        features::radToDeg(motion_.orientationAt(p.at_s).yaw_rad) - script.doorAzimuth_deg(p);
    off -= 360.0 * std::floor((off + 180.0) / 360.0);
    if (std::abs(off) > kDoorWidth_deg) {
      const HeadlessScript::Place& from = script.places[static_cast<std::size_t>(p.from)];
      std::ostringstream what;
      what << "enter: at " << p.at_s << " s the camera looks " << std::abs(off)
           << " degrees away from the door of '" << from.name << "' (its heading is "
           << features::radToDeg(motion_.orientationAt(p.at_s).yaw_rad) << ", the door's "
           << script.doorAzimuth_deg(p) << " in the world); it must face the door (within "
           << kDoorWidth_deg << " degrees)";
      throw ScriptError(script.path, p.line, what.str());
    }
  }
  // Blobs of every size, as clothing and a face give: noise blurred at two
  // scales, stretched to the full range.
  for (const HeadlessScript::Person& p : script.persons) {
    cv::RNG rng(static_cast<std::uint64_t>(p.line) * 7919u + script.seed);
    cv::Mat fine(256, 128, CV_32F), coarse(256, 128, CV_32F);
    rng.fill(fine, cv::RNG::UNIFORM, 0.0, 1.0);
    rng.fill(coarse, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::GaussianBlur(fine, fine, cv::Size(), 2.0);
    cv::GaussianBlur(coarse, coarse, cv::Size(), 6.0);
    cv::Mat texture;
    cv::normalize(fine + 2.0 * coarse, texture, 0, 255, cv::NORM_MINMAX, CV_8U);
    personTextures_.push_back(texture);
  }
  restart();
}

void ScriptedCamera::paintPersons(cv::Mat& view, double t_s) const {
  if (script_.persons.empty()) return;
  const cv::Matx33d toWorld = features::cameraToWorld(motion_.orientationAt(t_s));
  const cv::Matx33d toCamera = toWorld.t();
  for (std::size_t k = 0; k < script_.persons.size(); ++k) {
    const HeadlessScript::Person& p = script_.persons[k];
    if (!(t_s >= p.from_s && t_s < p.to_s)) continue;
    const double centre = p.azimuth_deg + p.speed_deg_s * (t_s - p.from_s);
    // Where its outline falls in the image: the box that bounds it.
    double x0 = view.cols, y0 = view.rows, x1 = -1, y1 = -1;
    for (int i = 0; i <= 16; ++i) {
      for (int j = 0; j <= 16; ++j) {
        const double az = centre + p.width_deg * (i / 16.0 - 0.5);
        const double el = p.elevation_deg + p.height_deg * (j / 16.0 - 0.5);
        const features::Bearing b{features::degToRad(az), features::degToRad(el)};
        const auto px = camera_.project(toCamera * features::directionOf(b));
        if (!px) continue;
        x0 = std::min(x0, px->x);
        y0 = std::min(y0, px->y);
        x1 = std::max(x1, px->x);
        y1 = std::max(y1, px->y);
      }
    }
    const int c0 = std::max(0, static_cast<int>(std::floor(x0)) - 1);
    const int r0 = std::max(0, static_cast<int>(std::floor(y0)) - 1);
    const int c1 = std::min(view.cols - 1, static_cast<int>(std::ceil(x1)) + 1);
    const int r1 = std::min(view.rows - 1, static_cast<int>(std::ceil(y1)) + 1);
    const cv::Mat& texture = personTextures_[k];
    for (int r = r0; r <= r1; ++r) {
      auto* row = view.ptr<std::uint8_t>(r);
      for (int c = c0; c <= c1; ++c) {
        const features::Bearing b = features::bearingOf(toWorld * camera_.ray(cv::Point2d(c, r)));
        if (!p.covers(b, t_s)) continue;
        double dy = features::radToDeg(b.azimuth_rad) - (centre - 0.5 * p.width_deg);
        dy -= 360.0 * std::floor(dy / 360.0);
        const double v =
            (p.elevation_deg + 0.5 * p.height_deg - features::radToDeg(b.elevation_rad)) /
            p.height_deg;
        const int tx =
            std::clamp(static_cast<int>(dy / p.width_deg * texture.cols), 0, texture.cols - 1);
        const int ty = std::clamp(static_cast<int>(v * texture.rows), 0, texture.rows - 1);
        row[c] = texture.at<std::uint8_t>(ty, tx);
      }
    }
  }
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
