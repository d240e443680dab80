// Geometry shared by everything that turns image positions into directions:
// bearings, camera orientations and the pinhole model.
//
// Frames: the camera looks along +z with x to the right and y down (OpenCV).
// The world frame is the camera frame at yaw = pitch = roll = 0.  A bearing's
// azimuth grows to the right (clockwise seen from above), its elevation
// upwards.  Yaw turns the camera right, pitch tilts it up, roll turns the
// image clockwise as seen by the viewer (the camera's right side goes down).
#pragma once

#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>
#include <optional>

namespace microsnap::features {

struct Bearing {
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
};

struct Orientation {
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
  static Orientation fromDegrees(double yaw_deg, double pitch_deg, double roll_deg = 0.0);
};

inline constexpr double kPi = 3.14159265358979323846;
inline double degToRad(double deg) {
  return deg * kPi / 180.0;
}
inline double radToDeg(double rad) {
  return rad * 180.0 / kPi;
}

// Rotation from camera to world coordinates: R = Ry(yaw) * Rx(pitch) * Rz(roll).
cv::Matx33d cameraToWorld(const Orientation& o);

// Unit world direction of a bearing, and back (azimuth in (-pi, pi]).
cv::Vec3d directionOf(const Bearing& b);
Bearing bearingOf(const cv::Vec3d& direction);

// Ideal pinhole camera without distortion; pixel (0, 0) is the centre of the
// top-left pixel, as in OpenCV.
struct PinholeCamera {
  int width = 640;
  int height = 480;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;

  // Square pixels, principal point at the image centre.  Throws
  // std::invalid_argument for a non-positive size or a FOV outside (0, 180).
  static PinholeCamera fromHorizontalFov(int width, int height, double hfov_deg);

  [[nodiscard]] cv::Matx33d K() const;
  [[nodiscard]] double verticalFov_deg() const;
  // Unit ray in camera coordinates through a pixel.
  [[nodiscard]] cv::Vec3d ray(const cv::Point2d& pixel) const;
  // Pixel of a camera-frame direction; nullopt when it points behind the camera.
  [[nodiscard]] std::optional<cv::Point2d> project(const cv::Vec3d& cameraDirection) const;
  [[nodiscard]] bool contains(const cv::Point2d& pixel) const;

  // World bearing of a pixel seen from a camera with orientation `o`, and the
  // pixel of a bearing (nullopt behind the camera; it may lie off the image).
  [[nodiscard]] Bearing bearingAt(const cv::Point2d& pixel, const Orientation& o) const;
  [[nodiscard]] std::optional<cv::Point2d> pixelOf(const Bearing& b, const Orientation& o) const;
};

// The homography of a pure rotation, mapping pixels of view `from` to pixels of
// view `to`: H = K * R_to^T * R_from * K^-1.
cv::Matx33d rotationHomography(const PinholeCamera& camera, const Orientation& from,
                               const Orientation& to);

}  // namespace microsnap::features
