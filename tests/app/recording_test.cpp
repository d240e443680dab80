// EuRoC/ASL recordings: the bundled excerpt reads as its files say, a recording written by
// RecordingWriter replays bit-exact, a writer killed at any byte leaves every complete line
// readable, and each kind of bad line is skipped with a message naming file and line.
#include "app/recording/recording.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

const fs::path kExcerpt = fs::path(MICROSNAP_TEST_EUROC) / "mav0";

std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

using test::TempDir;
using test::writeText;

bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

using test::joined;
using test::reported;

// A camera unlike the defaults in every field, with rates that only survive at 17 digits.
CameraInfo unusualCamera() {
  CameraInfo c;
  c.width = 641;
  c.height = 479;
  c.fx = 1000.0 / 3.0;
  c.fy = 2000.0 / 7.0;
  c.cx = 320.1;
  c.cy = 0.1 + 0.2;
  c.radtan = true;
  c.distortion = {-0.1 / 3.0, 1e-300, 4.9e-324, -0.0};
  c.rate_hz = 29.97;
  const double a = 0.3;  // a rotation about y, so T_BS is not the identity
  c.R_BS = cv::Matx33d(std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a));
  return c;
}

CameraInfo smallCamera() {
  CameraInfo c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 50;
  c.cx = 32;
  c.cy = 24;
  return c;
}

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

// ---------------------------------------------------------------- writer -> reader

struct Written {
  std::vector<std::int64_t> frame_ns;
  std::vector<std::vector<std::uint8_t>> images;
  std::vector<GyroEntry> gyro;
};

// A recording with `frames` images of random bytes and 10 gyro samples per frame, rates chosen
// to need every digit (thirds, tiny, subnormal, negative zero).
Written writeRecording(const fs::path& dir, const CameraInfo& camera, int frames) {
  std::mt19937_64 random(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::normal_distribution<double> rate(0.0, 0.5);
  Written w;
  RecordingWriter writer(dir.string(), camera, 200.0);
  std::int64_t t_ns = 1'700'000'000'123'456'789;
  for (int i = 0; i < frames; ++i, t_ns += 33'366'700) {
    std::vector<std::uint8_t> image(1000 + 37 * static_cast<std::size_t>(i));
    for (std::uint8_t& b : image) b = static_cast<std::uint8_t>(byte(random));
    writer.addFrame(t_ns, image, "jpg");
    w.frame_ns.push_back(t_ns);
    w.images.push_back(std::move(image));
    for (int k = 0; k < 10; ++k) {
      GyroEntry g{t_ns + 3'000'000 * k, {rate(random), rate(random) / 3.0, rate(random)}};
      if (k == 1) g.rate_rad_s = {-0.0, 1e-300, 4.9e-324};
      writer.addGyro(g.t_ns, g.rate_rad_s);
      w.gyro.push_back(g);
    }
  }
  EXPECT_EQ(writer.framesWritten(), frames);
  EXPECT_EQ(writer.gyroWritten(), 10 * frames);
  writer.close();
  return w;
}

TEST(RecordingRoundTrip, WriterThenReaderIsBitExact) {
  const TempDir tmp;
  const CameraInfo camera = unusualCamera();
  const Written w = writeRecording(tmp.path(), camera, 5);
  const Recording r = Recording::open(tmp.path().string());
  EXPECT_TRUE(r.problems().empty()) << joined(r.problems());
  const CameraInfo& c = r.camera();
  EXPECT_EQ(c.width, camera.width);
  EXPECT_EQ(c.height, camera.height);
  for (const auto& [got, want] : {std::pair{c.fx, camera.fx},
                                  {c.fy, camera.fy},
                                  {c.cx, camera.cx},
                                  {c.cy, camera.cy},
                                  {c.rate_hz, camera.rate_hz}}) {
    EXPECT_TRUE(sameBits(got, want)) << got << " vs " << want;
  }
  EXPECT_TRUE(c.radtan);
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(sameBits(c.distortion[k], camera.distortion[k])) << k;
  for (int k = 0; k < 9; ++k) EXPECT_TRUE(sameBits(c.R_BS.val[k], camera.R_BS.val[k])) << k;

  ASSERT_EQ(r.frames().size(), w.frame_ns.size());
  for (std::size_t i = 0; i < w.frame_ns.size(); ++i) {
    EXPECT_EQ(r.frames()[i].t_ns, w.frame_ns[i]);
    std::string error;
    const auto bytes = r.readFrame(i, &error);
    ASSERT_TRUE(bytes) << error;
    EXPECT_EQ(*bytes, w.images[i]) << i;
  }
  ASSERT_EQ(r.gyro().size(), w.gyro.size());
  for (std::size_t i = 0; i < w.gyro.size(); ++i) {
    EXPECT_EQ(r.gyro()[i].t_ns, w.gyro[i].t_ns);
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(sameBits(r.gyro()[i].rate_rad_s[k], w.gyro[i].rate_rad_s[k]))
          << i << "," << k << ": " << r.gyro()[i].rate_rad_s[k];
    }
  }
  EXPECT_EQ(r.gyroRate_hz(), 200.0);
}

TEST(RecordingRoundTrip, ImuWithoutSensorYamlIsTakenAsAlignedWithTheBody) {
  const TempDir tmp;
  const CameraInfo camera = unusualCamera();
  const Written w = writeRecording(tmp.path(), camera, 1);
  fs::remove(tmp.path() / "imu0" / "sensor.yaml");
  const Recording r = Recording::open(tmp.path().string());
  ASSERT_EQ(r.notes().size(), 1u);
  EXPECT_NE(r.notes()[0].find("imu0/sensor.yaml: missing"), std::string::npos) << r.notes()[0];
  ASSERT_EQ(r.gyro().size(), w.gyro.size());
  Eigen::Matrix3d R_BS_cam;
  for (int i = 0; i < 9; ++i) R_BS_cam(i / 3, i % 3) = camera.R_BS.val[i];
  for (std::size_t i = 0; i < w.gyro.size(); ++i) {
    const Eigen::Vector3d expected = R_BS_cam.transpose() * w.gyro[i].rate_rad_s;
    EXPECT_LT((r.gyro()[i].rate_rad_s - expected).norm(), 1e-15) << i;
  }
}

TEST(RecordingWriter, RefusesAFolderThatHoldsARecording) {
  const TempDir tmp;
  writeRecording(tmp.path(), smallCamera(), 2);
  const fs::path csv = tmp.path() / "cam0" / "data.csv";
  const std::string before = readText(csv);
  const std::string yamlBefore = readText(tmp.path() / "cam0" / "sensor.yaml");
  try {
    RecordingWriter again(tmp.path().string(), unusualCamera(), 100.0);
    FAIL() << "a second writer was allowed into " << tmp.path();
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find(csv.string()), std::string::npos) << e.what();
  }
  EXPECT_EQ(readText(csv), before);
  EXPECT_EQ(readText(tmp.path() / "cam0" / "sensor.yaml"), yamlBefore);

  writeText(tmp.path() / "euroc" / "mav0" / "cam0" / "data.csv", "#timestamp [ns],filename\n");
  EXPECT_THROW(RecordingWriter((tmp.path() / "euroc").string(), unusualCamera(), 0.0),
               RecordingError);
}

TEST(RecordingWriter, WithoutGyroWritesNoImuAndTheReaderSaysSo) {
  const TempDir tmp;
  RecordingWriter writer(tmp.path().string(), smallCamera(), 0.0);
  const std::vector<std::uint8_t> image{0xff, 0xd8, 0xff, 0xd9};
  writer.addFrame(10, image, "jpg");
  EXPECT_THROW(writer.addGyro(11, Eigen::Vector3d::Zero()), std::logic_error);
  writer.close();
  EXPECT_FALSE(fs::exists(tmp.path() / "imu0"));
  const Recording r = Recording::open(tmp.path().string());
  EXPECT_EQ(r.frames().size(), 1u);
  EXPECT_FALSE(r.hasGyro());
  EXPECT_EQ(r.gyroRate_hz(), 0.0);
  EXPECT_TRUE(r.problems().empty());
  ASSERT_EQ(r.notes().size(), 1u);
  EXPECT_NE(r.notes()[0].find("imu0/data.csv"), std::string::npos) << r.notes()[0];
}

TEST(RecordingWriter, RejectsBadArgumentsAndKeepsWhatWasWritten) {
  const TempDir tmp;
  RecordingWriter writer(tmp.path().string(), smallCamera(), 100.0);
  const std::vector<std::uint8_t> image{1, 2, 3};
  writer.addFrame(100, image, "jpg");
  EXPECT_THROW(writer.addFrame(100, image, "jpg"), std::invalid_argument);  // not after
  EXPECT_THROW(writer.addFrame(-1, image, "jpg"), std::invalid_argument);
  EXPECT_THROW(writer.addFrame(200, image, "../x"), std::invalid_argument);
  writer.addGyro(100, {1, 2, 3});
  EXPECT_THROW(writer.addGyro(90, {1, 2, 3}), std::invalid_argument);
  EXPECT_THROW(writer.addGyro(110, {std::nan(""), 0, 0}), std::invalid_argument);
  writer.close();
  EXPECT_THROW(writer.addFrame(300, image, "jpg"), std::logic_error);
  const Recording r = Recording::open(tmp.path().string());
  EXPECT_EQ(r.frames().size(), 1u);
  EXPECT_EQ(r.gyro().size(), 1u);
  EXPECT_TRUE(r.problems().empty()) << joined(r.problems());
  EXPECT_THROW(RecordingWriter((tmp.path() / "b").string(), CameraInfo{}, 0.0),
               std::invalid_argument);
  CameraInfo sheared = smallCamera();
  sheared.R_BS(0, 1) = 0.5;
  EXPECT_THROW(RecordingWriter((tmp.path() / "c").string(), sheared, 0.0), std::invalid_argument);
}

// ---------------------------------------------------------------- a writer killed mid-line

// The byte offset where the last `n` lines of `text` begin.
std::size_t startOfLastLines(const std::string& text, int n) {
  std::size_t pos = text.size() - 1;  // the final '\n'
  for (int i = 0; i < n; ++i) pos = text.rfind('\n', pos - 1);
  return pos + 1;
}

int lineEnds(std::string_view text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(KilledWriter, CameraCsvCutAtAnyByteKeepsTheCompleteLines) {
  const TempDir tmp;
  const Written w = writeRecording(tmp.path(), smallCamera(), 4);
  const fs::path csv = tmp.path() / "cam0" / "data.csv";
  const std::string full = readText(csv);
  for (std::size_t cut = startOfLastLines(full, 2); cut <= full.size(); ++cut) {
    const std::string kept = full.substr(0, cut);
    writeText(csv, kept);
    const Recording r = Recording::open(tmp.path().string());
    const int complete = lineEnds(kept) - 1;  // less the header
    ASSERT_EQ(static_cast<int>(r.frames().size()), complete) << "cut at " << cut;
    for (int i = 0; i < complete; ++i) EXPECT_EQ(r.frames()[i].t_ns, w.frame_ns[i]);
    if (kept.back() == '\n') {
      EXPECT_TRUE(r.problems().empty()) << "cut at " << cut << ": " << joined(r.problems());
    } else {
      ASSERT_EQ(r.problems().size(), 1u) << "cut at " << cut;
      EXPECT_TRUE(reported(r.problems(), csv.string(), complete + 2, "incomplete"))
          << joined(r.problems());
    }
  }
}

TEST(KilledWriter, ImuCsvCutAtAnyByteKeepsTheCompleteLines) {
  const TempDir tmp;
  const Written w = writeRecording(tmp.path(), smallCamera(), 2);
  const fs::path csv = tmp.path() / "imu0" / "data.csv";
  const std::string full = readText(csv);
  for (std::size_t cut = startOfLastLines(full, 2); cut <= full.size(); ++cut) {
    const std::string kept = full.substr(0, cut);
    writeText(csv, kept);
    const Recording r = Recording::open(tmp.path().string());
    const int complete = lineEnds(kept) - 1;
    ASSERT_EQ(static_cast<int>(r.gyro().size()), complete) << "cut at " << cut;
    const GyroEntry& last = r.gyro().back();
    EXPECT_EQ(last.t_ns, w.gyro[complete - 1].t_ns);
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(sameBits(last.rate_rad_s[k], w.gyro[complete - 1].rate_rad_s[k]));
    }
    EXPECT_EQ(r.problems().size(), kept.back() == '\n' ? 0u : 1u) << "cut at " << cut;
    if (kept.back() != '\n') {
      EXPECT_TRUE(reported(r.problems(), csv.string(), complete + 2, "incomplete"));
    }
  }
}

TEST(KilledWriter, ImageWithoutItsRowIsIgnored) {
  // Killed after an image was renamed into place (or while it had its temporary name) but
  // before its row was appended: the recording ends at the frame before.
  const TempDir tmp;
  const Written w = writeRecording(tmp.path(), smallCamera(), 2);
  writeText(tmp.path() / "cam0" / "data" / "9000000000000000000.jpg", "orphan");
  writeText(tmp.path() / "cam0" / "data" / ".9000000000000000001.jpg.tmp", "half");
  const Recording r = Recording::open(tmp.path().string());
  EXPECT_EQ(r.frames().size(), w.frame_ns.size());
  EXPECT_TRUE(r.problems().empty()) << joined(r.problems());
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
