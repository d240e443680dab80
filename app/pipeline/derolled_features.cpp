#include "app/pipeline/derolled_features.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace microsnap::app {

double rollOf(const cv::Matx33d& cameraToWorld) {
  // World up is -y (elevation grows upwards).  In the camera of R = Y P Rz(r)
  // it is Rz(r)^T (0, -cos p, -sin p): (-sin r cos p, -cos r cos p, .).
  const cv::Vec3d up = cameraToWorld.t() * cv::Vec3d(0, -1, 0);
  if (std::hypot(up[0], up[1]) < 0.1) return 0.0;
  return std::atan2(-up[0], -up[1]);
}

bool detectDerolled(features::Usurf& usurf, const cv::Mat& image,
                    const features::PinholeCamera& camera, double roll_rad, double minRoll_rad,
                    std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  if (!(std::abs(roll_rad) >= minRoll_rad) || !(minRoll_rad < features::kPi) || image.empty()) {
    usurf.detectAndCompute(image, cv::noArray(), keypoints, descriptors);
    return false;
  }
  // A ray d of the unrolled camera is Rz(r)^T d in the rolled one, so the
  // unrolled view's pixel p shows the image's pixel K Rz(r)^T K^-1 p.
  const double c = std::cos(roll_rad), s = std::sin(roll_rad);
  const cv::Matx33d rollT(c, s, 0, -s, c, 0, 0, 0, 1);
  const cv::Matx33d toImage = camera.K() * rollT * camera.K().inv();
  cv::Mat unrolled;
  cv::warpPerspective(image, unrolled, cv::Mat(toImage), image.size(),
                      cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
  std::vector<cv::KeyPoint> found;
  cv::Mat described;
  usurf.detectAndCompute(unrolled, cv::noArray(), found, described);
  auto inImage = [&](double x, double y) {
    const cv::Vec3d q = toImage * cv::Vec3d(x, y, 1.0);
    if (!(q[2] > 0)) return false;
    const double u = q[0] / q[2], v = q[1] / q[2];
    return u >= 0 && v >= 0 && u <= image.cols - 1 && v <= image.rows - 1;
  };
  keypoints.clear();
  std::vector<int> kept;
  for (int i = 0; i < static_cast<int>(found.size()); ++i) {
    const cv::KeyPoint& k = found[static_cast<std::size_t>(i)];
    // The descriptor's window is 20 s square (s = 1.2 L / 9): its corners lie
    // within 14.2 s, under 2 L, of the keypoint.
    const double r = 2.0 * k.size;
    const double x = k.pt.x, y = k.pt.y;
    if (!(inImage(x - r, y - r) && inImage(x + r, y - r) && inImage(x - r, y + r) &&
          inImage(x + r, y + r))) {
      continue;
    }
    const cv::Vec3d q = toImage * cv::Vec3d(x, y, 1.0);
    cv::KeyPoint mapped = k;
    mapped.pt = cv::Point2f(static_cast<float>(q[0] / q[2]), static_cast<float>(q[1] / q[2]));
    keypoints.push_back(mapped);
    kept.push_back(i);
  }
  descriptors.create(static_cast<int>(kept.size()), described.cols > 0 ? described.cols : 64,
                     CV_32F);
  for (std::size_t j = 0; j < kept.size(); ++j) {
    described.row(kept[j]).copyTo(descriptors.row(static_cast<int>(j)));
  }
  return true;
}

}  // namespace microsnap::app
