// The bounds every parser shares (net/limits.h): real cameras pass, the
// values no camera can have are refused with the value named.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "net/limits.h"

namespace microsnap::net {
namespace {

TEST(Limits, RealCamerasPass) {
  EXPECT_EQ(cameraProblem(640, 480, 554.3, 554.3, 319.5, 239.5), "");  // 60 deg
  const std::array<double, 4> euroc{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  EXPECT_EQ(cameraProblem(752, 480, 458.654, 457.296, 367.215, 248.375, &euroc), "");
  EXPECT_EQ(cameraProblem(1920, 1080, 1500, 1500, 960, 540), "");
  EXPECT_EQ(cameraProblem(4096, 4096, 2000, 2000, 2048, 2048), "");
}

TEST(Limits, AbsurdCamerasAreRefusedByName) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(cameraProblem(65535, 65535, 500, 500, 320, 240).find("width 65535"), std::string::npos);
  EXPECT_NE(cameraProblem(0, 480, 500, 500, 320, 240).find("width 0"), std::string::npos);
  EXPECT_NE(cameraProblem(640, 480.5, 500, 500, 320, 240).find("height"), std::string::npos);
  EXPECT_NE(cameraProblem(640, 480, 4.9e-324, 500, 320, 240).find("fx"), std::string::npos);
  EXPECT_NE(cameraProblem(640, 480, 1e308, 500, 320, 240).find("fx"), std::string::npos);
  EXPECT_NE(cameraProblem(640, 480, 500, nan, 320, 240).find("fy"), std::string::npos);
  EXPECT_NE(cameraProblem(640, 480, 500, 500, 1e300, 240).find("cx"), std::string::npos);
  EXPECT_NE(cameraProblem(640, 480, 500, 500, 320, -inf).find("cy"), std::string::npos);
  EXPECT_NE(cameraProblem(640, 480, 1000, 200, 320, 240).find("aspect"), std::string::npos);
  const std::array<double, 4> wild{1e300, 0, 0, 0};
  EXPECT_NE(cameraProblem(640, 480, 500, 500, 320, 240, &wild).find("k1"), std::string::npos);
  const std::array<double, 4> nanP{0, 0, 0, nan};
  EXPECT_NE(cameraProblem(640, 480, 500, 500, 320, 240, &nanP).find("p2"), std::string::npos);
}

TEST(Limits, Rates) {
  EXPECT_EQ(rateProblem(200, kMaxGyroRate_hz), "");
  EXPECT_NE(rateProblem(1e300, kMaxGyroRate_hz), "");
  EXPECT_NE(rateProblem(0, kMaxGyroRate_hz), "");
  EXPECT_NE(rateProblem(4.9e-324, kMaxGyroRate_hz), "") << "a denormal rate: an infinite period";
  EXPECT_EQ(rateProblem(kMinRate_hz, kMaxFrameRate_hz), "");
  EXPECT_NE(rateProblem(-1, kMaxFrameRate_hz), "");
  EXPECT_NE(rateProblem(std::nan(""), kMaxFrameRate_hz), "");
}

}  // namespace
}  // namespace microsnap::net
