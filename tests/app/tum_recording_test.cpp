// TUM RGB-D sequences replayed as EuRoC recordings are: a virtual camera's
// run written in both layouts reads to the same frames and truth and maps to
// the same graph; TUM's calibration comes by the sequence's name; every bad
// row of rgb.txt and groundtruth.txt is skipped by line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "app/pipeline/pipeline.h"
#include "app/recording/recording.h"
#include "app/simulation/experiment.h"
#include "app/simulation/script.h"
#include "app/stream/item_source.h"
#include "app/stream/stream_processor.h"
#include "net/protocol.h"
#include "test_errors.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using test::writeText;

// "1000000000.041666667": ns as TUM's seconds with 9 decimals.
std::string tumSeconds(std::int64_t t_ns) {
  char b[40];
  std::snprintf(b, sizeof b, "%lld.%09lld", static_cast<long long>(t_ns / 1'000'000'000),
                static_cast<long long>(t_ns % 1'000'000'000));
  return b;
}

// The EuRoC recording at `euroc` rewritten as a TUM sequence at `tum`.
void writeAsTum(const Recording& euroc, const fs::path& tum) {
  fs::create_directories(tum / "rgb");
  std::ostringstream list, truth;
  list << "# color images\n# file: 'synthetic'\n# timestamp filename\n";
  for (const FrameEntry& f : euroc.frames()) {
    const std::string name = "rgb/" + tumSeconds(f.t_ns) + ".jpg";
    fs::copy_file(f.file, tum / name);
    list << tumSeconds(f.t_ns) << " " << name << "\n";
  }
  truth << "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  for (const TruthEntry& e : euroc.truth()) {
    const Eigen::Quaterniond& q = e.bodyToWorld;
    char row[200];
    std::snprintf(row, sizeof row, "%s 0 0 0 %.17g %.17g %.17g %.17g\n", tumSeconds(e.t_ns).c_str(),
                  q.x(), q.y(), q.z(), q.w());
    truth << row;
  }
  writeText(tum / "rgb.txt", list.str());
  writeText(tum / "groundtruth.txt", truth.str());
}

// A recording through the processing without its gyro: the graph's digest.
std::string digestWithoutGyro(const Recording& r) {
  RecordingItems items{Recording(r)};
  StreamProcessor p(PipelineParams{}, {}, {}, {});
  while (auto item = items.next()) {
    if (std::holds_alternative<net::GyroItem>(*item)) continue;
    if (auto* h = std::get_if<net::HelloItem>(&*item)) h->hello.gyroRate_hz = 0;
    if (!p.consume(std::move(*item))) break;
  }
  return p.pipeline() ? graphDigest(p.pipeline()->stage().graph()) : "";
}

TEST(TumRecording, AVirtualCamerasRunReadsAndMapsAsItsEurocRecording) {
  const TempDir tmp;
  const fs::path euroc = tmp.path() / "euroc";
  const HeadlessScript script =
      loadScript(std::string(MICROSNAP_TEST_SCRIPTS) + "/short-turn.msnap");
  (void)runExperiment(script, {}, euroc.string());
  const Recording e = Recording::open(euroc.string());
  ASSERT_GT(e.frames().size(), 30u);
  ASSERT_EQ(e.truth().size(), e.frames().size());
  const fs::path tum = tmp.path() / "rgbd_dataset_synthetic";
  writeAsTum(e, tum);
  const Recording t = Recording::open(tum.string(), (euroc / "cam0" / "sensor.yaml").string());
  EXPECT_TRUE(t.problems().empty()) << test::joined(t.problems());
  EXPECT_FALSE(t.hasGyro());
  ASSERT_EQ(t.frames().size(), e.frames().size());
  ASSERT_EQ(t.truth().size(), e.truth().size());
  for (std::size_t i = 0; i < e.frames().size(); ++i) {
    ASSERT_EQ(t.frames()[i].t_ns, e.frames()[i].t_ns) << "exact to the ns: " << i;
    const auto qe = e.trueCameraToWorld(e.frames()[i].t_ns);
    const auto qt = t.trueCameraToWorld(t.frames()[i].t_ns);
    ASSERT_TRUE(qe && qt);
    EXPECT_LT(qe->angularDistance(*qt), 1e-12);
  }
  EXPECT_EQ(t.camera().fx, e.camera().fx);
  const std::string digest = digestWithoutGyro(t);
  EXPECT_FALSE(digest.empty());
  EXPECT_EQ(digest, digestWithoutGyro(e));
}

TEST(TumRecording, TheCameraComesByTheSequencesNameOrNotAtAll) {
  const auto fr1 = tumCamera("rgbd_dataset_freiburg1_xyz");
  ASSERT_TRUE(fr1);
  EXPECT_EQ(fr1->width, 640);
  EXPECT_EQ(fr1->fx, 517.3);
  EXPECT_EQ(fr1->cy, 255.3);
  EXPECT_TRUE(fr1->radtan);
  EXPECT_EQ(fr1->distortion[0], 0.2624);
  EXPECT_EQ(fr1->k3, 1.1633);
  const auto fr3 = tumCamera("rgbd_dataset_freiburg3_long_office_household");
  ASSERT_TRUE(fr3);
  EXPECT_EQ(fr3->fx, 535.4);
  EXPECT_FALSE(fr3->radtan) << "freiburg3's images are undistorted already";
  EXPECT_FALSE(tumCamera("my_sequence"));
  const TempDir tmp;
  writeText(tmp.path() / "my_sequence" / "rgb.txt", "1.0 rgb/1.png\n");
  EXPECT_EQ(test::messageOf<RecordingError>(
                [&] { (void)Recording::open((tmp.path() / "my_sequence").string()); }),
            (tmp.path() / "my_sequence").string() +
                ": a TUM RGB-D sequence whose camera its name does not tell "
                "(rgbd_dataset_freiburg1|2|3_...): give the camera as a sensor.yaml (--camera "
                "FILE)");
  writeText(tmp.path() / "rgbd_dataset_freiburg2_desk" / "rgb.txt", "1.0 rgb/1.png\n");
  const Recording r = Recording::open((tmp.path() / "rgbd_dataset_freiburg2_desk").string());
  EXPECT_EQ(r.camera().fx, 520.9);
  EXPECT_EQ(r.camera().k3, 0.9172);
  EXPECT_NE(test::joined(r.notes()).find("TUM's calibration of freiburg2"), std::string::npos);
}

// freiburg1's 5-term lens reaches the processing whole (k3 too), bounded as
// the other terms are; no hello with a k3 goes on the wire.
TEST(TumRecording, TheFiveTermLensIsUndistortedAndNeverSent) {
  const CameraInfo c = *tumCamera("rgbd_dataset_freiburg1_desk");
  features::PinholeCamera camera;
  copyIntrinsics(c, camera);
  Pipeline pipeline(camera, PipelineParams{}, StreamOrigin{});
  EXPECT_NO_THROW(pipeline.setLensDistortion(c.distortion, c.k3));
  for (const double k3 : {11.0, -11.0, std::nan(""), 1e308 * 10}) {
    EXPECT_EQ(test::messageOf<std::invalid_argument>(
                  [&] { pipeline.setLensDistortion(c.distortion, k3); })
                  .rfind("camera: distortion k3 ", 0),
              0u)
        << k3;
  }
  net::Hello h;
  copyIntrinsics(c, h);
  h.radtan = true;
  h.distortion = c.distortion;
  h.k3 = c.k3;
  net::Header header;
  header.type = net::MessageType::Hello;
  EXPECT_THROW((void)net::encode(header, h, {}), std::invalid_argument);
  h.k3 = 0;
  EXPECT_NO_THROW((void)net::encode(header, h, {}));
}

TEST(TumRecording, EveryBadRowIsSkippedByLine) {
  std::vector<std::string> problems;
  const std::string list =
      "# color images\n"
      "1305031102.175304 rgb/a.png\n"            // 2: good
      "1305031102.2 rgb/b.png extra\n"           // 3: three fields
      "nan rgb/c.png\n"                          // 4
      "1305031102.1234567891 rgb/d.png\n"        // 5: 10 decimals
      "99999999999999999999 rgb/e.png\n"         // 6: out of range
      "1305031102.3 ../outside.png\n"            // 7
      "1305031102.4 /etc/passwd\n"               // 8
      "1305031102.5 rgb//f.png\n"                // 9
      "1305031102.1 rgb/g.png\n"                 // 10: not after line 2
      "-5.0 rgb/h.png\n"                         // 11
      "1305031102. rgb/i.png\n"                  // 12
      "1305031102.6\trgb/j.png";                 // 13: good, tab, no final newline
  const auto frames = parseTumImageList(list, "/s/rgb.txt", problems);
  ASSERT_EQ(frames.size(), 2u) << test::joined(problems);
  EXPECT_EQ(frames[0].t_ns, 1305031102175304000);
  EXPECT_EQ(frames[0].file, "/s/rgb/a.png");
  EXPECT_EQ(frames[1].t_ns, 1305031102600000000);
  using test::reported;
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 3, "expected 'timestamp filename', got 3"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 4, "is not a time in seconds"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 5, "more than 9 decimals"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 6, "out of range"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 7, "not a path inside the sequence's folder"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 8, "not a path inside the sequence's folder"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 9, "not a path inside the sequence's folder"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 10, "is not after"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 11, "is not a time in seconds"));
  EXPECT_TRUE(reported(problems, "/s/rgb.txt", 12, "is not a time in seconds"));

  problems.clear();
  const std::string truth =
      "# timestamp tx ty tz qx qy qz qw\n"
      "1305031102.17 1 2 3 0 0 0 1\n"             // 2: good, identity
      "1305031102.18 1 2 3 0 0 0 2\n"             // 3: norm 2
      "1305031102.19 1 2 3 0 0 nan 1\n"           // 4
      "1305031102.20 1 2 3 0 0 1e999 1\n"         // 5
      "1305031102.21 1 2 3 0 0 0\n"               // 6: 7 fields
      "1305031102.22 0 0 0 0 0.7071067811865476 0 0.7071067811865476\n";  // 7: good
  const auto rows = parseTumTruth(truth, "/s/groundtruth.txt", problems);
  ASSERT_EQ(rows.size(), 2u) << test::joined(problems);
  EXPECT_TRUE(rows[0].bodyToWorld.isApprox(Eigen::Quaterniond::Identity()));
  EXPECT_NEAR(rows[1].bodyToWorld.y(), 0.7071067811865476, 1e-15) << "qx qy qz qw order";
  EXPECT_TRUE(reported(problems, "/s/groundtruth.txt", 3, "norm is 2.000000"));
  EXPECT_TRUE(reported(problems, "/s/groundtruth.txt", 4, "is not a finite number"));
  EXPECT_TRUE(reported(problems, "/s/groundtruth.txt", 5, "is not a finite number"));
  EXPECT_TRUE(reported(problems, "/s/groundtruth.txt", 6, "got 7 field(s)"));
}

}  // namespace
}  // namespace microsnap::app
