// sensor.yaml under hostile text: whatever yaml-cpp is given (deep nesting, alias bombs, huge
// numbers, tags, several documents, no map at the top, repeated keys, a 10 MB line, control
// bytes), the camera's file is refused by name and line or read, the IMU's falls back to the
// identity with a problem, and nothing crashes, hangs or takes memory without bound.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "app/recording/recording.h"
#include "test_errors.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

using test::joined;
using test::reported;

const std::string kMinimalCameraYaml =
    "%YAML:1.0\nresolution: [64, 48]\ncamera_model: pinhole\nintrinsics: [50, 50, 32, 24]\n";

// parseCameraYaml's refusal, "" when it reads the text.
std::string cameraRefusal(const std::string& text) {
  std::vector<std::string> problems;
  return test::messageOf<RecordingError>([&] { parseCameraYaml(text, "s.yaml", problems); });
}

CameraInfo readCameraYaml(const std::string& text, std::vector<std::string>& problems) {
  return parseCameraYaml(text, "s.yaml", problems);
}

std::string repeated(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

TEST(SensorYaml, DeepNestingIsRefusedByName) {
  // Beyond the token bound: refused before yaml-cpp sees it.
  for (const std::string& deep :
       {repeated("[", 100'000), repeated("{a: ", 100'000),
        "T_BS:\n  data: " + repeated("[", 100'000) + repeated("]", 100'000)}) {
    const std::string e = cameraRefusal(deep);
    EXPECT_NE(e.find(": more than 10000 YAML tokens by this line"), std::string::npos) << e;
    EXPECT_TRUE(e.starts_with("s.yaml:")) << e;
  }
  // Within it: yaml-cpp's own depth bound, in flow and block style.
  for (const std::string& deep :
       {repeated("[", 9'990), "T_BS: " + repeated("[", 3000) + repeated("]", 3000) + "\n",
        repeated("{a: ", 1500) + "1\n", repeated("- ", 3000) + "x\n", repeated("? ", 3000) + "x\n",
        "a: " + repeated("[{b: ", 1000) + "1" + repeated("}]", 1000)}) {
    const std::string e = cameraRefusal(deep);
    EXPECT_TRUE(e.starts_with("s.yaml:")) << e;
    EXPECT_NE(e.find("nested deeper than yaml-cpp reads"), std::string::npos) << e;
  }
  // Indented block maps, a level a line.
  std::string stairs;
  for (int i = 0; i < 1000; ++i) stairs += std::string(static_cast<std::size_t>(i), ' ') + "a:\n";
  EXPECT_NE(cameraRefusal(stairs).find("nested deeper than yaml-cpp reads"), std::string::npos);
}

TEST(SensorYaml, ImuFileThatCannotBeReadFallsBackToTheIdentity) {
  for (const std::string& bad :
       {repeated("[", 100'000), "T_BS: " + repeated("[", 3000) + repeated("]", 3000),
        std::string("rate_hz: 20\nb: c: d\n"), std::string("- 1\n- 2\n"),
        std::string("rate_hz: 20\n---\nrate_hz: 30\n"), std::string(", 0.0\nrate_hz: 20\n")}) {
    std::vector<std::string> problems;
    const ImuInfo imu = parseImuYaml(bad, "imu.yaml", problems);
    EXPECT_EQ(imu.R_BS, cv::Matx33d::eye());
    EXPECT_EQ(imu.rate_hz, 0.0);
    ASSERT_EQ(problems.size(), 1u) << joined(problems);
    EXPECT_TRUE(problems[0].starts_with("imu.yaml:")) << problems[0];
    EXPECT_NE(problems[0].find("; IMU assumed aligned with the body (identity T_BS)"),
              std::string::npos)
        << problems[0];
  }
}

TEST(SensorYaml, SyntaxErrorsNameFileLineAndColumn) {
  EXPECT_EQ(cameraRefusal(kMinimalCameraYaml + "rate_hz: 20\nb: c: d\n"),
            "s.yaml:6: not YAML: illegal map value (column 5)");
  EXPECT_EQ(cameraRefusal(kMinimalCameraYaml + "b: *nowhere\n"),
            "s.yaml:5: not YAML: the referenced anchor is not defined (column 4)");
  EXPECT_EQ(cameraRefusal(kMinimalCameraYaml + "@b: 2\n"),
            "s.yaml:5: not YAML: unknown token (column 1)");
}

TEST(SensorYaml, HugeNumbersNanAndInfinityAreRefusedOrIgnoredByLine) {
  for (const char* rate : {"1e999", ".nan", "nan", ".inf", "-.inf", "inf", "0x10", "20 Hz"}) {
    std::vector<std::string> problems;
    const CameraInfo c = readCameraYaml(kMinimalCameraYaml + "rate_hz: " + rate + "\n", problems);
    EXPECT_EQ(c.rate_hz, 0.0) << rate;
    EXPECT_TRUE(
        reported(problems, "s.yaml", 5, std::string("rate_hz: '") + rate + "' is not a rate"))
        << joined(problems);
  }
  const std::string head = "resolution: [64, 48]\nintrinsics: ";
  EXPECT_EQ(cameraRefusal(head + "[.nan, 50, 32, 24]\n"),
            "s.yaml:2: intrinsics: '.nan' is not a finite number");
  EXPECT_EQ(cameraRefusal(head + "[50, 1e400, 32, 24]\n"),
            "s.yaml:2: intrinsics: '1e400' is not a finite number");
  EXPECT_EQ(cameraRefusal("resolution: [1e400, 48]\nintrinsics: [50, 50, 32, 24]\n"),
            "s.yaml:1: resolution: '1e400' is not a finite number");
  EXPECT_EQ(cameraRefusal(head + repeated("9", 5000) + "\n"),
            "s.yaml:2: intrinsics: expected [4 numbers], got '" + repeated("9", 40) + "...'");
  std::vector<std::string> problems;
  const CameraInfo c = readCameraYaml(kMinimalCameraYaml +
                                          "microsnap_origin_ns: 99999999999999999999\n"
                                          "microsnap_start_wxyz: [1, 0, 0, 0]\n",
                                      problems);
  EXPECT_FALSE(c.origin_ns);
  EXPECT_TRUE(reported(problems, "s.yaml", 5, "'99999999999999999999' is out of range; ignored"))
      << joined(problems);
}

// "Billion laughs": nine levels of ten aliases each would be 10^9 values if copied out.
TEST(SensorYaml, AliasesAreNeitherExpandedNorFollowedForEver) {
  std::string laughs = "lol0: &lol0 [1, 2]\n";
  for (int i = 1; i <= 9; ++i) {
    laughs += "lol" + std::to_string(i) + ": &lol" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) laughs += (k ? ", *lol" : "*lol") + std::to_string(i - 1);
    laughs += "]\n";
  }
  const std::string e = cameraRefusal(laughs + "resolution: *lol9\nintrinsics: *lol9\n");
  EXPECT_EQ(e,
            "s.yaml:11: resolution: '[[[[[[[[[1, 2], [1, 2], [1, 2], [1, 2], ...' is not a "
            "finite number");
  // A node that is its own child.
  std::vector<std::string> problems;
  const CameraInfo c =
      readCameraYaml(kMinimalCameraYaml + "T_BS: &t {data: *t}\nrate_hz: &r [*r]\n", problems);
  EXPECT_EQ(c.R_BS, cv::Matx33d::eye());
  EXPECT_TRUE(reported(problems, "s.yaml", 5, "T_BS.data: expected [16 numbers], got '{data: {"))
      << joined(problems);
  EXPECT_TRUE(reported(problems, "s.yaml", 6, "rate_hz: '[[[[[[[[[[")) << joined(problems);
  EXPECT_EQ(problems.size(), 2u) << joined(problems);
  for (const std::string& p : problems) EXPECT_LT(p.size(), 200u) << p;
  // An alias used as meant: the value it names.
  problems.clear();
  const CameraInfo k = readCameraYaml(
      "size: &wh [64, 48]\nresolution: *wh\nintrinsics: [50, 50, 32, 24]\n", problems);
  EXPECT_EQ(k.width, 64);
  EXPECT_TRUE(problems.empty()) << joined(problems);
}

TEST(SensorYaml, TagsAreIgnoredAndBlockListsRead) {
  std::vector<std::string> problems;
  const CameraInfo c = readCameraYaml(
      "resolution: !!seq [64, 48]\n"
      "camera_model: !<tag:yaml.org,2002:str> pinhole\n"
      "intrinsics:\n  - 50\n  - !!float 50\n  - 32\n  - 24\n"
      "rate_hz: !custom 20\n",
      problems);
  EXPECT_TRUE(problems.empty()) << joined(problems);
  EXPECT_EQ(c.width, 64);
  EXPECT_EQ(c.fy, 50.0);
  EXPECT_EQ(c.rate_hz, 20.0);
}

TEST(SensorYaml, OneDocumentWithAMapAtTheTop) {
  EXPECT_EQ(cameraRefusal(kMinimalCameraYaml + "---\nrate_hz: 5\n"),
            "s.yaml:5: a second YAML document, where a sensor file holds one; not read");
  EXPECT_EQ(cameraRefusal("- 1\n- 2\n"),
            "s.yaml:1: a list at the top, where a sensor file has keys; "
            "not read");
  EXPECT_EQ(cameraRefusal("%YAML:1.0\n---\njust words\n"),
            "s.yaml:3: a single value at the top, where a sensor file has keys; not read");
  EXPECT_EQ(cameraRefusal("# a comment\n~\n"),
            "s.yaml:2: no keys read (a null document, or text yaml-cpp could not parse)");
  // What yaml-cpp 0.7.0 reads as endless empty documents (found by fuzz_recording_csv).
  EXPECT_EQ(cameraRefusal(", 0.0\n"),
            "s.yaml:1: no keys read (a null document, or text yaml-cpp could not parse)");
  EXPECT_EQ(cameraRefusal(kMinimalCameraYaml + "---\n, 0.0\n"),
            "s.yaml:5: a second YAML document, where a sensor file holds one; not read");
  // No content is no keys, as it always was.
  EXPECT_EQ(cameraRefusal(""), "s.yaml: no 'resolution: [width, height]'");
  EXPECT_EQ(cameraRefusal("%YAML:1.0\n# nothing\n---\n"),
            "s.yaml: no 'resolution: [width, height]'");
  std::vector<std::string> problems;
  const ImuInfo imu = parseImuYaml("", "imu.yaml", problems);
  EXPECT_EQ(imu.rate_hz, 0.0);
  EXPECT_TRUE(problems.empty()) << joined(problems);
}

TEST(SensorYaml, RepeatedKeysUseTheLaterWithAProblem) {
  std::vector<std::string> problems;
  const CameraInfo c =
      readCameraYaml(kMinimalCameraYaml +
                         "rate_hz: 10\nrate_hz: 20\n"
                         "T_BS:\n  rows: 4\n  rows: 3\n  data: [1, 0, 0, 0, 0, 1, 0, 0, "
                         "0, 0, 1, 0, 0, 0, 0, 1]\n"
                         "? [not, a, name]\n: 5\n",
                     problems);
  EXPECT_EQ(c.rate_hz, 20.0);
  EXPECT_TRUE(reported(problems, "s.yaml", 6, "'rate_hz' repeated; the later value is used"))
      << joined(problems);
  EXPECT_TRUE(reported(problems, "s.yaml", 9, "'T_BS.rows' repeated")) << joined(problems);
  EXPECT_TRUE(reported(problems, "s.yaml", 9, "T_BS.rows: expected 4, got '3'"))
      << joined(problems);
  EXPECT_TRUE(reported(problems, "s.yaml", 11, "key '[not, a, name]' is not a name; ignored"))
      << joined(problems);
  EXPECT_EQ(problems.size(), 4u) << joined(problems);
}

TEST(SensorYaml, LongLinesAndManyValuesAreBounded) {
  const std::string tenMegabytes =
      "comment: " + std::string(10'000'000, 'x') + "\n" + kMinimalCameraYaml;
  EXPECT_EQ(cameraRefusal(tenMegabytes),
            "s.yaml: " + std::to_string(tenMegabytes.size()) +
                " bytes, more than the 1048576 a sensor.yaml may have");
  // Under the size, one long value is read as any other.
  std::vector<std::string> problems;
  EXPECT_EQ(readCameraYaml(kMinimalCameraYaml + "comment: " + std::string(1'000'000, 'x') + "\n",
                           problems)
                .width,
            64);
  // Many small values: each costs yaml-cpp hundreds of bytes, so they are counted first.
  EXPECT_TRUE(cameraRefusal("d: [" + repeated("0,", 400'000) + "0]\n" + kMinimalCameraYaml)
                  .starts_with("s.yaml:1: more than 10000 YAML tokens"));
  EXPECT_TRUE(cameraRefusal(kMinimalCameraYaml + repeated("k: 0\n", 100'000))
                  .starts_with("s.yaml:4997: more than 10000 YAML tokens"));
}

TEST(SensorYaml, ControlBytesAreRefusedByLine) {
  EXPECT_EQ(cameraRefusal(kMinimalCameraYaml + "comment: a\x04"
                                               "b\n"),
            "s.yaml:5: byte 0x04 is not text; not read");
  EXPECT_EQ(cameraRefusal(std::string("resolution: [64, 48]\n\0\n", 23)),
            "s.yaml:2: byte 0x00 is not text; not read");
  std::vector<std::string> problems;
  EXPECT_EQ(readCameraYaml(kMinimalCameraYaml + "comment: tab\there, CRLF\r\n", problems).width,
            64);
  EXPECT_TRUE(problems.empty()) << joined(problems);
}

TEST(SensorYaml, UnclosedSequenceAtTheEndCostsOnlyItsKey) {
  std::vector<std::string> problems;
  const CameraInfo c =
      readCameraYaml(kMinimalCameraYaml + "rate_hz: 20\nT_BS:\n  data: [1, 0, 0, 0,\n", problems);
  EXPECT_EQ(c.width, 64);
  EXPECT_EQ(c.rate_hz, 20.0);
  ASSERT_EQ(problems.size(), 1u) << joined(problems);
  EXPECT_EQ(problems[0], "s.yaml:7: '[' is not closed; 'T_BS.data' ignored");
  // Nested lists close by their balance, not by their first ']'.
  problems.clear();
  const CameraInfo d =
      readCameraYaml(kMinimalCameraYaml + "T_BS:\n  data: [[1, 0, 0, 0], [0, 1, 0, 0],\n" +
                         "          [0, 0, 1, 0], [0, 0, 0, 1]]\nrate_hz: 20\n",
                     problems);
  EXPECT_EQ(d.rate_hz, 20.0);
  ASSERT_EQ(problems.size(), 1u) << joined(problems);
  EXPECT_TRUE(reported(problems, "s.yaml", 6, "T_BS.data: '[1, 0, 0, 0]' is not a finite number"))
      << problems[0];
}

// Through Recording::open: the camera's file refused by its path and line, the IMU's a problem
// that leaves the recording replayable.
TEST(SensorYaml, HostileFilesInARecordingAreNamedByPath) {
  const test::TempDir tmp;
  const fs::path cam0 = tmp.path() / "cam0";
  test::writeText(cam0 / "data.csv", "#timestamp [ns],filename\n1000000000,a.png\n");
  test::writeText(cam0 / "data" / "a.png", "x");
  test::writeText(cam0 / "sensor.yaml", repeated("[", 100'000));
  const std::string e =
      test::messageOf<RecordingError>([&] { Recording::open(tmp.path().string()); });
  EXPECT_TRUE(e.starts_with((cam0 / "sensor.yaml").string() + ":1: more than 10000 YAML tokens"))
      << e;
  test::writeText(cam0 / "sensor.yaml", kMinimalCameraYaml);
  test::writeText(tmp.path() / "imu0" / "data.csv",
                  "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]\n"
                  "1000000000,0,0,0\n1005000000,0,0,0\n");
  const fs::path imuYaml = tmp.path() / "imu0" / "sensor.yaml";
  test::writeText(imuYaml,
                  "rate_hz: 200\nT_BS: " + repeated("[", 3000) + repeated("]", 3000) + "\n");
  const Recording r = Recording::open(tmp.path().string());
  EXPECT_EQ(r.frames().size(), 1u);
  EXPECT_EQ(r.gyro().size(), 2u);
  EXPECT_NEAR(r.gyroRate_hz(), 200.0, 1e-9);  // from the readings
  EXPECT_TRUE(reported(r.problems(), imuYaml.string(), 2, "nested deeper than yaml-cpp reads"))
      << joined(r.problems());
}

}  // namespace
}  // namespace microsnap::app
