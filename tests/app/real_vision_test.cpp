// Real frames: the bundled first 2 s of EuRoC V1_01 (a real camera and IMU;
// the vehicle still stands), replayed without its gyro, so vision alone gives
// the orientation, and with it.  The images say the camera hardly turned (an
// independent measure: the phase correlation of the first and last frames);
// vision agrees, and the raw gyro, integrated, drifts by its bias (EuRoC's
// gyro is uncalibrated: about 4.5 deg/s about one axis here).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/recording/recording.h"
#include "app/stream/item_source.h"
#include "app/stream/stream_processor.h"
#include "app/simulation/truth_scorer.h"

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

// The recording through the processing, its gyro kept or left out; scored
// when `score` is given (as microsnap replay does).
Replayed replay(bool withGyro, const std::string& dir = kRealExcerpt,
                std::string* scoreJson = nullptr, bool fuse = true) {
  RecordingItems items(Recording::open(dir));
  RecordingScore score(items.recording(), 2.0);
  PipelineParams params;
  params.fuseVision = fuse ? 1 : 0;
  StreamProcessor processor(params, TargetPlan{}, {}, [](const std::string&) {});
  Replayed run;
  processor.setFrameHook([&](const Pipeline& p, const PipelineFrame& f) {
    run.orientations.push_back(f.cameraToWorld);
    ++run.frames;
    if (f.vision && f.vision->ok) ++run.visionOk;
    run.calibration = f.gyroCalibration;
    score.add(p, f, items.secondsOf(f.t_ns));
  });
  while (auto item = items.next()) {
    if (auto* h = std::get_if<net::HelloItem>(&*item); h && !withGyro) h->hello.gyroRate_hz = 0;
    if (!withGyro && std::holds_alternative<net::GyroItem>(*item)) continue;
    if (!processor.consume(std::move(*item))) break;
  }
  if (scoreJson) *scoreJson = score.json();
  return run;
}

TEST(RealVision, OnRealFramesVisionSeesWhatTheImagesShowAndTheRawGyroDrifts) {
  const Replayed gyro = replay(true, kRealExcerpt, nullptr, /*fuse=*/false);
  const Replayed fused = replay(true);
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
  const double fusedTurn = angleDeg(fused.orientations.front(), fused.orientations.back());
  std::cout << "[ figure   ] real EuRoC frames, 2 s standing: the images shift by " << imageTurn_deg
            << " deg, vision turned " << visionTurn << " deg, the raw gyro " << gyroTurn
            << " deg (its bias), the gyro fused with vision " << fusedTurn << " deg\n";
  // Fused, the gyro's bias (systematic, interval after interval) is vision's to correct.
  EXPECT_LT(std::abs(fusedTurn - imageTurn_deg), 0.3) << "the fusion follows what the images show";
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

// The excerpt with a ground truth beside it: the vehicle stands (as its images
// show), so the truth is one orientation throughout, and the gyro's bias is
// given as EuRoC's truth files give it.  Replay scores the orientation
// against it: vision's stays on the truth, the raw gyro's drifts by its bias,
// and fused with vision the gyro's stays on it too.
TEST(GroundTruth, ReplayScoresTheOrientationAgainstTheTruth) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "microsnap_truth_test";
  fs::remove_all(dir);
  fs::copy(kRealExcerpt, dir, fs::copy_options::recursive);
  fs::create_directories(dir / "mav0" / "state_groundtruth_estimate0");
  {
    std::ofstream gt(dir / "mav0" / "state_groundtruth_estimate0" / "data.csv");
    gt << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
          "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
          "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
          "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    for (std::int64_t t = 1403715273252142976; t <= 1403715275262142976; t += 5'000'000) {
      gt << t << ",0,0,0,1,0,0,0,0,0,0,0,0,0.08,0,0,0\n";
    }
    gt << "1403715275262142977,0,0,0,2,0,0,0,0,0,0,0,0,0.08,0,0,0\n";  // not a rotation
    gt << "1403715275262142978,0,0,0,nan,0,0,0\n";
  }
  const Recording r = Recording::open(dir.string());
  ASSERT_EQ(r.truth().size(), 403u);
  const auto& problems = r.problems();
  EXPECT_TRUE(std::any_of(problems.begin(), problems.end(), [](const std::string& p) {
    return p.find("data.csv:405: the quaternion's norm is 2.000000, not 1; line skipped") !=
           std::string::npos;
  }));
  EXPECT_TRUE(std::any_of(problems.begin(), problems.end(), [](const std::string& p) {
    return p.find("data.csv:406: field 5 'nan' is not a finite number") != std::string::npos;
  }));
  std::string visionScore, gyroScore, fusedScore;
  replay(false, dir.string(), &visionScore);
  replay(true, dir.string(), &gyroScore, /*fuse=*/false);
  replay(true, dir.string(), &fusedScore);
  std::cout << "[ figure   ] scored against the truth: vision " << visionScore << "; raw gyro "
            << gyroScore << "; gyro fused with vision " << fusedScore << "\n";
  auto number = [](const std::string& json, const std::string& key) {
    const auto at = json.find("\"" + key + "\": ");
    return at == std::string::npos ? -1.0 : std::stod(json.substr(at + key.size() + 4));
  };
  EXPECT_EQ(number(visionScore, "frames_scored"), 40);
  EXPECT_LT(number(visionScore, "orientation_error_max_deg"), 0.3);
  EXPECT_NEAR(number(gyroScore, "orientation_error_final_deg"), 9.0, 0.3);
  EXPECT_NEAR(number(gyroScore, "drift_deg_per_min"), 9.0 / 1.95 * 60, 15);
  EXPECT_LT(number(fusedScore, "orientation_error_max_deg"), 0.3);
  EXPECT_LT(number(fusedScore, "drift_deg_per_min"), 10.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace microsnap::app
