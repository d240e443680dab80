// Headless scripts parsed and loaded: text becomes the struct it describes, a file by its path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "app/simulation/script.h"
#include "script_test_support.h"

namespace microsnap::app {
namespace {

using script_test_support::kMinimal;
using script_test_support::kPath;

TEST(ScriptParse, FullScriptFillsEveryField) {
  const std::string text =
      "panorama /data/pano.jpg\n"
      "camera 320 240 75.5\n"
      "fps 30\n"
      "jpeg 0\n"
      "seed 18446744073709551615\n"
      "frame_drop 0.25\n"
      "gyro 400 noise 0.1 bias 0.5 -0.25 1e-2 scale 1.02 drop 0.01\n"
      "start 90 -10.5 3\n"
      "rotate 30 -5 12 roll -7.5\n"
      "hold 2.5\n"
      "sway 10 4 2 6 roll 30\n"
      "target bearing -45 5 at 3\n"
      "target node 7\n"
      "expect route_rotation 360 within 3 at 12\n"
      "expect loop_closed by 400\n"
      "expect no_false_closures\n"
      "param guardThreshold 0.8\n"
      "param mode fast_2\n";
  const HeadlessScript s = parseScript(text, kPath);
  EXPECT_EQ(s.path, kPath);
  EXPECT_EQ(s.panorama, "/data/pano.jpg");
  EXPECT_EQ(s.width, 320);
  EXPECT_EQ(s.height, 240);
  EXPECT_DOUBLE_EQ(s.hfov_deg, 75.5);
  EXPECT_DOUBLE_EQ(s.fps, 30.0);
  EXPECT_EQ(s.jpegQuality, 0);
  EXPECT_EQ(s.seed, 18446744073709551615ULL);
  EXPECT_DOUBLE_EQ(s.frameDropProbability, 0.25);
  EXPECT_DOUBLE_EQ(s.gyro.rate_hz, 400.0);
  EXPECT_DOUBLE_EQ(s.gyro.noise_deg_s, 0.1);
  EXPECT_DOUBLE_EQ(s.gyro.bias_deg_s[0], 0.5);
  EXPECT_DOUBLE_EQ(s.gyro.bias_deg_s[1], -0.25);
  EXPECT_DOUBLE_EQ(s.gyro.bias_deg_s[2], 0.01);
  EXPECT_DOUBLE_EQ(s.gyro.scale, 1.02);
  EXPECT_DOUBLE_EQ(s.gyro.dropProbability, 0.01);
  EXPECT_DOUBLE_EQ(s.startYaw_deg, 90.0);
  EXPECT_DOUBLE_EQ(s.startPitch_deg, -10.5);
  EXPECT_DOUBLE_EQ(s.startRoll_deg, 3.0);

  ASSERT_EQ(s.motion.size(), 3U);
  EXPECT_EQ(s.motion[0].kind, MotionSegment::Kind::Rotate);
  EXPECT_DOUBLE_EQ(s.motion[0].yawRate_deg_s, 30.0);
  EXPECT_DOUBLE_EQ(s.motion[0].pitchRate_deg_s, -5.0);
  EXPECT_DOUBLE_EQ(s.motion[0].duration_s, 12.0);
  EXPECT_DOUBLE_EQ(s.motion[0].rollRate_deg_s, -7.5);
  EXPECT_EQ(s.motion[0].line, 9);
  EXPECT_EQ(s.motion[1].kind, MotionSegment::Kind::Hold);
  EXPECT_DOUBLE_EQ(s.motion[1].duration_s, 2.5);
  EXPECT_EQ(s.motion[1].line, 10);
  EXPECT_EQ(s.motion[2].kind, MotionSegment::Kind::Sway);
  EXPECT_DOUBLE_EQ(s.motion[2].yawAmplitude_deg, 10.0);
  EXPECT_DOUBLE_EQ(s.motion[2].pitchAmplitude_deg, 4.0);
  EXPECT_DOUBLE_EQ(s.motion[2].period_s, 2.0);
  EXPECT_DOUBLE_EQ(s.motion[2].duration_s, 6.0);
  EXPECT_DOUBLE_EQ(s.motion[2].rollAmplitude_deg, 30.0);
  EXPECT_EQ(s.motion[2].line, 11);
  EXPECT_DOUBLE_EQ(s.duration_s(), 20.5);

  ASSERT_EQ(s.targets.size(), 2U);
  EXPECT_EQ(s.targets[0].kind, TargetSelection::Kind::Bearing);
  EXPECT_DOUBLE_EQ(s.targets[0].azimuth_deg, -45.0);
  EXPECT_DOUBLE_EQ(s.targets[0].elevation_deg, 5.0);
  EXPECT_DOUBLE_EQ(s.targets[0].at_s, 3.0);
  EXPECT_EQ(s.targets[0].line, 12);
  EXPECT_EQ(s.targets[1].kind, TargetSelection::Kind::Node);
  EXPECT_EQ(s.targets[1].nodeId, 7);
  EXPECT_DOUBLE_EQ(s.targets[1].at_s, 0.0);
  EXPECT_EQ(s.targets[1].line, 13);

  ASSERT_EQ(s.expectations.size(), 3U);
  EXPECT_EQ(s.expectations[0].kind, Expectation::Kind::RouteRotation);
  EXPECT_DOUBLE_EQ(s.expectations[0].value_deg, 360.0);
  EXPECT_DOUBLE_EQ(s.expectations[0].tolerance_deg, 3.0);
  EXPECT_DOUBLE_EQ(s.expectations[0].at_s, 12.0);
  EXPECT_EQ(s.expectations[0].line, 14);
  EXPECT_EQ(s.expectations[1].kind, Expectation::Kind::LoopClosedBy);
  EXPECT_DOUBLE_EQ(s.expectations[1].value_deg, 400.0);
  EXPECT_EQ(s.expectations[1].line, 15);
  EXPECT_EQ(s.expectations[2].kind, Expectation::Kind::NoFalseClosures);
  EXPECT_EQ(s.expectations[2].line, 16);

  ASSERT_EQ(s.params.size(), 2U);
  EXPECT_EQ(s.params[0].name, "guardThreshold");
  EXPECT_EQ(s.params[0].value, "0.8");
  EXPECT_EQ(s.params[0].line, 17);
  EXPECT_EQ(s.params[1].name, "mode");
  EXPECT_EQ(s.params[1].value, "fast_2");
  EXPECT_EQ(s.params[1].line, 18);
}

TEST(ScriptParse, AbsentLinesKeepDefaults) {
  const HeadlessScript s = parseScript(kMinimal, kPath);
  EXPECT_EQ(s.width, 640);
  EXPECT_EQ(s.height, 480);
  EXPECT_DOUBLE_EQ(s.hfov_deg, 60.0);
  EXPECT_DOUBLE_EQ(s.fps, 24.0);
  EXPECT_EQ(s.jpegQuality, 90);
  EXPECT_EQ(s.seed, 1U);
  EXPECT_DOUBLE_EQ(s.frameDropProbability, 0.0);
  const GyroModel ideal;
  EXPECT_DOUBLE_EQ(s.gyro.rate_hz, ideal.rate_hz);
  EXPECT_DOUBLE_EQ(s.gyro.noise_deg_s, 0.0);
  EXPECT_EQ(s.gyro.bias_deg_s, cv::Vec3d(0.0, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(s.gyro.scale, 1.0);
  EXPECT_DOUBLE_EQ(s.gyro.dropProbability, 0.0);
  EXPECT_DOUBLE_EQ(s.startYaw_deg, 0.0);
  EXPECT_DOUBLE_EQ(s.startPitch_deg, 0.0);
  EXPECT_DOUBLE_EQ(s.startRoll_deg, 0.0);
  EXPECT_TRUE(s.targets.empty());
  EXPECT_TRUE(s.expectations.empty());
  EXPECT_TRUE(s.params.empty());
}

TEST(ScriptParse, GyroOptionsInAnyOrderAndOnlyTheGivenOnesChange) {
  const HeadlessScript s =
      parseScript(std::string(kMinimal) + "gyro 100 drop 0.5 noise 2\n", kPath);
  EXPECT_DOUBLE_EQ(s.gyro.rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(s.gyro.dropProbability, 0.5);
  EXPECT_DOUBLE_EQ(s.gyro.noise_deg_s, 2.0);
  EXPECT_DOUBLE_EQ(s.gyro.scale, 1.0);
  EXPECT_EQ(s.gyro.bias_deg_s, cv::Vec3d(0.0, 0.0, 0.0));
}

TEST(ScriptParse, StartRollIsOptional) {
  const HeadlessScript s = parseScript(std::string(kMinimal) + "start -30 89\n", kPath);
  EXPECT_DOUBLE_EQ(s.startYaw_deg, -30.0);
  EXPECT_DOUBLE_EQ(s.startPitch_deg, 89.0);
  EXPECT_DOUBLE_EQ(s.startRoll_deg, 0.0);
}

TEST(ScriptParse, CommentsAndBlankLinesAreIgnoredButCounted) {
  const std::string text =
      "# a pivot\n"
      "\n"
      "   \t\n"
      "panorama pano.jpg   # the bundled one\n"
      "fps 12#no space before the comment\n"
      "\trotate  10   0   3 \r\n"
      "# hold 99\n"
      "hold 1\n";
  const HeadlessScript s = parseScript(text, kPath);
  EXPECT_DOUBLE_EQ(s.fps, 12.0);
  ASSERT_EQ(s.motion.size(), 2U);
  EXPECT_EQ(s.motion[0].line, 6);
  EXPECT_DOUBLE_EQ(s.motion[0].yawRate_deg_s, 10.0);
  EXPECT_EQ(s.motion[1].line, 8);
  EXPECT_DOUBLE_EQ(s.motion[1].duration_s, 1.0);
}

TEST(ScriptParse, RelativePanoramaIsTakenFromTheScriptsFolder) {
  EXPECT_EQ(parseScript("panorama pano.jpg\nhold 1\n", "/exp/scripts/a.msnap").panorama,
            "/exp/scripts/pano.jpg");
  EXPECT_EQ(parseScript("panorama ../assets/p.jpg\nhold 1\n", "scripts/a.msnap").panorama,
            "scripts/../assets/p.jpg");
  // A script in the working directory: the path stays as written.
  EXPECT_EQ(parseScript("panorama sub/p.jpg\nhold 1\n", "a.msnap").panorama, "sub/p.jpg");
}

TEST(ScriptParse, AbsolutePanoramaIsKept) {
  EXPECT_EQ(parseScript("panorama /data/p.jpg\nhold 1\n", "/exp/scripts/a.msnap").panorama,
            "/data/p.jpg");
}

TEST(ScriptParse, DurationIsTheSumOfTheSegments) {
  HeadlessScript s;
  EXPECT_DOUBLE_EQ(s.duration_s(), 0.0);
  s = parseScript("panorama p.jpg\nrotate 10 0 1.5\nhold 2\nsway 5 5 1 0.5\n", kPath);
  EXPECT_DOUBLE_EQ(s.duration_s(), 4.0);
}

TEST(ScriptParse, TimesUpToTheEndOfTheMotionAreAccepted) {
  // 0.1 + 0.2 is a hair above 0.3 in binary; 0.3 + 0.6 a hair below 0.9.
  const HeadlessScript s = parseScript(
      "panorama p.jpg\nhold 0.3\nhold 0.6\ntarget node 0 at 0.9\n"
      "expect route_rotation 0 within 1 at 0.9\n",
      kPath);
  EXPECT_DOUBLE_EQ(s.targets[0].at_s, 0.9);
  EXPECT_DOUBLE_EQ(s.expectations[0].at_s, 0.9);
}

// A folder of its own per test and process: ctest runs tests in parallel, and
// other build trees may run the same suite at the same time.
class ScriptLoad : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("microsnap-" + std::string(test->name()) + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  std::filesystem::path dir_;
};

// The ScriptError that loading `path` throws; line -1 if none.
ScriptError loadError(const std::string& path) {
  try {
    (void)loadScript(path);
  } catch (const ScriptError& e) {
    return e;
  }
  return {"", -1, "no error"};
}

TEST_F(ScriptLoad, MissingFileIsLineZero) {
  const std::string path = (dir_ / "no-such-script.msnap").string();
  const ScriptError e = loadError(path);
  EXPECT_EQ(e.line, 0);
  EXPECT_EQ(e.file, path);
  EXPECT_EQ(std::string(e.what()), path + ":0: no such script file");
}

TEST_F(ScriptLoad, DirectoryIsLineZero) {
  const ScriptError e = loadError(dir_.string());
  EXPECT_EQ(e.line, 0);
  EXPECT_EQ(std::string(e.what()), dir_.string() + ":0: is a directory, not a script file");
}

TEST_F(ScriptLoad, ReadsTheFileAndAnchorsThePanoramaThere) {
  const std::string path = write("pivot.msnap", "panorama pano.jpg\nrotate 30 0 12\n");
  const HeadlessScript s = loadScript(path);
  EXPECT_EQ(s.path, path);
  EXPECT_EQ(s.panorama, (dir_ / "pano.jpg").string());
  ASSERT_EQ(s.motion.size(), 1U);
  EXPECT_DOUBLE_EQ(s.motion[0].duration_s, 12.0);
}

TEST_F(ScriptLoad, MistakesInTheFileNameItsPathAndLine) {
  const std::string path = write("bad.msnap", "panorama p.jpg\nhold 1\nfps 0\n");
  const ScriptError e = loadError(path);
  EXPECT_EQ(e.line, 3);
  EXPECT_EQ(std::string(e.what()), path + ":3: fps: '0' is out of range (0, 240]");
}

}  // namespace
}  // namespace microsnap::app
