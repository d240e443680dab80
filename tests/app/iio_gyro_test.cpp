// A Linux IIO gyroscope through sysfs, against a fake device tree written by
// the test: (raw + offset) * scale, the first gyroscope found for "auto", and
// each missing or broken file named.
#include "app/send/iio_gyro.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <limits>
#include <thread>

#include "test_errors.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

// An IIO gyroscope's attributes under `dir`, as the kernel writes them.
void writeIioGyro(const fs::path& dir, const std::string& x, const std::string& y,
                  const std::string& z) {
  test::writeText(dir / "name", "bmi160\n");
  test::writeText(dir / "in_anglvel_x_raw", x + "\n");
  test::writeText(dir / "in_anglvel_y_raw", y + "\n");
  test::writeText(dir / "in_anglvel_z_raw", z + "\n");
  test::writeText(dir / "in_anglvel_scale", "0.001064724\n");
}

std::string iioError(const std::function<void()>& call) {
  return test::messageOf<std::runtime_error>(call);
}

TEST(IioGyro, RatesAreRawPlusOffsetTimesScale) {
  const test::TempDir tmp;
  const fs::path dev = tmp.path() / "iio:device0";
  writeIioGyro(dev, "100", "-200", "0");
  test::writeText(dev / "in_anglvel_x_offset", "5\n");
  const IioGyro gyro(dev.string());
  const std::array<double, 3> r = gyro.read();
  EXPECT_DOUBLE_EQ(r[0], 105 * 0.001064724);
  EXPECT_DOUBLE_EQ(r[1], -200 * 0.001064724);
  EXPECT_DOUBLE_EQ(r[2], 0);
  // Each read reads the raw values again.
  test::writeText(dev / "in_anglvel_z_raw", "-1000\n");
  EXPECT_DOUBLE_EQ(gyro.read()[2], -1000 * 0.001064724);
  // A scale of the axis's own is taken before the shared one.
  test::writeText(dev / "in_anglvel_y_scale", "0.5");
  EXPECT_DOUBLE_EQ(IioGyro(dev.string()).read()[1], -100);
}

TEST(IioGyro, AutoTakesTheFirstDeviceWithAnAngularRate) {
  const test::TempDir tmp;
  test::writeText(tmp.path() / "iio:device0" / "in_accel_x_raw", "12\n");  // an accelerometer
  writeIioGyro(tmp.path() / "iio:device10", "1", "1", "1");
  writeIioGyro(tmp.path() / "iio:device2", "2", "2", "2");
  const IioGyro gyro("auto", tmp.path().string());
  EXPECT_EQ(fs::path(gyro.device()).filename(), "iio:device2");
  EXPECT_DOUBLE_EQ(gyro.read()[0], 2 * 0.001064724);
  const test::TempDir empty;
  EXPECT_EQ(iioError([&] { (void)IioGyro("auto", empty.path().string()); }),
            "--gyro-iio auto: no IIO device under " + empty.path().string() +
                " has in_anglvel_x_raw (a gyroscope)");
}

TEST(IioGyro, AMissingOrBrokenFileIsNamed) {
  const test::TempDir tmp;
  const fs::path dev = tmp.path() / "iio:device0";
  const std::string d = dev.string();
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }), "IIO device '" + d + "' is not a folder");
  writeIioGyro(dev, "1", "2", "3");
  fs::remove(dev / "in_anglvel_scale");
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }),
            "IIO device '" + d + "': neither " + d + "/in_anglvel_scale nor " + d +
                "/in_anglvel_x_scale (the scale to rad/s) is there");
  writeIioGyro(dev, "1", "two", "3");
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }), d + "/in_anglvel_y_raw: 'two' is not a number");
  writeIioGyro(dev, "1", "2", "");
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }), d + "/in_anglvel_z_raw: '' is not a number");
  writeIioGyro(dev, "1", "2", "nan");
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }), d + "/in_anglvel_z_raw: 'nan' is not a number");
  writeIioGyro(dev, "1", "2", std::string(100, '1'));
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }),
            d + "/in_anglvel_z_raw holds more than the 64 bytes of a number");
  writeIioGyro(dev, "1", "2", "3");
  fs::remove(dev / "in_anglvel_x_raw");
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }),
            "cannot read " + d + "/in_anglvel_x_raw: No such file or directory");
  fs::create_directory(dev / "in_anglvel_x_raw");
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }), d + "/in_anglvel_x_raw is not a regular file");
  fs::remove(dev / "in_anglvel_x_raw");
  ASSERT_EQ(::mkfifo((dev / "in_anglvel_x_raw").c_str(), 0600), 0);  // never waited on
  EXPECT_EQ(iioError([&] { (void)IioGyro(d); }), d + "/in_anglvel_x_raw is not a regular file");
}

TEST(IioGyroFeed, PollsTheDeviceIntoTheCameraFrame) {
  const test::TempDir tmp;
  const fs::path dev = tmp.path() / "iio:device0";
  writeIioGyro(dev, "1000", "2000", "3000");
  IioGyroFeed feed(IioGyro(dev.string()), 200, parseAxisMap("-y,-x,-z"));
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (feed.counts().readings < 3 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const std::vector<net::GyroReading> r = feed.take(std::numeric_limits<std::int64_t>::max());
  ASSERT_GE(r.size(), 3u);
  EXPECT_DOUBLE_EQ(r[0].rate_rad_s[0], -2000 * 0.001064724);
  EXPECT_DOUBLE_EQ(r[0].rate_rad_s[1], -1000 * 0.001064724);
  EXPECT_DOUBLE_EQ(r[0].rate_rad_s[2], -3000 * 0.001064724);
  for (std::size_t i = 1; i < r.size(); ++i) EXPECT_LT(r[i - 1].t_ns, r[i].t_ns);
  EXPECT_EQ(feed.summary().rfind("gyro from IIO " + dev.string() + ": ", 0), 0u) << feed.summary();
}

}  // namespace
}  // namespace microsnap::app
