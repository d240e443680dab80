// A recording's files under hostile values: every field is bounded by what a
// camera, a gyroscope and a clock can be, each refusal names file and line,
// one bad row costs only itself, and no file makes the reader block, loop or
// allocate without bound.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "app/stream/item_source.h"
#include "app/recording/recording.h"
#include "app/stream/stream_processor.h"
#include "test_errors.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

using test::joined;
using test::TempDir;
using test::writeText;

// In the files under test, named by their path.
bool reportedAt(const std::vector<std::string>& problems, const fs::path& file, int line,
                const std::string& fragment) {
  return test::reported(problems, file.string(), line, fragment);
}

const std::string kYaml =
    "%YAML:1.0\nresolution: [64, 48]\ncamera_model: pinhole\nintrinsics: [50, 50, 32, 24]\n";
const std::string kImuHeader =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";

// An imu0/data.csv of `n` rows 5 ms apart from t0, with `extra` rows inserted before row `at`.
std::string imuCsv(std::int64_t t0, int n, int at = -1, const std::string& extra = "") {
  std::string out = kImuHeader;
  for (int i = 0; i < n; ++i) {
    if (i == at) out += extra;
    out += std::to_string(t0 + i * 5'000'000LL) + ",0,0.1,0,0,0,9.81\n";
  }
  return out;
}

std::string replayErrorOf(const fs::path& dir) {
  return test::messageOf<RecordingError>([&] { Recording::open(dir.string()); });
}

// One row at 9e18 ns once made replay bridge 285 years of gyro readings (and
// every row after it was "not after" it).
TEST(RecordingBounds, AGyroRowFarInTimeCostsOnlyItself) {
  std::vector<std::string> problems;
  const std::string csv = imuCsv(1'000'000'000, 10, 4, "9000000000000000000,0,0.1,0,0,0,0\n");
  const std::vector<GyroEntry> g = parseImuCsv(csv, "imu0/data.csv", problems);
  EXPECT_EQ(g.size(), 10u);
  EXPECT_TRUE(reportedAt(problems, "imu0/data.csv", 6, "more than a day")) << joined(problems);
  EXPECT_EQ(problems.size(), 1u) << joined(problems);
  // An outlier first row (t = 1) too.
  problems.clear();
  const std::vector<GyroEntry> h =
      parseImuCsv(imuCsv(1'403'715'273'262'142'976, 10, 0, "1,0,0.1,0,0,0,0\n"), "x.csv", problems);
  EXPECT_EQ(h.size(), 10u);
  EXPECT_TRUE(reportedAt(problems, "x.csv", 2, "more than a day")) << joined(problems);
}

TEST(RecordingBounds, OfTwoStretchesFarApartTheLongerIsKept) {
  std::vector<std::string> problems;
  std::string csv = imuCsv(1'000'000'000, 5);
  const std::string later = imuCsv(9'000'000'000'000'000'000, 8);
  csv += later.substr(later.find('\n') + 1);  // without its header
  const std::vector<GyroEntry> g = parseImuCsv(csv, "imu.csv", problems);
  ASSERT_EQ(g.size(), 8u);
  EXPECT_EQ(g.front().t_ns, 9'000'000'000'000'000'000);
  ASSERT_EQ(problems.size(), 1u) << joined(problems);
  EXPECT_TRUE(reportedAt(problems, "imu.csv", 2, "5 row(s) more than a day")) << problems[0];
}

TEST(RecordingBounds, RatesNoGyroscopeMeasuresAreRefusedByLine) {
  std::vector<std::string> problems;
  const std::string csv = imuCsv(1'000'000'000, 4, 2, "1007000000,1e300,0,0,0,0,0\n");
  const std::vector<GyroEntry> g = parseImuCsv(csv, "imu.csv", problems);
  EXPECT_EQ(g.size(), 4u);
  EXPECT_TRUE(reportedAt(problems, "imu.csv", 4, "w_RS_S_x '1e300' is not a rate within +-100"))
      << joined(problems);
}

// rate_hz 1e300 once made replay spin for ever.
TEST(RecordingBounds, RatesBeyondAnySensorAreIgnoredByLineAndReplayEnds) {
  const TempDir tmp;
  writeText(tmp.path() / "cam0" / "sensor.yaml", kYaml + "rate_hz: 1e300\n");
  writeText(tmp.path() / "cam0" / "data.csv", "#timestamp [ns],filename\n");
  writeText(tmp.path() / "imu0" / "sensor.yaml", "rate_hz: 1e300\n");
  writeText(tmp.path() / "imu0" / "data.csv", imuCsv(1'000'000'000, 400, 200, ""));
  // Frames with a gyro gap between them, so the bridging has work to do.
  std::string frames = "#timestamp [ns],filename\n";
  for (const std::int64_t t : {1'000'000'000LL, 1'500'000'000LL, 2'900'000'000LL}) {
    frames += std::to_string(t) + "," + std::to_string(t) + ".png\n";
    writeText(tmp.path() / "cam0" / "data" / (std::to_string(t) + ".png"), "not a png");
  }
  writeText(tmp.path() / "cam0" / "data.csv", frames);
  Recording r = Recording::open(tmp.path().string());
  EXPECT_TRUE(reportedAt(r.problems(), tmp.path() / "imu0" / "sensor.yaml", 1,
                         "rate_hz: '1e300' is not a rate in (0, 10000] Hz"))
      << joined(r.problems());
  EXPECT_TRUE(reportedAt(r.problems(), tmp.path() / "cam0" / "sensor.yaml", 5,
                         "rate_hz: '1e300' is not a rate in (0, 1000] Hz"))
      << joined(r.problems());
  EXPECT_EQ(r.camera().rate_hz, 0.0);
  EXPECT_NEAR(r.gyroRate_hz(), 200.0, 1e-6);  // from the readings instead
  RecordingItems items(std::move(r));
  StreamProcessor p(PipelineParams{}, TargetPlan{}, {}, {});
  while (auto item = items.next()) {
    if (!p.consume(std::move(*item))) break;
  }
  EXPECT_EQ(p.counts().undecodable, 3);
}

TEST(RecordingBounds, CamerasNoDeviceHasAreRefusedByLine) {
  const TempDir tmp;
  writeText(tmp.path() / "cam0" / "data.csv", "#timestamp [ns],filename\n");
  const fs::path yaml = tmp.path() / "cam0" / "sensor.yaml";
  auto refusal = [&](const std::string& text) {
    writeText(yaml, text);
    return replayErrorOf(tmp.path());
  };
  const std::string at3 = yaml.string() + ":3: ";
  EXPECT_EQ(refusal("%YAML:1.0\ncamera_model: pinhole\nresolution: [65536, 65536]\n"
                    "intrinsics: [50, 50, 32, 24]\n"),
            at3 + "resolution '[65536, 65536]' is not two whole numbers in 1..4096");
  const std::string head = "%YAML:1.0\nresolution: [640, 480]\nintrinsics: ";
  for (const char* k : {"[4.9e-324, 500, 320, 240]", "[1e308, 500, 320, 240]"}) {
    const std::string e = refusal(head + k + "\n");
    EXPECT_TRUE(e.starts_with(at3 + "intrinsics: fx ")) << e;
    EXPECT_NE(e.find("is not a focal length"), std::string::npos) << e;
  }
  const std::string cx = refusal(head + "[500, 500, 1e300, 240]\n");
  EXPECT_TRUE(cx.starts_with(at3 + "intrinsics: cx 1e+300 px is not a principal point")) << cx;
  const std::string d = refusal(head +
                                "[500, 500, 320, 240]\ndistortion_model: radtan\n"
                                "distortion_coefficients: [1e300, 0, 0, 0]\n");
  EXPECT_EQ(d,
            yaml.string() + ":5: distortion_coefficients: distortion k1 1e+300 is not within +-10");
}

TEST(RecordingBounds, AnOriginFarFromTheFramesIsIgnoredByLine) {
  const TempDir tmp;
  const fs::path yaml = tmp.path() / "cam0" / "sensor.yaml";
  writeText(yaml, kYaml +
                      "microsnap_origin_ns: 9223372036854775807\n"
                      "microsnap_start_wxyz: [1, 0, 0, 0]\n");
  writeText(tmp.path() / "cam0" / "data.csv", "#timestamp [ns],filename\n1000000000,a.png\n");
  writeText(tmp.path() / "cam0" / "data" / "a.png", "x");
  const Recording r = Recording::open(tmp.path().string());
  EXPECT_FALSE(r.camera().origin_ns.has_value());
  EXPECT_TRUE(reportedAt(r.problems(), yaml, 5, "more than a day from the recording's frames"))
      << joined(r.problems());
}

// A 20 MB file name was once echoed whole to stderr.
TEST(RecordingBounds, LongNamesAreCutInMessages) {
  std::vector<std::string> problems;
  const std::string name(20'000'000, 'a');
  const std::vector<FrameEntry> f =
      parseCameraCsv("#timestamp [ns],filename\n100," + name + "\n", "/r/cam0/data.csv", problems);
  EXPECT_TRUE(f.empty());
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_LT(problems[0].size(), 200u);
  EXPECT_NE(problems[0].find("longer than 255 bytes"), std::string::npos) << problems[0];
}

// Files that are not files: refused by name, never waited on or read without end.
TEST(RecordingBounds, FifosDirectoriesAndDevicesAreRefusedByName) {
  const TempDir tmp;
  writeText(tmp.path() / "cam0" / "data.csv", "#timestamp [ns],filename\n");
  const fs::path yaml = tmp.path() / "cam0" / "sensor.yaml";
  ASSERT_EQ(::mkfifo(yaml.c_str(), 0600), 0);
  EXPECT_EQ(replayErrorOf(tmp.path()),
            yaml.string() + ": is not a regular file (it holds the camera's intrinsics)");
  fs::remove(yaml);
  fs::create_directory(yaml);
  EXPECT_EQ(replayErrorOf(tmp.path()),
            yaml.string() + ": is not a regular file (it holds the camera's intrinsics)");
  fs::remove(yaml);
  fs::create_symlink("/dev/zero", yaml);
  EXPECT_EQ(replayErrorOf(tmp.path()),
            yaml.string() + ": is not a regular file (it holds the camera's intrinsics)");
  fs::remove(yaml);
  writeText(yaml, kYaml);
  // An image that is a FIFO is skipped at open, not read at replay.
  writeText(tmp.path() / "cam0" / "data.csv", "#timestamp [ns],filename\n100,a.png\n200,b.png\n");
  writeText(tmp.path() / "cam0" / "data" / "a.png", "x");
  ASSERT_EQ(::mkfifo((tmp.path() / "cam0" / "data" / "b.png").c_str(), 0600), 0);
  const Recording r = Recording::open(tmp.path().string());
  EXPECT_EQ(r.frames().size(), 1u);
  EXPECT_TRUE(reportedAt(r.problems(), tmp.path() / "cam0" / "data.csv", 3, "not a file"))
      << joined(r.problems());
  // A yaml far larger than any sensor file.
  fs::remove(yaml);
  {
    std::ofstream big(yaml, std::ios::binary);
    big << kYaml;
    big.seekp((2 << 20) - 1);
    big.put('\n');
  }
  EXPECT_NE(replayErrorOf(tmp.path()).find("more than the 1048576 such a file may have"),
            std::string::npos)
      << replayErrorOf(tmp.path());
}

}  // namespace
}  // namespace microsnap::app
