// microsnap demo: U-SURF on a yaw sweep through a panorama, with an annotated PNG.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/cli/commands.h"
#include "app/simulation/panorama_camera.h"

namespace microsnap::app {

namespace {

// Circles of radius 2.5 s (the SURF scale), orange for bright blobs, blue for dark.
cv::Mat annotate(const cv::Mat& gray, const std::vector<cv::KeyPoint>& keypoints,
                 const std::string& label) {
  cv::Mat colour;
  cv::cvtColor(gray, colour, cv::COLOR_GRAY2BGR);
  for (const cv::KeyPoint& kp : keypoints) {
    const cv::Scalar c = kp.class_id < 0 ? cv::Scalar(0, 165, 255) : cv::Scalar(255, 160, 0);
    const float radius = 2.5f * features::scaleOfFilterSize(kp.size);
    cv::circle(colour, kp.pt, std::max(2, cvRound(radius)), c, 1, cv::LINE_AA);
  }
  cv::rectangle(colour, cv::Rect(0, 0, colour.cols, 26), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(colour, label, cv::Point(8, 19), cv::FONT_HERSHEY_SIMPLEX, 0.55,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return colour;
}

}  // namespace

int runFeatureDemo(const std::vector<std::string>& args) {
  std::set<std::string> valueOptions = {"panorama", "views", "step", "pitch", "out"};
  valueOptions.insert(kUsurfOptions.begin(), kUsurfOptions.end());
  const Options o("microsnap demo", args, valueOptions);
  const std::string path = o.text("panorama", bundledPanoramaPath());
  const int viewCount = o.integer("views", 8, 1, 1000);
  const double step_deg = o.real("step", 9.0, -180.0, 180.0);
  const double pitch_deg = o.real("pitch", 0.0, -80.0, 80.0);
  const std::string outPath = o.text("out", "microsnap-features.png");
  const features::UsurfParams params = usurfParamsFrom(o);

  const auto camera = features::PinholeCamera::fromHorizontalFov(640, 480, 60.0);
  const PanoramaCamera pano = PanoramaCamera::load(path, camera);
  features::Usurf usurf(params);
  std::cout << "microsnap feature demo: " << path << "\n"
            << "  camera 640x480, horizontal FOV 60 deg; U-SURF " << params.toString() << "\n";

  std::vector<cv::Mat> tiles;
  double totalMs = 0.0;
  for (int i = 0; i < viewCount; ++i) {
    const double yaw = i * step_deg;
    const cv::Mat view = pano.render(features::Orientation::fromDegrees(yaw, pitch_deg));
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    const auto t0 = std::chrono::steady_clock::now();
    usurf.detectAndCompute(view, cv::noArray(), keypoints, descriptors);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    totalMs += ms;
    const auto bright = std::count_if(keypoints.begin(), keypoints.end(),
                                      [](const cv::KeyPoint& k) { return k.class_id < 0; });
    char line[160];
    std::snprintf(line, sizeof line,
                  "  view %3d  yaw %7.1f deg  pitch %5.1f deg  %4zu features (%ld bright, %ld "
                  "dark)  %6.2f ms",
                  i, yaw, pitch_deg, keypoints.size(), static_cast<long>(bright),
                  static_cast<long>(keypoints.size()) - static_cast<long>(bright), ms);
    std::cout << line << "\n";
    if (tiles.size() < 4) {
      char label[96];
      std::snprintf(label, sizeof label, "view %d  yaw %.1f deg  %zu U-SURF features", i, yaw,
                    keypoints.size());
      tiles.push_back(annotate(view, keypoints, label));
    }
  }
  std::printf("  mean %.2f ms per frame (detection + descriptors, one thread)\n",
              totalMs / viewCount);

  while (tiles.size() % 2 != 0 && tiles.size() > 1)
    tiles.push_back(cv::Mat::zeros(tiles[0].size(), tiles[0].type()));
  cv::Mat mosaic;
  if (tiles.size() == 1) {
    mosaic = tiles[0];
  } else {
    std::vector<cv::Mat> rows;
    for (std::size_t i = 0; i < tiles.size(); i += 2) {
      cv::Mat row;
      cv::hconcat(tiles[i], tiles[i + 1], row);
      rows.push_back(row);
    }
    cv::vconcat(rows, mosaic);
  }
  if (!cv::imwrite(outPath, mosaic)) {
    std::cerr << "microsnap demo: cannot write '" << outPath << "'\n";
    return 1;
  }
  std::cout << "  wrote " << outPath << " (" << mosaic.cols << "x" << mosaic.rows << ", first "
            << tiles.size() << " views annotated)\n";
  return 0;
}

}  // namespace microsnap::app
