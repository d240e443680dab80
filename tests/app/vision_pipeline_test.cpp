// A stream without a gyroscope: the pipeline takes the orientation from
// vision, frame to frame, and it follows the true turn of the camera; a frame
// with nothing to match holds the orientation and says why.
#include <gtest/gtest.h>

#include "app/pipeline/pipeline.h"
#include "test_panorama.h"

namespace microsnap::app {
namespace {

double angleDeg(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d r = a.t() * b;
  const double c = std::clamp((r(0, 0) + r(1, 1) + r(2, 2) - 1.0) / 2.0, -1.0, 1.0);
  return features::radToDeg(std::acos(c));
}

TEST(VisionPipeline, WithoutAGyroTheOrientationFollowsTheTurn) {
  const PanoramaCamera& pano = test::bundledPanorama();
  const features::Orientation start = features::Orientation::fromDegrees(10, -5, 0);
  StreamOrigin origin;
  origin.origin_ns = 0;
  origin.start = graph::toQuaternion(start);
  origin.frameRate_hz = 24;
  origin.gyroRate_hz = 0;  // no gyroscope
  Pipeline p(pano.camera(), PipelineParams{}, origin);
  ASSERT_TRUE(p.visionOrientation());
  double worst = 0;
  for (int k = 0; k < 40; ++k) {
    // 1.5 deg of yaw and 0.4 of pitch a frame, and a little roll.
    const features::Orientation truth =
        features::Orientation::fromDegrees(10 + 1.5 * k, -5 + 0.4 * k, 0.1 * k);
    auto r = p.process(pano.render(truth), k * 41'666'667LL);
    ASSERT_TRUE(r) << r.cause;
    if (k == 0) {
      ASSERT_TRUE(r->vision);
      EXPECT_FALSE(r->vision->ok);
      EXPECT_EQ(r->vision->why, "first frame");
      continue;
    }
    ASSERT_TRUE(r->vision && r->vision->ok) << "frame " << k << ": " << r->vision->why;
    EXPECT_GT(r->vision->inliers, 50) << "frame " << k;
    worst = std::max(worst, angleDeg(r->cameraToWorld, features::cameraToWorld(truth)));
  }
  EXPECT_LT(worst, 0.3) << "after 58 deg of yaw, 16 of pitch and 4 of roll";
  // A blank frame: nothing to match, the orientation held.
  const cv::Mat blank(pano.camera().height, pano.camera().width, CV_8UC1, cv::Scalar(128));
  auto before = p.process(pano.render(features::Orientation::fromDegrees(71, 11, 4)),
                                41 * 41'666'667LL);
  ASSERT_TRUE(before && before->vision->ok);
  auto held = p.process(blank, 42 * 41'666'667LL);
  ASSERT_TRUE(held && held->vision);
  EXPECT_FALSE(held->vision->ok);
  EXPECT_EQ(held->vision->why, "no features in this frame");
  EXPECT_EQ(angleDeg(held->cameraToWorld, before->cameraToWorld), 0.0);
  // The view comes back, turned on: measured from the last frame with features.
  const features::Orientation back = features::Orientation::fromDegrees(73, 11.5, 4);
  auto after = p.process(pano.render(back), 43 * 41'666'667LL);
  ASSERT_TRUE(after && after->vision);
  EXPECT_TRUE(after->vision->ok) << after->vision->why;
  EXPECT_LT(angleDeg(after->cameraToWorld, features::cameraToWorld(back)), 0.3);
}

TEST(VisionPipeline, WithAGyroVisionMeasuresButTheGyroDrives) {
  const PanoramaCamera& pano = test::bundledPanorama();
  StreamOrigin origin;
  origin.frameRate_hz = 24;
  origin.gyroRate_hz = 200;
  Pipeline p(pano.camera(), PipelineParams{}, origin);
  EXPECT_FALSE(p.visionOrientation());
  auto r = p.process(pano.render({}), 0);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->vision) << "vision measures the turn, to calibrate the gyro";
  ASSERT_TRUE(r->gyroCalibration);
  EXPECT_FALSE(r->gyroCalibration->applied) << "not before it has measured enough";
}

}  // namespace
}  // namespace microsnap::app
