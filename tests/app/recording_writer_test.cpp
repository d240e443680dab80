// EuRoC/ASL recordings written: bit-exact through the reader, and a writer killed at any byte.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "app/recording/recording.h"
#include "recording_test_support.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

using recording_test_support::readText;
using recording_test_support::smallCamera;
using recording_test_support::writeRecording;
using recording_test_support::Written;

using test::TempDir;
using test::writeText;

bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

using test::joined;
using test::reported;

int lineEndsIn(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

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

// ---------------------------------------------------------------- writer -> reader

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

// A virtual camera's truth written beside its frames reads back as the
// recording's ground truth, to the bit of its 17 digits.
TEST(RecordingWriter, TruthRoundTripsAsTheGroundTruth) {
  const TempDir tmp;
  RecordingWriter writer(tmp.path().string(), smallCamera(), 0.0);
  const std::vector<std::uint8_t> image{0xff, 0xd8, 0xff, 0xd9};
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0, 1, 0)));
  writer.addFrame(1'000'000'000, image, "jpg");
  writer.addTruth(1'000'000'000, a);
  writer.addFrame(1'040'000'000, image, "jpg");
  writer.addTruth(1'040'000'000, b);
  writer.close();
  const Recording r = Recording::open(tmp.path().string());
  EXPECT_TRUE(r.problems().empty()) << joined(r.problems());
  ASSERT_EQ(r.truth().size(), 2u);
  const auto q0 = r.trueCameraToWorld(1'000'000'000);
  const auto q1 = r.trueCameraToWorld(1'040'000'000);
  ASSERT_TRUE(q0 && q1);
  EXPECT_LT(q0->angularDistance(a), 1e-12);
  EXPECT_LT(q1->angularDistance(b), 1e-12);
}

// A truth that is not a rotation, or out of time order, is refused and what
// was written stays readable.
TEST(RecordingWriter, RefusesATruthThatIsNoRotation) {
  const TempDir tmp;
  RecordingWriter writer(tmp.path().string(), smallCamera(), 0.0);
  writer.addTruth(100, Eigen::Quaterniond::Identity());
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(writer.addTruth(200, Eigen::Quaterniond(nan, 0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(writer.addTruth(200, Eigen::Quaterniond(inf, 0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(writer.addTruth(200, Eigen::Quaterniond(2, 0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(writer.addTruth(200, Eigen::Quaterniond(0, 0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(writer.addTruth(100, Eigen::Quaterniond::Identity()), std::invalid_argument);
  EXPECT_THROW(writer.addTruth(-5, Eigen::Quaterniond::Identity()), std::invalid_argument);
  writer.close();
  EXPECT_THROW(writer.addTruth(300, Eigen::Quaterniond::Identity()), std::logic_error);
  const std::string csv =
      readText(tmp.path() / "state_groundtruth_estimate0" / "data.csv");
  EXPECT_EQ(lineEndsIn(csv), 2) << csv;  // the header and the one good row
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

}  // namespace
}  // namespace microsnap::app
