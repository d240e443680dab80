// Bad input gets a clear exception or an empty result, never a crash.
#include <gtest/gtest.h>

#include "app/simulation/panorama_camera.h"
#include "features/usurf.h"
#include "test_errors.h"

namespace microsnap::features {
namespace {

template <typename F>
std::string messageOf(F&& f) {
  return test::messageOf<std::invalid_argument>(std::forward<F>(f));
}

TEST(BadInput, EmptyImageGivesEmptyResult) {
  Usurf usurf;
  std::vector<cv::KeyPoint> kps = {cv::KeyPoint(1.f, 1.f, 9.f)};
  cv::Mat d(3, 64, CV_32F);
  usurf.detectAndCompute(cv::Mat(), cv::noArray(), kps, d);
  EXPECT_TRUE(kps.empty());
  EXPECT_TRUE(d.empty());
}

TEST(BadInput, WrongDepthOrChannelsIsNamed) {
  Usurf usurf;
  std::vector<cv::KeyPoint> kps;
  cv::Mat d;
  const std::string depth = messageOf([&] {
    usurf.detectAndCompute(cv::Mat(64, 64, CV_32FC1, cv::Scalar(1)), cv::noArray(), kps, d);
  });
  EXPECT_NE(depth.find("CV_8UC1"), std::string::npos) << depth;
  EXPECT_NE(depth.find("CV_32FC1"), std::string::npos) << depth;
  const std::string channels = messageOf([&] {
    usurf.detectAndCompute(cv::Mat(64, 64, CV_8UC3, cv::Scalar(1, 2, 3)), cv::noArray(), kps, d);
  });
  EXPECT_NE(channels.find("CV_8UC3"), std::string::npos) << channels;
  const std::string sixteen = messageOf([&] {
    usurf.detectAndCompute(cv::Mat(64, 64, CV_16UC1, cv::Scalar(1)), cv::noArray(), kps, d);
  });
  EXPECT_NE(sixteen.find("CV_16UC1"), std::string::npos) << sixteen;
}

TEST(BadInput, WrongMaskIsNamed) {
  Usurf usurf;
  std::vector<cv::KeyPoint> kps;
  const cv::Mat img(64, 64, CV_8UC1, cv::Scalar(9));
  const std::string size = messageOf([&] { usurf.detect(img, kps, cv::Mat(32, 64, CV_8UC1)); });
  EXPECT_NE(size.find("mask"), std::string::npos) << size;
  const std::string type = messageOf([&] { usurf.detect(img, kps, cv::Mat(64, 64, CV_32FC1)); });
  EXPECT_NE(type.find("mask"), std::string::npos) << type;
}

TEST(BadInput, ImagesSmallerThanTheFiltersGiveNoKeypoints) {
  UsurfParams p;
  p.hessianThreshold = 0;
  Usurf usurf(p);
  for (const auto& [rows, cols] :
       {std::pair{1, 1}, {5, 5}, {8, 200}, {200, 8}, {9, 9}, {11, 11}, {1, 640}}) {
    const cv::Mat img(rows, cols, CV_8UC1);
    cv::randu(img, 0, 256);
    std::vector<cv::KeyPoint> kps;
    cv::Mat d;
    ASSERT_NO_THROW(usurf.detectAndCompute(img, cv::noArray(), kps, d)) << rows << "x" << cols;
    EXPECT_TRUE(kps.empty()) << rows << "x" << cols;
    EXPECT_EQ(d.rows, 0);
  }
}

TEST(BadInput, SmallImagesDetectOnlyWhereFiltersFit) {
  UsurfParams p;
  p.hessianThreshold = 0;
  Usurf usurf(p);
  const cv::Mat img(40, 40, CV_8UC1);
  cv::randu(img, 0, 256);
  std::vector<cv::KeyPoint> kps;
  cv::Mat d;
  usurf.detectAndCompute(img, cv::noArray(), kps, d);
  for (const auto& kp : kps) {
    EXPECT_GE(kp.pt.x - (kp.size - 1) / 2, -1.0f);
    EXPECT_LE(kp.pt.x + (kp.size - 1) / 2, 40.0f);
  }
  EXPECT_EQ(d.rows, static_cast<int>(kps.size()));
}

TEST(BadInput, ParametersOutOfRangeAreNamed) {
  auto message = [](auto mutate) {
    UsurfParams p;
    mutate(p);
    return messageOf([&] { Usurf u(p); });
  };
  EXPECT_NE(message([](UsurfParams& p) { p.nOctaves = 0; }).find("nOctaves"), std::string::npos);
  EXPECT_NE(message([](UsurfParams& p) { p.nOctaveLayers = 0; }).find("nOctaveLayers"),
            std::string::npos);
  EXPECT_NE(message([](UsurfParams& p) { p.hessianThreshold = -1; }).find("hessianThreshold"),
            std::string::npos);
  EXPECT_NE(
      message([](UsurfParams& p) { p.hessianThreshold = std::nan(""); }).find("hessianThreshold"),
      std::string::npos);
  EXPECT_NE(message([](UsurfParams& p) { p.maxKeypoints = -5; }).find("maxKeypoints"),
            std::string::npos);
  EXPECT_NE(message([](UsurfParams& p) { p.initSampleStep = 0; }).find("initSampleStep"),
            std::string::npos);
}

TEST(BadInput, PanoramaOfTheWrongShapeIsNamed) {
  const auto camera = PinholeCamera::fromHorizontalFov(64, 48, 60);
  EXPECT_THROW(app::PanoramaCamera(cv::Mat(100, 100, CV_8UC1), camera), std::invalid_argument);
  EXPECT_THROW(app::PanoramaCamera(cv::Mat(), camera), std::invalid_argument);
  EXPECT_THROW(app::PanoramaCamera(cv::Mat(100, 200, CV_32FC1), camera), std::invalid_argument);
  EXPECT_THROW(app::PanoramaCamera::load("/nonexistent/pano.jpg", camera), std::runtime_error);
  EXPECT_THROW(PinholeCamera::fromHorizontalFov(0, 48, 60), std::invalid_argument);
  EXPECT_THROW(PinholeCamera::fromHorizontalFov(64, 48, 180), std::invalid_argument);
}

}  // namespace
}  // namespace microsnap::features
