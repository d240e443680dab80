#include "app/simulation/panorama_camera.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace microsnap::app {

using features::Bearing;
using features::kPi;

PanoramaCamera::PanoramaCamera(const cv::Mat& panorama, const features::PinholeCamera& camera)
    : camera_(camera) {
  if (panorama.empty() || panorama.depth() != CV_8U ||
      (panorama.channels() != 1 && panorama.channels() != 3)) {
    throw std::invalid_argument("PanoramaCamera: expected an 8-bit gray or colour image, got " +
                                cv::typeToString(panorama.type()));
  }
  const double aspect = static_cast<double>(panorama.cols) / panorama.rows;
  if (std::abs(aspect - 2.0) > 0.02 || panorama.rows < 8) {
    throw std::invalid_argument(
        "PanoramaCamera: an equirectangular panorama is twice as wide as "
        "tall; got " +
        std::to_string(panorama.cols) + "x" + std::to_string(panorama.rows));
  }
  if (panorama.channels() == 3) {
    cv::cvtColor(panorama, panorama_, cv::COLOR_BGR2GRAY);
  } else {
    panorama_ = panorama.clone();
  }
  rays_.create(camera_.height, camera_.width, CV_32FC3);
  for (int y = 0; y < camera_.height; ++y) {
    auto* row = rays_.ptr<cv::Vec3f>(y);
    for (int x = 0; x < camera_.width; ++x) row[x] = camera_.ray(cv::Point2d(x, y));
  }
}

PanoramaCamera PanoramaCamera::load(const std::string& path,
                                    const features::PinholeCamera& camera) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) {
    throw std::runtime_error("cannot read panorama image '" + path +
                             "' (missing, unreadable or not an image)");
  }
  try {
    return PanoramaCamera(image, camera);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("'" + path + "': " + e.what());
  }
}

cv::Point2d PanoramaCamera::panoramaPixelOf(const Bearing& b) const {
  const double u = (b.azimuth_rad / (2.0 * kPi) + 0.5) * panorama_.cols - 0.5;
  const double v = (0.5 - b.elevation_rad / kPi) * panorama_.rows - 0.5;
  return {u, v};
}

cv::Mat PanoramaCamera::render(const features::Orientation& o) const {
  const cv::Matx33f r = cameraToWorld(o);
  cv::Mat mapX(camera_.height, camera_.width, CV_32FC1);
  cv::Mat mapY(camera_.height, camera_.width, CV_32FC1);
  const float w = static_cast<float>(panorama_.cols);
  const float h = static_cast<float>(panorama_.rows);
  const float maxV = h - 1.0f;
  const float twoPi = static_cast<float>(2.0 * kPi);
  const float pi = static_cast<float>(kPi);
  for (int y = 0; y < camera_.height; ++y) {
    const auto* ray = rays_.ptr<cv::Vec3f>(y);
    float* mx = mapX.ptr<float>(y);
    float* my = mapY.ptr<float>(y);
    for (int x = 0; x < camera_.width; ++x) {
      const cv::Vec3f d = r * ray[x];
      const float azimuth = std::atan2(d[0], d[2]);
      const float elevation = std::atan2(-d[1], std::hypot(d[0], d[2]));
      mx[x] = (azimuth / twoPi + 0.5f) * w - 0.5f;
      my[x] = std::clamp((0.5f - elevation / pi) * h - 0.5f, 0.0f, maxV);
    }
  }
  cv::Mat view;
  // Horizontal wrap is what BORDER_WRAP does; rows never leave the image.
  cv::remap(panorama_, view, mapX, mapY, cv::INTER_LINEAR, cv::BORDER_WRAP);
  return view;
}

Bearing PanoramaCamera::pointSeen(const cv::Vec3d& position_m, const cv::Vec3d& d,
                                  double radius_m) {
  // |p + s d| = R with |d| = 1: s = -p.d + sqrt((p.d)^2 - |p|^2 + R^2), the
  // positive root while p is inside the sphere.
  const cv::Vec3d u = d / cv::norm(d);
  const double pd = position_m.dot(u);
  const double s = -pd + std::sqrt(pd * pd - position_m.dot(position_m) + radius_m * radius_m);
  return features::bearingOf(position_m + s * u);
}

cv::Mat PanoramaCamera::render(const features::Orientation& o, const cv::Vec3d& position_m,
                               double radius_m) const {
  if (position_m == cv::Vec3d(0, 0, 0)) return render(o);
  if (!(radius_m > 0) || !(cv::norm(position_m) < radius_m)) {
    throw std::invalid_argument("PanoramaCamera: the camera must be inside the panorama's sphere");
  }
  const cv::Matx33d r = cameraToWorld(o);
  cv::Mat mapX(camera_.height, camera_.width, CV_32FC1);
  cv::Mat mapY(camera_.height, camera_.width, CV_32FC1);
  const double maxV = panorama_.rows - 1.0;
  for (int y = 0; y < camera_.height; ++y) {
    const auto* ray = rays_.ptr<cv::Vec3f>(y);
    float* mx = mapX.ptr<float>(y);
    float* my = mapY.ptr<float>(y);
    for (int x = 0; x < camera_.width; ++x) {
      const cv::Point2d at =
          panoramaPixelOf(pointSeen(position_m, r * cv::Vec3d(ray[x]), radius_m));
      mx[x] = static_cast<float>(at.x);
      my[x] = static_cast<float>(std::clamp(at.y, 0.0, maxV));
    }
  }
  cv::Mat view;
  cv::remap(panorama_, view, mapX, mapY, cv::INTER_LINEAR, cv::BORDER_WRAP);
  return view;
}

}  // namespace microsnap::app
