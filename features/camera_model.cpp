#include "camera_model.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace microsnap::features {

Orientation Orientation::fromDegrees(double yaw_deg, double pitch_deg, double roll_deg) {
  return {degToRad(yaw_deg), degToRad(pitch_deg), degToRad(roll_deg)};
}

cv::Matx33d cameraToWorld(const Orientation& o) {
  const double cy = std::cos(o.yaw_rad), sy = std::sin(o.yaw_rad);
  const double cp = std::cos(o.pitch_rad), sp = std::sin(o.pitch_rad);
  const double cr = std::cos(o.roll_rad), sr = std::sin(o.roll_rad);
  const cv::Matx33d yaw(cy, 0, sy, 0, 1, 0, -sy, 0, cy);
  const cv::Matx33d pitch(1, 0, 0, 0, cp, -sp, 0, sp, cp);
  const cv::Matx33d roll(cr, -sr, 0, sr, cr, 0, 0, 0, 1);
  return yaw * pitch * roll;
}

cv::Vec3d directionOf(const Bearing& b) {
  const double ce = std::cos(b.elevation_rad);
  return {ce * std::sin(b.azimuth_rad), -std::sin(b.elevation_rad), ce * std::cos(b.azimuth_rad)};
}

Bearing bearingOf(const cv::Vec3d& d) {
  const double horizontal = std::hypot(d[0], d[2]);
  return {std::atan2(d[0], d[2]), std::atan2(-d[1], horizontal)};
}

PinholeCamera PinholeCamera::fromHorizontalFov(int width, int height, double hfov_deg) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("PinholeCamera: image size must be positive, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) {
    throw std::invalid_argument("PinholeCamera: horizontal FOV must be in (0, 180) degrees, got " +
                                std::to_string(hfov_deg));
  }
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * degToRad(hfov_deg));
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

cv::Matx33d PinholeCamera::K() const {
  return {fx, 0, cx, 0, fy, cy, 0, 0, 1};
}

double PinholeCamera::verticalFov_deg() const {
  return radToDeg(2.0 * std::atan(0.5 * height / fy));
}

cv::Vec3d PinholeCamera::ray(const cv::Point2d& p) const {
  return cv::normalize(cv::Vec3d((p.x - cx) / fx, (p.y - cy) / fy, 1.0));
}

std::optional<cv::Point2d> PinholeCamera::project(const cv::Vec3d& d) const {
  if (!(d[2] > 1e-12)) return std::nullopt;
  return cv::Point2d(cx + fx * d[0] / d[2], cy + fy * d[1] / d[2]);
}

bool PinholeCamera::contains(const cv::Point2d& p) const {
  return p.x >= -0.5 && p.y >= -0.5 && p.x < width - 0.5 && p.y < height - 0.5;
}

Bearing PinholeCamera::bearingAt(const cv::Point2d& pixel, const Orientation& o) const {
  return bearingOf(cameraToWorld(o) * ray(pixel));
}

std::optional<cv::Point2d> PinholeCamera::pixelOf(const Bearing& b, const Orientation& o) const {
  return project(cameraToWorld(o).t() * directionOf(b));
}

cv::Matx33d rotationHomography(const PinholeCamera& camera, const Orientation& from,
                               const Orientation& to) {
  return camera.K() * cameraToWorld(to).t() * cameraToWorld(from) * camera.K().inv();
}

}  // namespace microsnap::features
