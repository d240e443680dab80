// A stream without a gyroscope: the pipeline takes the orientation from
// vision, frame to frame, and it follows the true turn of the camera; a frame
// with nothing to match says why, and the turn goes on at the rate vision
// measured last (for visionCoast_s, then the orientation is held).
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
  cv::Matx33d lastInLoop;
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
    lastInLoop = r->cameraToWorld;
  }
  EXPECT_LT(worst, 0.3) << "after 58 deg of yaw, 16 of pitch and 4 of roll";
  // A blank frame: nothing to match; the turn goes on at the last rate.  The
  // frame before it was measured over two frame intervals (from frame 39), the
  // blank one coasts over one: half that turn.
  const cv::Mat blank(pano.camera().height, pano.camera().width, CV_8UC1, cv::Scalar(128));
  auto before = p.process(pano.render(features::Orientation::fromDegrees(71, 11, 4)),
                                41 * 41'666'667LL);
  ASSERT_TRUE(before && before->vision->ok);
  auto held = p.process(blank, 42 * 41'666'667LL);
  ASSERT_TRUE(held && held->vision);
  EXPECT_FALSE(held->vision->ok);
  EXPECT_EQ(held->vision->why, "no features in this frame");
  EXPECT_TRUE(held->visionCoasted);
  const double measured = angleDeg(lastInLoop, before->cameraToWorld);
  EXPECT_GT(measured, 2.0);
  EXPECT_NEAR(angleDeg(before->cameraToWorld, held->cameraToWorld), measured / 2, 1e-3);
  // The view comes back, turned on: measured from the last frame with features.
  const features::Orientation back = features::Orientation::fromDegrees(73, 11.5, 4);
  auto after = p.process(pano.render(back), 43 * 41'666'667LL);
  ASSERT_TRUE(after && after->vision);
  EXPECT_TRUE(after->vision->ok) << after->vision->why;
  EXPECT_LT(angleDeg(after->cameraToWorld, features::cameraToWorld(back)), 0.3);
}

// visionCoast_s bounds the coasting: 0.1 s at 24 frames/s carries the turn over
// two blank frames after the last measured one, then holds it; 0 holds at once.
TEST(VisionPipeline, CoastingEndsAfterVisionCoastSeconds) {
  const PanoramaCamera& pano = test::bundledPanorama();
  const cv::Mat blank(pano.camera().height, pano.camera().width, CV_8UC1, cv::Scalar(128));
  StreamOrigin origin;
  origin.frameRate_hz = 24;
  for (const double coast : {0.1, 0.0}) {
    PipelineParams params;
    params.visionCoast_s = coast;
    Pipeline p(pano.camera(), params, origin);
    for (int k = 0; k < 2; ++k) {
      auto r = p.process(pano.render(features::Orientation::fromDegrees(2.0 * k, 0)),
                         k * 41'666'667LL);
      ASSERT_TRUE(r) << r.cause;
    }
    std::vector<bool> coasted;
    std::vector<double> step;
    cv::Matx33d last = features::cameraToWorld(features::Orientation::fromDegrees(2, 0));
    for (int k = 2; k < 6; ++k) {
      auto r = p.process(blank, k * 41'666'667LL);
      ASSERT_TRUE(r && r->vision) << r.cause;
      coasted.push_back(r->visionCoasted);
      step.push_back(angleDeg(last, r->cameraToWorld));
      last = r->cameraToWorld;
    }
    SCOPED_TRACE(coast);
    const std::vector<bool> want =
        coast > 0 ? std::vector<bool>{true, true, false, false} : std::vector<bool>(4, false);
    EXPECT_EQ(coasted, want);
    for (std::size_t i = 0; i < step.size(); ++i) {
      EXPECT_NEAR(step[i], want[i] ? 2.0 : 0.0, 0.1) << "blank frame " << i;
    }
  }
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
