// The lines phone sensor apps send, parsed: readings where the format puts
// the gyro, every other line refused with its reason, never a crash.  The
// HyperIMU lines follow its documentation and HIMUServer's sample files;
// the Sensorstream lines follow that app's documentation as remembered.
#include "app/send/gyro_lines.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "test_errors.h"

namespace microsnap::app {
namespace {

GyroLine lineOf(std::string_view text, GyroFormat format, int column = -1, bool degrees = false) {
  return parseGyroLine(text, GyroLineFormat{format, column, degrees});
}

void expectReading(const GyroLine& l, double x, double y, double z) {
  ASSERT_EQ(l.kind, GyroLine::Kind::Reading) << l.why;
  EXPECT_DOUBLE_EQ(l.rate_rad_s[0], x);
  EXPECT_DOUBLE_EQ(l.rate_rad_s[1], y);
  EXPECT_DOUBLE_EQ(l.rate_rad_s[2], z);
}

void expectRefused(const GyroLine& l, const std::string& why) {
  ASSERT_EQ(l.kind, GyroLine::Kind::Refused);
  EXPECT_EQ(l.why, why);
}

TEST(GyroLines, SensorstreamTakesTheThreeValuesAfterSensorFour) {
  constexpr auto kS = GyroFormat::Sensorstream;
  expectReading(lineOf("890.71558, 3,   0.087,  9.321,  3.018, 4,  -0.005,  0.012, -0.001, 5, "
                       "-23.940, -12.060, -38.580",
                       kS),
                -0.005, 0.012, -0.001);
  // GPS (id 1) first, the gyroscope later; an accelerometer value of 4 is no id.
  expectReading(lineOf("12.5, 1, 48.137, 11.575, 519.0, 3, 4, 4, 4, 4, 0.5, -0.25, 2", kS), 0.5,
                -0.25, 2);
  expectRefused(lineOf("890.7, 3, 0.087, 9.321, 3.018, 5, -23.9, -12.0, -38.5", kS),
                "sensorstream: no gyroscope (sensor id 4) in the line");
  expectRefused(lineOf("890.7, 3, 0.087, 9.321, 4, 0.1, 0.2, 0.3", kS),
                "sensorstream: field 5 '0.1' is not a sensor id (each sensor's three values "
                "follow its id)");
  expectRefused(lineOf("890.7, 4, 0.1, 0.2", kS),
                "sensorstream: field 4 is missing (the line has 4)");
  expectRefused(lineOf("gyro, 4, 0.1, 0.2, 0.3", kS),
                "sensorstream: field 0 'gyro' is not a number");
}

TEST(GyroLines, HyperimuTakesTheColumnGivenOrAnObviousThree) {
  constexpr auto kH = GyroFormat::Hyperimu;
  // Timestamp (ms), accelerometer, gyroscope, magnetometer: the gyro from field 4.
  const std::string line = "1518819953744,0.0927,0.148,9.78,0.0012,-0.0034,0.0101,22.5,-5.1,-40.3";
  expectReading(lineOf(line, kH, 4), 0.0012, -0.0034, 0.0101);
  expectRefused(lineOf(line, kH),
                "hyperimu: 10 values in the line: give the 0-based field of the gyro's x value "
                "with --gyro-columns N (auto takes a line of 3 values, or a timestamp and 3)");
  expectReading(lineOf("0.0012,-0.0034,0.0101 ", kH), 0.0012, -0.0034, 0.0101);
  expectReading(lineOf("1518819953744,0.0012,-0.0034,0.0101", kH), 0.0012, -0.0034, 0.0101);
  // The MAC address is a field but no value.
  expectReading(lineOf("1518819953744,a4:50:46:1f:3c:e2,0.25,-0.5,1.0", kH), 0.25, -0.5, 1.0);
  expectReading(lineOf("a4:50:46:1f:3c:e2,0.25,-0.5,1.0", kH), 0.25, -0.5, 1.0);
  expectReading(lineOf("1518819953744,a4:50:46:1f:3c:e2,0.25,-0.5,1.0", kH, 2), 0.25, -0.5, 1.0);
  // HIMUServer's older sample: two sensors, a comma ends the line, E notation.
  expectReading(
      lineOf("-4.4906617E-4,9.373657,0.7952962,-0.067210235,-0.41314086,0.124690704,", kH, 3),
      -0.067210235, -0.41314086, 0.124690704);
  expectRefused(lineOf("1518819953744,0.1,0.2,abc", kH), "hyperimu: field 3 'abc' is not a number");
  expectRefused(lineOf("1518819953744,0.1,0.2", kH, 1),
                "hyperimu: field 3 is missing (the line has 3)");
  EXPECT_EQ(lineOf("@ HyperIMU - ianovir - 2013", kH).kind, GyroLine::Kind::Ignored);
}

TEST(GyroLines, CsvIsThreeRatesWithAnOptionalTimeAndComments) {
  constexpr auto kC = GyroFormat::Csv;
  expectReading(lineOf("12.5,0.1,-0.2,0.3", kC), 0.1, -0.2, 0.3);
  expectReading(lineOf(" +0.1 , -0.2 ,0.3", kC), 0.1, -0.2, 0.3);
  EXPECT_EQ(lineOf("# t_s,gx,gy,gz", kC).kind, GyroLine::Kind::Ignored);
  EXPECT_EQ(lineOf("   ", kC).kind, GyroLine::Kind::Ignored);
  expectRefused(lineOf("0.1,0.2", kC), "csv: 2 fields, expected gx,gy,gz or t_s,gx,gy,gz");
  expectRefused(lineOf("1,2,3,4,5", kC), "csv: 5 fields, expected gx,gy,gz or t_s,gx,gy,gz");
  expectRefused(lineOf("nan,0,0", kC), "csv: field 0 'nan' is not finite");
  expectRefused(lineOf("0,inf,0", kC), "csv: field 1 'inf' is not finite");
  expectRefused(lineOf("0,1e999,0", kC), "csv: field 1 '1e999' is not a number");
  expectRefused(lineOf("0,,0", kC), "csv: field 1 '' is not a number");
  expectRefused(lineOf("0x1,0,0", kC), "csv: field 0 '0x1' is not a number");
}

TEST(GyroLines, RatesAreBoundedAndDegreesConverted) {
  constexpr auto kC = GyroFormat::Csv;
  expectReading(lineOf("100,-100,0", kC), 100, -100, 0);
  expectRefused(
      lineOf("0,100.5,0", kC),
      "csv: field 1 '100.5' (100.5 rad/s) is beyond the +-100 rad/s a gyroscope measures");
  const GyroLine deg = lineOf("180,-90,0", kC, -1, true);
  expectReading(deg, std::numbers::pi, -std::numbers::pi / 2, 0);
  expectRefused(lineOf("0,0,6000", kC, -1, true),
                "csv: field 2 '6000' (104.7 rad/s) is beyond the +-100 rad/s a gyroscope measures");
}

TEST(GyroLines, LongLinesAndDatagramsAreRefusedWhole) {
  const GyroLineFormat csv{GyroFormat::Csv, -1, false};
  const std::string longLine = "0.1,0.2," + std::string(kMaxGyroLineBytes, '3');
  expectRefused(parseGyroLine(longLine, csv), "csv: a line of 1032 bytes (at most 1024)");
  const GyroDatagram d = parseGyroDatagram(longLine + "\n0.1,0.2,0.3\n", csv);
  EXPECT_EQ(d.rates_rad_s.size(), 1u);
  EXPECT_EQ(d.refused, 1);
  std::string big;
  while (big.size() <= kMaxGyroDatagramBytes) big += "0.1,0.2,0.3\n";
  const GyroDatagram tooBig = parseGyroDatagram(big, csv);
  EXPECT_TRUE(tooBig.rates_rad_s.empty());
  EXPECT_EQ(tooBig.refused, 1);
  EXPECT_NE(tooBig.lastWhy.find("csv: a datagram of"), std::string::npos) << tooBig.lastWhy;
}

TEST(GyroLines, ADatagramSplitsAtItsFormatsLineEnds) {
  const GyroLineFormat hyperimu{GyroFormat::Hyperimu, -1, false};
  const GyroDatagram h = parseGyroDatagram("0.1,0.2,0.3#0.4,0.5,0.6#", hyperimu);
  ASSERT_EQ(h.rates_rad_s.size(), 2u);
  EXPECT_DOUBLE_EQ(h.rates_rad_s[1][0], 0.4);
  const GyroDatagram crlf = parseGyroDatagram("0.1,0.2,0.3\r\n0.4,0.5,0.6\r\n", hyperimu);
  EXPECT_EQ(crlf.rates_rad_s.size(), 2u);
  EXPECT_EQ(crlf.refused, 0);
  // '#' ends a HyperIMU line, but starts one of our comment lines.
  const GyroLineFormat csv{GyroFormat::Csv, -1, false};
  const GyroDatagram c = parseGyroDatagram("# gx,gy,gz\n0.1,0.2,0.3\nx,y,z\n0.4,0.5,0.6", csv);
  EXPECT_EQ(c.rates_rad_s.size(), 2u);
  EXPECT_EQ(c.refused, 1);
  EXPECT_EQ(c.lastWhy, "csv: field 0 'x' is not a number");
}

TEST(GyroLines, GarbageIsRefusedNeverACrash) {
  std::mt19937 random(7);
  const std::string alphabet = "0123456789.,-+eE#@:\r\n abcnaif\x01\xff";
  for (const GyroFormat format :
       {GyroFormat::Sensorstream, GyroFormat::Hyperimu, GyroFormat::Csv}) {
    for (int i = 0; i < 2000; ++i) {
      std::string bytes(random() % 300, ' ');
      for (char& b : bytes) b = alphabet[random() % alphabet.size()];
      const GyroDatagram d = parseGyroDatagram(bytes, GyroLineFormat{format, -1, false});
      for (const auto& r : d.rates_rad_s) {
        for (const double v : r) EXPECT_TRUE(std::isfinite(v) && std::abs(v) <= 100);
      }
      EXPECT_EQ(d.refused > 0, !d.lastWhy.empty());
    }
  }
}

TEST(AxisMap, ARotationOfSignedAxesAndNothingElse) {
  const AxisMap phone = parseAxisMap("x,-y,-z");
  EXPECT_EQ(phone.toCamera({1, 2, 3}), (std::array<double, 3>{1, -2, -3}));
  const AxisMap byDefault;
  EXPECT_EQ(byDefault.toCamera({1, 2, 3}), phone.toCamera({1, 2, 3}));
  // The phone on its side, its top to the left: the image's right is the device's down.
  EXPECT_EQ(parseAxisMap("-y, -x, -z").toCamera({1, 2, 3}), (std::array<double, 3>{-2, -1, -3}));
  EXPECT_EQ(parseAxisMap("+z,x,y").toCamera({1, 2, 3}), (std::array<double, 3>{3, 1, 2}));
  const std::pair<const char*, const char*> refused[] = {
      {"x,y,-z",
       "'x,y,-z' is a mirror image (determinant -1), not a rotation: flip the sign of "
       "one axis"},
      {"y,x,z", "'y,x,z' is a mirror image"},
      {"x,x,z", "'x,x,z' names device axis x twice: each axis exactly once"},
      {"x,-y", "'x,-y' is not three signed axes such as x,-y,-z"},
      {"x,-y,-z,x", "'x,-y,-z,x' is not three signed axes"},
      {"x,w,z", "'x,w,z': axis 2 'w' is not x, y or z (with an optional sign)"},
      {"x,--y,z", "axis 2 '-y' is not x, y or z"},
      {"", "'' is not three signed axes"},
  };
  for (const auto& entry : refused) {
    const std::string text = entry.first, why = entry.second;  // a lambda may not capture a binding
    const std::string message =
        test::messageOf<std::invalid_argument>([&] { (void)parseAxisMap(text); });
    EXPECT_NE(message.find(why), std::string::npos) << text << ": " << message;
  }
}

TEST(GyroLines, FormatsByName) {
  for (const GyroFormat f : {GyroFormat::Sensorstream, GyroFormat::Hyperimu, GyroFormat::Csv}) {
    EXPECT_EQ(gyroFormatNamed(gyroFormatName(f)), f);
  }
  EXPECT_EQ(gyroFormatNamed("HyperIMU"), std::nullopt);
}

}  // namespace
}  // namespace microsnap::app
