// Frames are decoded only when their header declares the camera's size, and a
// JPEG the decoder warns about is refused: libjpeg fills what it cannot read
// with grey and only prints "Corrupt JPEG data", which once changed graphs
// without a word.
#include "app/pipeline/image_decode.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/stream/item_source.h"
#include "app/recording/recording.h"
#include "app/stream/stream_processor.h"
#include "test_files.h"
#include "test_images.h"
#include "test_panorama.h"

namespace microsnap::app {
namespace {

using Refusal = DecodedImage::Refusal;

std::vector<std::uint8_t> encode(const cv::Mat& m, const std::string& ext, int quality = 90) {
  std::vector<std::uint8_t> out;
  cv::imencode(ext, m, out, {cv::IMWRITE_JPEG_QUALITY, quality});
  return out;
}

cv::Mat view(double yaw_deg) {
  return test::bundledPanorama().render(
      features::Orientation{features::degToRad(yaw_deg), features::degToRad(-5.0), 0.0});
}

// The decoder gives the very pixels OpenCV's does, so graphs stay the same
// whichever path decoded a frame (headless, live and replay digests agree).
TEST(ImageDecode, SamePixelsAsOpenCV) {
  for (const int quality : {50, 90, 100}) {
    for (const double yaw : {0.0, 77.0}) {
      const std::vector<std::uint8_t> jpeg = encode(view(yaw), ".jpg", quality);
      const DecodedImage d = decodeGray(jpeg, cv::Size(640, 480));
      ASSERT_EQ(d.refusal, Refusal::None) << d.why;
      const cv::Mat expected = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
      EXPECT_EQ(cv::norm(d.gray, expected, cv::NORM_INF), 0.0) << quality << " " << yaw;
    }
  }
  cv::Mat colour;
  cv::cvtColor(view(30), colour, cv::COLOR_GRAY2BGR);
  cv::circle(colour, {320, 240}, 80, {0, 90, 250}, -1);
  const std::vector<std::uint8_t> jpeg = encode(colour, ".jpg");
  const DecodedImage d = decodeGray(jpeg, cv::Size(640, 480));
  ASSERT_EQ(d.refusal, Refusal::None) << d.why;
  EXPECT_EQ(cv::norm(d.gray, cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE), cv::NORM_INF), 0.0);
  const std::vector<std::uint8_t> png = encode(view(10), ".png");
  const DecodedImage p = decodeGray(png, cv::Size(640, 480));
  ASSERT_EQ(p.refusal, Refusal::None) << p.why;
  EXPECT_EQ(cv::norm(p.gray, view(10), cv::NORM_INF), 0.0);
}

// A PNG header declaring 30000x30000 in a few bytes: refused from the header.
// (An 875 kB PNG of that size once took 934 MB and 5 s to decode before its
// size was checked.)
TEST(ImageDecode, TheDeclaredSizeIsCheckedBeforeDecoding) {
  std::vector<std::uint8_t> png = encode(cv::Mat(48, 64, CV_8UC1, cv::Scalar(7)), ".png");
  ASSERT_GE(png.size(), 24u);
  for (const int at : {16, 20}) {  // IHDR width, height: 30000 big-endian
    png[at] = 0;
    png[at + 1] = 0;
    png[at + 2] = 0x75;
    png[at + 3] = 0x30;
  }
  EXPECT_EQ(readImageHeader(png).width, 30000);
  DecodedImage d = decodeGray(png, cv::Size(640, 480));
  EXPECT_EQ(d.refusal, Refusal::WrongSize);
  EXPECT_EQ(d.why, "PNG declares 30000x30000, the camera is 640x480");

  // A JPEG's SOF0 patched to 30000x30000.
  std::vector<std::uint8_t> jpeg = encode(cv::Mat(48, 64, CV_8UC1, cv::Scalar(7)), ".jpg");
  std::size_t sof = 2;
  while (sof + 9 < jpeg.size() && !(jpeg[sof] == 0xFF && jpeg[sof + 1] == 0xC0)) ++sof;
  ASSERT_LT(sof + 9, jpeg.size());
  jpeg[sof + 5] = 0x75;  // height
  jpeg[sof + 6] = 0x30;
  jpeg[sof + 7] = 0x75;  // width
  jpeg[sof + 8] = 0x30;
  d = decodeGray(jpeg, cv::Size(640, 480));
  EXPECT_EQ(d.refusal, Refusal::WrongSize);
  EXPECT_EQ(d.why, "JPEG declares 30000x30000, the camera is 640x480");
}

TEST(ImageDecode, TruncatedOrCorruptJpegIsRefused) {
  const std::vector<std::uint8_t> good = encode(view(40), ".jpg");
  std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<long>(good.size() / 2));
  // OpenCV alone admits it (grey where the data ended), with a line on stderr.
  EXPECT_FALSE(cv::imdecode(cut, cv::IMREAD_GRAYSCALE).empty());
  DecodedImage d = decodeGray(cut, cv::Size(640, 480));
  EXPECT_EQ(d.refusal, Refusal::Corrupt);
  EXPECT_NE(d.why.find("corrupt JPEG data"), std::string::npos) << d.why;
  EXPECT_NE(d.why.find("Premature end"), std::string::npos) << d.why;
  EXPECT_TRUE(d.gray.empty());
  // A marker where entropy-coded data belongs.
  std::vector<std::uint8_t> marked = good;
  const std::size_t at = marked.size() / 2;
  marked[at] = 0xFF;
  marked[at + 1] = 0xD3;
  EXPECT_FALSE(cv::imdecode(marked, cv::IMREAD_GRAYSCALE).empty());
  d = decodeGray(marked, cv::Size(640, 480));
  EXPECT_EQ(d.refusal, Refusal::Corrupt) << d.why;
  EXPECT_NE(d.why.find("orrupt JPEG data"), std::string::npos) << d.why;
}

TEST(ImageDecode, OtherBytesAreNotImages) {
  const std::vector<std::vector<std::uint8_t>> bad = {
      {}, {0xFF}, {0xFF, 0xD8}, {0xFF, 0xD8, 0xFF}, {0x89, 'P', 'N', 'G'}, {'B', 'M', 0, 0, 0, 0}};
  for (const auto& bytes : bad) {
    const DecodedImage d = decodeGray(bytes, cv::Size(64, 48));
    EXPECT_EQ(d.refusal, Refusal::NotAnImage) << bytes.size() << ": " << d.why;
  }
  const std::vector<std::uint8_t> png = encode(view(0), ".png");
  const std::vector<std::uint8_t> cut(png.begin(), png.begin() + static_cast<long>(png.size() / 3));
  EXPECT_EQ(decodeGray(cut, cv::Size(640, 480)).refusal, Refusal::Corrupt);
}

// A recording with a truncated JPEG frame: named, skipped, counted.
TEST(ImageDecode, ReplaySkipsACorruptFrameByName) {
  const test::TempDir scratch;  // removed, with the recording, when the test ends
  const std::filesystem::path dir = scratch.path() / "recording";
  CameraInfo camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 554.3;
  camera.cx = 319.5;
  camera.cy = 239.5;
  camera.rate_hz = 20;
  std::string damaged;
  {
    RecordingWriter w(dir.string(), camera, 0);
    for (int i = 0; i < 4; ++i) {
      std::vector<std::uint8_t> jpeg = encode(view(3.0 * i), ".jpg");
      if (i == 2) jpeg.resize(jpeg.size() * 2 / 3);
      w.addFrame(1'000'000'000 + i * 50'000'000LL, jpeg, "jpg");
    }
    damaged = (dir / "cam0" / "data" / "1100000000.jpg").string();
  }
  RecordingItems items(Recording::open(dir.string()));
  std::vector<std::string> warnings;
  StreamProcessor p(PipelineParams{}, TargetPlan{}, {},
                    [&](const std::string& w) { warnings.push_back(w); });
  while (auto item = items.next()) {
    if (!p.consume(std::move(*item))) break;
  }
  EXPECT_EQ(p.counts().frames, 3);
  EXPECT_EQ(p.counts().undecodable, 1);
  ASSERT_EQ(warnings.size(), 2u);  // the note that there is no gyro, then the frame
  EXPECT_NE(warnings[1].find(damaged), std::string::npos) << warnings[1];
  EXPECT_NE(warnings[1].find("corrupt JPEG data"), std::string::npos) << warnings[1];
}

}  // namespace
}  // namespace microsnap::app
