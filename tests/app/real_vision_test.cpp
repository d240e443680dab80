// Real frames: the bundled first 2 s of EuRoC V1_01 (a real camera and IMU;
// the vehicle still stands), replayed without its gyro, so vision alone gives
// the orientation, and with it.  The images say the camera hardly turned (an
// independent measure: the phase correlation of the first and last frames);
// vision agrees, and the raw gyro, integrated, drifts by its bias (EuRoC's
// gyro is uncalibrated: about 4.5 deg/s about one axis here).
#include <gtest/gtest.h>

#include <iostream>
#include <optional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/recording/recording.h"
#include "app/stream/item_source.h"
#include "app/stream/stream_processor.h"

namespace microsnap::app {
namespace {

const std::string kRealExcerpt = std::string(MICROSNAP_TEST_ASSETS) + "/euroc_v1_01_2s";

double angleDeg(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d r = a.t() * b;
  const double c = std::clamp((r(0, 0) + r(1, 1) + r(2, 2) - 1.0) / 2.0, -1.0, 1.0);
  return features::radToDeg(std::acos(c));
}

struct Replayed {
  std::vector<cv::Matx33d> orientations;
  int visionOk = 0, frames = 0;
  std::optional<graph::GyroCalibrationState> calibration;  // with the gyro: the last frame's
};

// The recording through the processing, its gyro kept or left out.
Replayed replay(bool withGyro) {
  RecordingItems items(Recording::open(kRealExcerpt));
  StreamProcessor processor(PipelineParams{}, TargetPlan{}, {}, [](const std::string&) {});
  Replayed run;
  processor.setFrameHook([&](const Pipeline&, const PipelineFrame& f) {
    run.orientations.push_back(f.cameraToWorld);
    ++run.frames;
    if (f.vision && f.vision->ok) ++run.visionOk;
    run.calibration = f.gyroCalibration;
  });
  while (auto item = items.next()) {
    if (auto* h = std::get_if<net::HelloItem>(&*item); h && !withGyro) h->hello.gyroRate_hz = 0;
    if (!withGyro && std::holds_alternative<net::GyroItem>(*item)) continue;
    if (!processor.consume(std::move(*item))) break;
  }
  return run;
}

TEST(RealVision, OnRealFramesVisionSeesWhatTheImagesShowAndTheRawGyroDrifts) {
  const Replayed gyro = replay(true);
  const Replayed vision = replay(false);
  ASSERT_EQ(gyro.frames, 40);
  ASSERT_EQ(vision.frames, 40);
  EXPECT_EQ(vision.visionOk, 39) << "every frame after the first measured";
  // The images: how far the last frame is shifted from the first.
  const Recording r = Recording::open(kRealExcerpt);
  cv::Mat first, last;
  cv::imread(r.frames().front().file, cv::IMREAD_GRAYSCALE).convertTo(first, CV_64F);
  cv::imread(r.frames().back().file, cv::IMREAD_GRAYSCALE).convertTo(last, CV_64F);
  ASSERT_FALSE(first.empty() || last.empty());
  const cv::Point2d shift = cv::phaseCorrelate(first, last);
  const double imageTurn_deg = features::radToDeg(std::hypot(shift.x, shift.y) / 458.654);
  const double visionTurn = angleDeg(vision.orientations.front(), vision.orientations.back());
  const double gyroTurn = angleDeg(gyro.orientations.front(), gyro.orientations.back());
  std::cout << "[ figure   ] real EuRoC frames, 2 s standing: the images shift by " << imageTurn_deg
            << " deg, vision turned " << visionTurn << " deg, the raw gyro " << gyroTurn
            << " deg (its bias)\n";
  EXPECT_LT(imageTurn_deg, 0.3);
  EXPECT_LT(std::abs(visionTurn - imageTurn_deg), 0.3) << "vision sees what the images show";
  EXPECT_GT(gyroTurn, 5.0) << "an uncalibrated gyro's bias, integrated";
  // Vision measured that bias: its estimate is the raw gyro's drift rate.
  ASSERT_TRUE(gyro.calibration);
  const double seconds = 39 * 0.05;
  const double biasEstimate = features::radToDeg(gyro.calibration->bias_rad_s.norm());
  std::cout << "[ figure   ] real EuRoC gyro: bias estimated from vision " << biasEstimate
            << " deg/s; the raw gyro drifted " << gyroTurn / seconds << " deg/s\n";
  EXPECT_NEAR(biasEstimate, gyroTurn / seconds, 0.05 * gyroTurn / seconds);
  EXPECT_FALSE(gyro.calibration->applied) << "39 intervals: fewer than it waits for";
}

}  // namespace
}  // namespace microsnap::app
