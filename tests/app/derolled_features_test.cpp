// Descriptors that do not turn with the camera's roll: the same place seen
// upright and rolled 30 degrees, its U-SURF features described in the view
// turned upright by the roll, match one another where U-SURF's own do not.
#include "app/pipeline/derolled_features.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/features2d.hpp>

#include "test_panorama.h"

namespace microsnap::app {
namespace {

using features::Orientation;

TEST(Derolled, RollOfReadsTheRollOfTheOrientation) {
  for (const double roll : {-170.0, -30.0, -4.0, 0.0, 12.5, 45.0, 90.0, 179.0}) {
    for (const double pitch : {-60.0, -5.0, 0.0, 30.0, 80.0}) {
      const Orientation o = Orientation::fromDegrees(37, pitch, roll);
      EXPECT_NEAR(features::radToDeg(rollOf(features::cameraToWorld(o))), roll, 1e-9)
          << "pitch " << pitch;
    }
  }
  // Looking straight down, up has no direction in the image: no roll.
  EXPECT_EQ(rollOf(features::cameraToWorld(Orientation::fromDegrees(10, 89, 30))), 0.0);
}

// Of the rolled view's keypoints, the share whose nearest descriptor in the
// upright view (ratio 0.8) is its own place there (within 2 px).
double shareRefound(double roll_deg, bool derolled) {
  const PanoramaCamera& pano = test::bundledPanorama();
  const features::PinholeCamera& camera = pano.camera();
  const Orientation upright = Orientation::fromDegrees(20, -5, 0);
  const Orientation rolled = Orientation::fromDegrees(20, -5, roll_deg);
  features::Usurf usurf(features::UsurfParams{.hessianThreshold = 1000.0, .nOctaveLayers = 2,
                                              .maxKeypoints = 300});
  std::vector<cv::KeyPoint> k0, k1;
  cv::Mat d0, d1;
  detectDerolled(usurf, pano.render(upright), camera, 0.0, 1.0, k0, d0);
  detectDerolled(usurf, pano.render(rolled), camera,
                 derolled ? rollOf(features::cameraToWorld(rolled)) : 0.0, 1e-3, k1, d1);
  EXPECT_GT(k1.size(), 100U);
  // Where each pixel of the rolled view is in the upright one.
  const cv::Matx33d toUpright = features::rotationHomography(camera, rolled, upright);
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(d1, d0, knn, 2);
  int right = 0;
  for (const auto& m : knn) {
    if (m.size() < 2 || m[0].distance > 0.8f * m[1].distance) continue;
    const cv::Point2f p = k1[static_cast<std::size_t>(m[0].queryIdx)].pt;
    const cv::Vec3d q = toUpright * cv::Vec3d(p.x, p.y, 1.0);
    const cv::Point2f there(static_cast<float>(q[0] / q[2]), static_cast<float>(q[1] / q[2]));
    right += cv::norm(there - k0[static_cast<std::size_t>(m[0].trainIdx)].pt) < 2.0 ? 1 : 0;
  }
  return static_cast<double>(right) / static_cast<double>(k1.size());
}

TEST(Derolled, ARolledViewIsReFoundOnlyWhenDescribedUpright) {
  const double as_seen = shareRefound(30.0, false);
  const double upright = shareRefound(30.0, true);
  std::printf("[ figure   ] rolled 30 deg: %.0f%% of keypoints re-found as seen, %.0f%% upright\n",
              100 * as_seen, 100 * upright);
  EXPECT_GT(upright, 0.7);
  EXPECT_GT(upright, 3.0 * as_seen);
  // Rolled by nothing, turning changes nothing: the image is used as it is.
  EXPECT_GT(shareRefound(0.0, true), 0.6);
}

TEST(Derolled, KeypointsLieInTheImageWithTheirWholeWindow) {
  const PanoramaCamera& pano = test::bundledPanorama();
  features::Usurf usurf;
  std::vector<cv::KeyPoint> k;
  cv::Mat d;
  detectDerolled(usurf, pano.render(Orientation::fromDegrees(0, -5, 45)), pano.camera(),
                 features::degToRad(45), 0.01, k, d);
  ASSERT_FALSE(k.empty());
  EXPECT_EQ(d.rows, static_cast<int>(k.size()));
  EXPECT_EQ(d.type(), CV_32F);
  for (const cv::KeyPoint& p : k) {
    EXPECT_GE(p.pt.x, 0);
    EXPECT_GE(p.pt.y, 0);
    EXPECT_LE(p.pt.x, pano.camera().width - 1);
    EXPECT_LE(p.pt.y, pano.camera().height - 1);
  }
}

}  // namespace
}  // namespace microsnap::app
