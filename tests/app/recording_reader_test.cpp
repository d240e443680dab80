// EuRoC/ASL recordings read: the bundled excerpt as its files say, each bad line or value named.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "app/recording/recording.h"
#include "recording_test_support.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

const fs::path kExcerpt = fs::path(MICROSNAP_TEST_EUROC) / "mav0";

using recording_test_support::readText;
using recording_test_support::smallCamera;
using recording_test_support::writeRecording;

using test::TempDir;
using test::writeText;

using test::joined;
using test::reported;

// A minimal camera sensor.yaml, for hand-built recordings.
const char* const kCameraYaml =
    "%YAML:1.0\nresolution: [64, 48]\ncamera_model: pinhole\nintrinsics: [50, 50, 32, 24]\n";

// ---------------------------------------------------------------- the bundled EuRoC excerpt

TEST(EurocExcerpt, OpensWithSixFramesAndTheCameraOfItsYaml) {
  const Recording r = Recording::open(MICROSNAP_TEST_EUROC);
  EXPECT_EQ(r.root(), kExcerpt.string());
  EXPECT_TRUE(r.problems().empty()) << joined(r.problems());
  const CameraInfo& c = r.camera();
  EXPECT_EQ(c.width, 752);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.fx, 458.654);
  EXPECT_EQ(c.fy, 457.296);
  EXPECT_EQ(c.cx, 367.215);
  EXPECT_EQ(c.cy, 248.375);
  EXPECT_TRUE(c.radtan);
  EXPECT_EQ(c.distortion,
            (std::array<double, 4>{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}));
  EXPECT_EQ(c.rate_hz, 20.0);
  ASSERT_EQ(r.frames().size(), 6u);
  for (std::size_t i = 0; i < r.frames().size(); ++i) {
    const FrameEntry& f = r.frames()[i];
    if (i > 0) {
      EXPECT_GT(f.t_ns, r.frames()[i - 1].t_ns);
    }
    EXPECT_EQ(fs::path(f.file).filename().string(), std::to_string(f.t_ns) + ".png");
    EXPECT_EQ(f.line, static_cast<int>(i) + 2);  // after the header
  }
}

TEST(EurocExcerpt, ReadsFrameBytesUnchanged) {
  const Recording r = Recording::open(MICROSNAP_TEST_EUROC);
  ASSERT_FALSE(r.frames().empty());
  std::string error;
  const auto bytes = r.readFrame(r.frames().size() - 1, &error);
  ASSERT_TRUE(bytes) << error;
  const std::string onDisk = readText(r.frames().back().file);
  EXPECT_EQ(std::string(bytes->begin(), bytes->end()), onDisk);
  EXPECT_EQ(onDisk.substr(1, 3), "PNG");
  EXPECT_FALSE(r.readFrame(r.frames().size(), &error));
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
}

TEST(EurocExcerpt, GyroIsRotatedFromImuIntoCameraFrame) {
  const Recording r = Recording::open(MICROSNAP_TEST_EUROC);
  ASSERT_TRUE(r.hasGyro());
  EXPECT_EQ(r.gyroRate_hz(), 200.0);
  // cam0/sensor.yaml's T_BS rotation (imu0's is the identity): w_cam = R_BS_cam^T * w_imu.
  const Eigen::Matrix3d R_BS_cam{{0.0148655429818, -0.999880929698, 0.00414029679422},
                                 {0.999557249008, 0.0149672133247, 0.025715529948},
                                 {-0.0257744366974, 0.00375618835797, 0.999660727178}};
  // The third data row of imu0/data.csv, parsed here independently of the reader.
  std::istringstream csv(readText(kExcerpt / "imu0" / "data.csv"));
  std::string line;
  for (int i = 0; i < 4; ++i) std::getline(csv, line);
  std::replace(line.begin(), line.end(), ',', ' ');
  std::istringstream row(line);
  std::int64_t t_ns = 0;
  Eigen::Vector3d w_imu;
  row >> t_ns >> w_imu.x() >> w_imu.y() >> w_imu.z();
  ASSERT_TRUE(row) << line;
  ASSERT_GE(r.gyro().size(), 3u);
  const GyroEntry& g = r.gyro()[2];
  EXPECT_EQ(g.t_ns, t_ns);
  const Eigen::Vector3d expected = R_BS_cam.transpose() * w_imu;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(g.rate_rad_s[k], expected[k], 1e-15) << k;
  // The camera's x axis is the body's y: the rotation moved the rates, not just rounded them.
  EXPECT_GT((g.rate_rad_s - w_imu).norm(), 0.01);
}

TEST(EurocExcerpt, GyroSpansTheFramesIncreasing) {
  const Recording r = Recording::open(MICROSNAP_TEST_EUROC);
  ASSERT_TRUE(r.hasGyro());
  ASSERT_FALSE(r.frames().empty());
  const std::int64_t interval_ns = static_cast<std::int64_t>(1e9 / r.gyroRate_hz());
  EXPECT_EQ(r.gyro().front().t_ns, r.frames().front().t_ns);
  EXPECT_LE(r.gyro().back().t_ns, r.frames().back().t_ns + 50'000'000);
  EXPECT_GT(r.gyro().back().t_ns, r.frames().back().t_ns + 50'000'000 - interval_ns);
  for (std::size_t i = 1; i < r.gyro().size(); ++i) {
    EXPECT_GT(r.gyro()[i].t_ns, r.gyro()[i - 1].t_ns) << i;
  }
}

// ---------------------------------------------------------------- bad input

TEST(RecordingProblems, EachBadCameraLineIsNamedAndTheRestKept) {
  const TempDir tmp;
  writeText(tmp.path() / "cam0" / "sensor.yaml", kCameraYaml);
  const std::vector<std::string> lines = {
      "#timestamp [ns],filename",   "100,100.png", "300,300.png", "abc,x.png",    "-5,x.png",
      "99999999999999999999,x.png", "400 400.png", "200,200.png", "300,300b.png", "500,500.png",
      "550,../../etc/passwd",       "600,600.png",
  };
  for (const char* image : {"100.png", "300.png", "200.png", "300b.png", "600.png"}) {
    writeText(tmp.path() / "cam0" / "data" / image, "x");
  }
  const fs::path csv = tmp.path() / "cam0" / "data.csv";
  writeText(csv, joined(lines));
  const Recording r = Recording::open(tmp.path().string());
  std::vector<std::int64_t> kept;
  for (const FrameEntry& f : r.frames()) kept.push_back(f.t_ns);
  EXPECT_EQ(kept, (std::vector<std::int64_t>{100, 300, 600}));
  const std::vector<std::pair<int, std::string>> expected = {
      {4, "'abc' is not a whole number"},
      {5, "-5 is not positive"},
      {6, "out of range"},
      {7, "expected 'timestamp,filename'"},
      {8, "timestamp 200 is not after 300; line skipped"},
      {9, "timestamp 300 is not after 300"},
      {10, "500.png' is missing"},
      {11, "not a plain file name"},
  };
  EXPECT_EQ(r.problems().size(), expected.size()) << joined(r.problems());
  for (const auto& [line, fragment] : expected) {
    EXPECT_TRUE(reported(r.problems(), csv.string(), line, fragment))
        << "line " << line << " '" << fragment << "' in\n"
        << joined(r.problems());
  }
}

TEST(RecordingProblems, EachBadImuLineIsNamedAndTheRestKept) {
  const std::vector<std::string> lines = {
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]",
      "10,0.1,0.2,0.3,9.8,0,0",
      "20,1.5x,0.2,0.3,0,0,0",
      "30,nan,0.2,0.3,0,0,0",
      "40,0.1,inf,0.3,0,0,0",
      "50,0.1,,0.3,0,0,0",
      "60,0.1,0.2",
      "70,0.1,0.2,0.3,zero,0,0",
      "10,0.1,0.2,0.3,0,0,0",
      "80,0.4,0.5,0.6,,,",
      "90,0.7,0.8,0.9",
  };
  std::vector<std::string> problems;
  const std::string path = "rec/imu0/data.csv";
  const std::vector<GyroEntry> gyro = parseImuCsv(joined(lines), path, problems);
  ASSERT_EQ(gyro.size(), 3u);
  EXPECT_EQ(gyro[1].t_ns, 80);
  EXPECT_EQ(gyro[1].rate_rad_s, Eigen::Vector3d(0.4, 0.5, 0.6));
  EXPECT_EQ(gyro[2].t_ns, 90);
  const std::vector<std::pair<int, std::string>> expected = {
      {3, "w_RS_S_x '1.5x' is not a finite number"},
      {4, "'nan'"},
      {5, "'inf'"},
      {6, "w_RS_S_y ''"},
      {7, "got 3 field(s)"},
      {8, "a_RS_S_x 'zero'"},
      {9, "timestamp 10 is not after 10"},
  };
  EXPECT_EQ(problems.size(), expected.size()) << joined(problems);
  for (const auto& [line, fragment] : expected) {
    EXPECT_TRUE(reported(problems, path, line, fragment)) << line << ": " << joined(problems);
  }
}

TEST(RecordingProblems, ToleratesCrlfBlankLinesTrailingSpacesAndComments) {
  const std::string text =
      "#timestamp [ns],filename\r\n"
      "\r\n"
      "100,100.png  \r\n"
      "# a comment, with a comma\n"
      "   \n"
      "200 , 200.png\t\n";
  std::vector<std::string> problems;
  const std::vector<FrameEntry> frames = parseCameraCsv(text, "rec/cam0/data.csv", problems);
  EXPECT_TRUE(problems.empty()) << joined(problems);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].file, "rec/cam0/data/100.png");
  EXPECT_EQ(frames[1].file, "rec/cam0/data/200.png");
  EXPECT_EQ(frames[1].line, 6);
}

TEST(RecordingProblems, AnotherKindOfCsvIsRefusedByItsHeader) {
  const std::string imu = readText(kExcerpt / "imu0" / "data.csv");
  std::vector<std::string> problems;
  try {
    parseCameraCsv(imu, "x/cam0/data.csv", problems);
    FAIL() << "an IMU csv was read as a camera csv";
  } catch (const RecordingError& e) {
    EXPECT_TRUE(std::string(e.what()).starts_with("x/cam0/data.csv:1: header")) << e.what();
  }
  EXPECT_THROW(parseImuCsv("#timestamp [ns],filename\n1,1.png\n", "x/imu0/data.csv", problems),
               RecordingError);
}

TEST(RecordingProblems, MissingFilesAreFatalAndNamed) {
  const TempDir tmp;
  const auto errorOf = [&] {
    try {
      (void)Recording::open(tmp.path().string());
    } catch (const RecordingError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const fs::path cam0 = tmp.path() / "cam0";
  EXPECT_TRUE(errorOf().starts_with((cam0 / "data.csv").string() + ": missing")) << errorOf();
  writeText(cam0 / "data.csv", "#timestamp [ns],filename\n");
  EXPECT_TRUE(errorOf().starts_with((cam0 / "sensor.yaml").string() + ": missing")) << errorOf();
  writeText(cam0 / "sensor.yaml", "%YAML:1.0\nresolution: [64, 48]\n");
  EXPECT_NE(errorOf().find((cam0 / "sensor.yaml").string() + ": no 'intrinsics"), std::string::npos)
      << errorOf();
  writeText(cam0 / "sensor.yaml", kCameraYaml);
  EXPECT_EQ(errorOf(), "");
}

TEST(RecordingProblems, ImageDeletedAfterOpenIsNamedByReadFrame) {
  const TempDir tmp;
  writeRecording(tmp.path(), smallCamera(), 2);
  const Recording r = Recording::open(tmp.path().string());
  ASSERT_EQ(r.frames().size(), 2u);
  fs::remove(r.frames()[1].file);
  std::string error;
  EXPECT_TRUE(r.readFrame(0, &error));
  EXPECT_FALSE(r.readFrame(1, &error));
  EXPECT_EQ(error, r.frames()[1].file + ": missing");
}

TEST(RecordingYaml, BadValuesAreNamedAndSafeDefaultsUsed) {
  const std::string text =
      "%YAML:1.0\n"
      "T_BS:\n  cols: 4\n  rows: 4\n"
      "  data: [2, 0, 0, 0,\n         0, 1, 0, 0,\n         0, 0, 1, 0,\n         0, 0, 0, 1]\n"
      "rate_hz: fast\n"
      "resolution: [64, 48]\n"
      "intrinsics: [50, 50, 32, 24]\n"
      "distortion_model: radial-tangential\n"
      "distortion_coefficients: [0.1, 0.2, 0.3]\n";
  std::vector<std::string> problems;
  const CameraInfo c = parseCameraYaml(text, "s.yaml", problems);
  EXPECT_EQ(c.R_BS, cv::Matx33d::eye());
  EXPECT_EQ(c.rate_hz, 0.0);
  EXPECT_FALSE(c.radtan);
  EXPECT_TRUE(reported(problems, "s.yaml", 5, "not a rotation")) << joined(problems);
  EXPECT_TRUE(reported(problems, "s.yaml", 9, "rate_hz")) << joined(problems);
  EXPECT_TRUE(reported(problems, "s.yaml", 13, "expected 4 numbers, got 3")) << joined(problems);
  EXPECT_EQ(problems.size(), 3u) << joined(problems);
  EXPECT_THROW(
      parseCameraYaml("resolution: [64, 48]\nintrinsics: [50, 1.5x, 32, 24]\n", "s.yaml", problems),
      RecordingError);
  EXPECT_THROW(
      parseCameraYaml("resolution: [64.5, 48]\nintrinsics: [50, 50, 32, 24]\n", "s.yaml", problems),
      RecordingError);
}

TEST(RecordingYaml, ReadsQuotesTagsCommentsAndSequencesOverLines) {
  const std::string text =
      "%YAML:1.0\n"
      "---\n"
      "comment: the lens's hood # a comment with a quote\r\n"
      "T_BS: !!opencv-matrix\n"
      "  rows: 4\n"
      "  cols: 4\n"
      "  data: [0, -1, 0, 0, # first row\n"
      "         1, 0, 0, 0,\n"
      "0, 0, 1, 0, 0, 0, 0, 1]\n"
      "resolution: [ 640 , 480 ]   \n"
      "camera_model: \"pinhole\"\n"
      "intrinsics: [500,\n  501, 320, 240]\n"
      "distortion_model: 'radtan'\n"
      "distortion_coefficients: [0.1, -0.2, 1e-3, -4E-4]\n";
  std::vector<std::string> problems;
  const CameraInfo c = parseCameraYaml(text, "s.yaml", problems);
  EXPECT_TRUE(problems.empty()) << joined(problems);
  EXPECT_EQ(c.R_BS, cv::Matx33d(0, -1, 0, 1, 0, 0, 0, 0, 1));
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.fy, 501.0);
  EXPECT_TRUE(c.radtan);
  EXPECT_EQ(c.distortion[3], -4e-4);
}

TEST(RecordingYaml, UnclosedSequenceIsNamedAndTheNextKeysStillRead) {
  std::vector<std::string> problems;
  const CameraInfo c = parseCameraYaml(
      "rate_hz: 20\nT_BS:\n  data: [1, 0, 0, 0,\nresolution: [64, 48]\nintrinsics: [5, 5, 3, 2]\n",
      "s.yaml", problems);
  EXPECT_EQ(c.width, 64);
  EXPECT_EQ(c.fx, 5.0);
  EXPECT_EQ(c.rate_hz, 20.0);
  ASSERT_EQ(problems.size(), 1u) << joined(problems);
  EXPECT_TRUE(reported(problems, "s.yaml", 3, "'[' is not closed before line 4")) << problems[0];
}

}  // namespace
}  // namespace microsnap::app
