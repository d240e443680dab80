// microsnap bench features: U-SURF against OpenCV's ORB on views of a panorama.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <sstream>

#include "app/cli/commands.h"
#include "app/bench/feature_quality.h"
#include "app/report/json.h"
#include "app/simulation/panorama_camera.h"
#include "app/report/statistics.h"

namespace microsnap::app {

namespace {

struct DetectorReport {
  std::vector<double> ms;           // per view, the best of all sweeps
  std::vector<double> firstPassMs;  // per view, the first sweep alone
  std::vector<double> keypoints;
  PairQuality quality;
};

// Times every view in `sweeps` passes over the whole sequence (so each frame
// meets caches as cold as in one pass) and keeps each view's best time: the
// machine's interruptions only ever add time.
template <typename Detect>
DetectorReport measure(const std::vector<cv::Mat>& views,
                       const std::vector<features::Orientation>& poses,
                       const features::PinholeCamera& camera, int normType, int sweeps,
                       Detect detect) {
  DetectorReport r;
  std::vector<ViewFeatures> found(views.size());
  ViewFeatures warmUp;
  detect(views.front(), warmUp);  // first call allocates buffers
  r.ms.assign(views.size(), std::numeric_limits<double>::infinity());
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    for (std::size_t i = 0; i < views.size(); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      detect(views[i], found[i]);
      const auto t1 = std::chrono::steady_clock::now();
      const double ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
      r.ms[i] = std::min(r.ms[i], ms);
      if (sweep == 0) r.firstPassMs.push_back(ms);
    }
  }
  for (const ViewFeatures& f : found)
    r.keypoints.push_back(static_cast<double>(f.keypoints.size()));
  const cv::Size size(camera.width, camera.height);
  for (std::size_t i = 0; i + 1 < views.size(); ++i) {
    const cv::Matx33d h = features::rotationHomography(camera, poses[i], poses[i + 1]);
    r.quality += evaluatePair(found[i], found[i + 1], h, size, normType);
  }
  return r;
}

std::string reportJson(const std::string& params, const DetectorReport& r) {
  std::ostringstream s;
  s.precision(4);
  s << "{\"params\": " << jsonString(params) << ", \"ms_per_frame_median\": " << median(r.ms)
    << ", \"ms_per_frame_median_first_sweep\": " << median(r.firstPassMs)
    << ", \"keypoints_median\": " << median(r.keypoints)
    << ", \"repeatability\": " << r.quality.repeatability()
    << ", \"match_precision\": " << r.quality.precision() << ", \"matches\": " << r.quality.matches
    << ", \"mapped_inside\": " << r.quality.mappedInside << "}";
  return s.str();
}

}  // namespace

int runFeatureBench(const std::vector<std::string>& args) {
  std::set<std::string> valueOptions = {"panorama", "views",        "step",
                                        "pitch",    "orb-features", "sweeps"};
  valueOptions.insert(kUsurfOptions.begin(), kUsurfOptions.end());
  const Options o("microsnap bench features", args, valueOptions, {"no-orb"});
  const std::string path = o.text("panorama", bundledPanoramaPath());
  const int viewCount = o.integer("views", 40, 2, 10000);
  const double step_deg = o.real("step", 9.0, -180.0, 180.0);
  const double pitch_deg = o.real("pitch", 0.0, -80.0, 80.0);
  const int orbFeatures = o.integer("orb-features", 500, 1, 100000);
  const int sweeps = o.integer("sweeps", 5, 1, 1000);
  const features::UsurfParams params = usurfParamsFrom(o);
  params.validate();

  cv::setNumThreads(1);  // the single-thread figure is the one that counts
  const auto camera = features::PinholeCamera::fromHorizontalFov(640, 480, 60.0);
  const PanoramaCamera pano = PanoramaCamera::load(path, camera);
  std::vector<cv::Mat> views;
  std::vector<features::Orientation> poses;
  for (int i = 0; i < viewCount; ++i) {
    poses.push_back(features::Orientation::fromDegrees(i * step_deg, pitch_deg));
    views.push_back(pano.render(poses.back()));
  }

  features::Usurf usurf(params);
  const DetectorReport ours =
      measure(views, poses, camera, cv::NORM_L2, sweeps, [&](const cv::Mat& img, ViewFeatures& f) {
        usurf.detectAndCompute(img, cv::noArray(), f.keypoints, f.descriptors);
      });

  std::ostringstream out;
  out << "{\"panorama\": " << jsonString(path) << ", \"views\": " << viewCount
      << ", \"step_deg\": " << step_deg << ", \"pitch_deg\": " << pitch_deg
      << ", \"sweeps\": " << sweeps << ", \"image\": \"640x480\", \"hfov_deg\": 60, \"threads\": 1"
      << ", \"usurf\": " << reportJson(params.toString(), ours);
  if (!o.flag("no-orb")) {
    const cv::Ptr<cv::ORB> orb = cv::ORB::create(orbFeatures);
    const DetectorReport peer = measure(
        views, poses, camera, cv::NORM_HAMMING, sweeps, [&](const cv::Mat& img, ViewFeatures& f) {
          orb->detectAndCompute(img, cv::noArray(), f.keypoints, f.descriptors);
        });
    out << ", \"orb\": " << reportJson("nfeatures=" + std::to_string(orbFeatures), peer);
  }
  out << "}";
  std::cout << out.str() << std::endl;
  return 0;
}

}  // namespace microsnap::app
