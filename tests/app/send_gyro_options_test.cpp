// microsnap-send's gyroscope options: combinations that make no sense are
// refused (exit 2) with a message naming the option, before any camera or
// socket is opened.
#include <gtest/gtest.h>

#include "app/send/send.h"

namespace microsnap::app {
namespace {

// The exit code and what microsnap-send says on standard error.
std::pair<int, std::string> sendWith(const std::vector<std::string>& args) {
  testing::internal::CaptureStderr();
  const int code = runSendCommand(args);
  return {code, testing::internal::GetCapturedStderr()};
}

TEST(SendGyroOptions, WhatMakesNoSenseIsRefusedAndNamed) {
  const std::vector<std::string> camera = {"--camera", "0"};
  const std::vector<std::string> udp = {"--camera",      "0",  "--gyro-udp", "5601",
                                        "--gyro-format", "csv"};
  auto with = [](std::vector<std::string> args, const std::vector<std::string>& more) {
    args.insert(args.end(), more.begin(), more.end());
    return args;
  };
  const std::pair<std::vector<std::string>, std::string> refused[] = {
      {{"--images", ".", "--gyro-udp", "5601", "--gyro-format", "csv"},
       "error: microsnap-send: --gyro-udp and --gyro-iio go with --camera"},
      {{"--video", "a.avi", "--gyro-iio", "auto"}, "go with --camera"},
      {with(udp, {"--gyro-iio", "auto"}), "give one gyroscope, --gyro-udp or --gyro-iio"},
      {with(camera, {"--gyro-format", "csv"}), "--gyro-format goes with --gyro-udp"},
      {with(camera, {"--gyro-iio", "auto", "--gyro-units", "deg"}),
       "--gyro-units goes with --gyro-udp"},
      {with(camera, {"--gyro-bind", "127.0.0.1"}), "--gyro-bind goes with --gyro-udp"},
      {with(camera, {"--gyro-axes", "x,-y,-z"}), "--gyro-axes goes with --gyro-udp or --gyro-iio"},
      {with(camera, {"--gyro-rate", "200"}), "--gyro-rate goes with --gyro-udp or --gyro-iio"},
      {with(camera, {"--gyro-udp", "0", "--gyro-format", "csv"}),
       "--gyro-udp expects a whole number in 1..65535, got '0'"},
      {with(camera, {"--gyro-udp", "65536", "--gyro-format", "csv"}),
       "--gyro-udp expects a whole number in 1..65535, got '65536'"},
      {with(camera, {"--gyro-udp", "5601"}),
       "--gyro-udp needs --gyro-format sensorstream, hyperimu or csv"},
      {with(camera, {"--gyro-udp", "5601", "--gyro-format", "json"}),
       "--gyro-udp needs --gyro-format sensorstream, hyperimu or csv, got 'json'"},
      {with(udp, {"--gyro-columns", "4"}), "--gyro-columns goes with --gyro-format hyperimu"},
      {with(camera, {"--gyro-udp", "5601", "--gyro-format", "hyperimu", "--gyro-columns", "-1"}),
       "--gyro-columns expects a whole number in 0..511, got '-1'"},
      {with(udp, {"--gyro-units", "rpm"}), "--gyro-units expects rad or deg, got 'rpm'"},
      {with(udp, {"--gyro-bind", "phone.local"}),
       "--gyro-bind expects an IP address, got 'phone.local'"},
      {with(udp, {"--gyro-rate", "5000"}), "--gyro-rate expects a number in [1, 2000]"},
      {with(udp, {"--gyro-axes", "x,y,-z"}),
       "--gyro-axes 'x,y,-z' is a mirror image (determinant -1), not a rotation"},
      {with(camera, {"--gyro-iio", "auto", "--gyro-axes", "x,y"}),
       "--gyro-axes 'x,y' is not three signed axes such as x,-y,-z"},
  };
  for (const auto& [args, why] : refused) {
    const auto [code, err] = sendWith(args);
    EXPECT_EQ(code, 2) << err;
    EXPECT_NE(err.find(why), std::string::npos) << "expected '" << why << "' in:\n" << err;
  }
}

TEST(SendGyroOptions, TheUsageSaysHowToGiveAGyroscope) {
  testing::internal::CaptureStdout();
  EXPECT_EQ(runSendCommand({"--help"}), 0);
  const std::string usage = testing::internal::GetCapturedStdout();
  for (const char* option : {"--gyro-udp PORT", "--gyro-format F", "--gyro-columns N|auto",
                             "--gyro-units rad|deg", "--gyro-bind ADDR", "--gyro-iio DEVICE",
                             "--gyro-rate HZ", "--gyro-axes X,Y,Z", "docs/PHONE_GYRO.md"}) {
    EXPECT_NE(usage.find(option), std::string::npos) << option;
  }
}

}  // namespace
}  // namespace microsnap::app
