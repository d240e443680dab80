// microsnap-send's sources: the stream keeps the source's aspect unless told
// otherwise (752x480 EuRoC frames were once stretched to 640x480: fx 390, fy 457).
#include "app/send/send.h"

#include <gtest/gtest.h>

#include "features/camera_model.h"
#include "net/protocol.h"
#include "net/sender.h"

namespace microsnap::app {
namespace {

// The hello and the report of streaming `config` into a tap (no socket).
std::pair<net::Hello, SendReport> send(SendConfig config) {
  net::Sender sender("127.0.0.1", 9, net::Key{});
  std::optional<net::Hello> hello;
  sender.setTap([&](std::vector<std::uint8_t> datagram) {
    const net::Decoded d = net::decode(datagram, net::Key{});
    if (!hello && d.message) {
      if (const auto* h = std::get_if<net::Hello>(&d.message->payload)) hello = *h;
    }
  });
  config.speed = 100;
  const SendReport report = runSend(config, &sender);
  EXPECT_TRUE(hello.has_value());
  return {hello.value_or(net::Hello{}), report};
}

TEST(SendSources, ARecordingKeepsItsAspect) {
  SendConfig c;
  c.source = SendConfig::Source::Recording;
  c.location = MICROSNAP_TEST_EUROC;
  const auto [h, report] = send(c);
  EXPECT_EQ(h.width, 640);
  EXPECT_EQ(h.height, 409);  // 752x480 scaled by 640/752
  // EuRoC's cam0: fx 458.654, fy 457.296; the same ratio after the scaling.
  EXPECT_NEAR(h.fx / h.fy, 458.654 / 457.296, 0.003);
  EXPECT_NEAR(h.fx, 458.654 * 640 / 752, 0.01);
  EXPECT_EQ(report.frames, 6);
  for (const std::string& p : report.problems) EXPECT_EQ(p.find("stretches"), std::string::npos);
}

TEST(SendSources, AnImageFolderKeepsItsAspectWithSquarePixels) {
  SendConfig c;
  c.source = SendConfig::Source::Images;
  c.location = std::string(MICROSNAP_TEST_EUROC) + "/mav0/cam0/data";
  c.hfov_deg = 60;
  const auto [h, report] = send(c);
  EXPECT_EQ(h.width, 640);
  EXPECT_EQ(h.height, 409);
  EXPECT_NEAR(h.fx / h.fy, 1.0, 0.003);
  EXPECT_NEAR(h.fx, 0.5 * 640 / std::tan(features::degToRad(30.0)), 1.0);
  EXPECT_EQ(report.frames, 6);
}

TEST(SendSources, AnExplicitSizeIsKeptAndAStretchIsSaid) {
  SendConfig c;
  c.source = SendConfig::Source::Recording;
  c.location = MICROSNAP_TEST_EUROC;
  c.width = 640;
  c.height = 480;
  const auto [h, report] = send(c);
  EXPECT_EQ(h.width, 640);
  EXPECT_EQ(h.height, 480);
  ASSERT_FALSE(report.problems.empty());
  EXPECT_NE(report.problems[0].find("stretches the source's 752x480"), std::string::npos)
      << report.problems[0];
}

TEST(SendSources, SmallSourcesAreNotScaledUp) {
  SendConfig c;
  EXPECT_EQ(streamSize({320, 240}, c), cv::Size(320, 240));
  EXPECT_EQ(streamSize({1920, 1080}, c), cv::Size(640, 360));
  EXPECT_EQ(streamSize({480, 1000}, c), cv::Size(230, 480));
  c.width = 100;
  c.height = 50;
  EXPECT_EQ(streamSize({1920, 1080}, c), cv::Size(100, 50));
}

}  // namespace
}  // namespace microsnap::app
