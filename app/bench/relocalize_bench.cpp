// microsnap bench relocalize: kidnap trials on a mapped panorama.  A script
// (the pivot by default) maps the panorama and leaves its keyframe memory;
// then, trial by trial, the virtual camera is put down at a random heading
// (and a pitch near the script's), its view rendered, JPEG-coded as the
// script's stream is, described by U-SURF, and localized against the memory.
// A trial is correct when the answer is known and its heading within 5
// degrees of the truth, confidently wrong when known and farther, else
// unknown.  With --keyframes K the memory is padded to K keyframes with views
// of another panorama (distractors), for the query's time at that size.
// One JSON line; exit 1 when any answer was confidently wrong.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>

#include "app/cli/commands.h"
#include "app/report/statistics.h"
#include "app/simulation/experiment.h"
#include "app/simulation/panorama_camera.h"
#include "features/usurf.h"
#include "place/place_recognizer.h"

namespace microsnap::app {

namespace {

constexpr double kCorrect_deg = 5.0;

// A keyframe (its orientation left as given) of a view's U-SURF features.
place::Keyframe describe(const cv::Mat& view, const features::PinholeCamera& camera,
                         features::Usurf& usurf, int jpegQuality) {
  cv::Mat gray = view;
  if (jpegQuality > 0) {  // as the stream would carry it
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", view, bytes, {cv::IMWRITE_JPEG_QUALITY, jpegQuality});
    gray = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  }
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  usurf.detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  place::Keyframe k;
  const auto n = std::min<std::size_t>(keypoints.size(), place::kMaxKeyframeFeatures);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Vec3d r = camera.ray(cv::Point2d(keypoints[i].pt.x, keypoints[i].pt.y));
    k.rays.push_back(Eigen::Vector3d(r[0], r[1], r[2]).normalized().cast<float>());
    k.laplacians.push_back(static_cast<std::int8_t>(keypoints[i].class_id > 0 ? 1 : -1));
  }
  k.descriptors = descriptors.rowRange(0, static_cast<int>(n)).clone();
  return k;
}

}  // namespace

int runRelocalizeBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench relocalize", args,
                  {"script", "trials", "seed", "pitch", "keyframes", "distractors"}, {});
  const std::string scriptPath =
      o.text("script", std::string(MICROSNAP_ASSETS_DIR) + "/scripts/pivot.msnap");
  const int trials = o.integer("trials", 100, 1, 100000);
  const int seed = o.integer("seed", 1, 0, 1 << 30);
  const double pitchRange = o.real("pitch", 10.0, 0.0, 60.0);
  const int padTo = o.integer("keyframes", 0, 0, 100000);
  const std::string distractors =
      o.text("distractors", std::string(MICROSNAP_ASSETS_DIR) +
                                "/polyhaven_studio/studio_small_01_tonemapped_1024x512.jpg");

  const HeadlessScript script = loadScript(scriptPath);
  const PipelineParams params = pipelineParamsOf(script);
  place::KeyframeMemory memory(params.keyframes);
  runExperiment(script, {}, {}, [&](const Pipeline& p) { memory = p.keyframes(); });
  const int mapped = memory.size();
  const features::PinholeCamera camera =
      features::PinholeCamera::fromHorizontalFov(script.width, script.height, script.hfov_deg);
  features::Usurf usurf(params.usurf);
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
  std::uniform_real_distribution<double> anyYaw(-180.0, 180.0), unit(-1.0, 1.0);
  if (padTo > mapped) {
    const PanoramaCamera other = PanoramaCamera::load(distractors, camera);
    while (memory.size() < padTo) {
      const features::Orientation at =
          features::Orientation::fromDegrees(anyYaw(rng), 30.0 * unit(rng), 10.0 * unit(rng));
      place::Keyframe k = describe(other.render(at), camera, usurf, script.jpegQuality);
      k.cameraToWorld = graph::toQuaternion(at);
      if (static_cast<int>(k.rays.size()) >= params.keyframes.minFeatures)
        memory.restore(std::move(k));
    }
  }

  const PanoramaCamera pano = PanoramaCamera::load(script.panorama, camera);
  int correct = 0, wrong = 0, unknown = 0;
  std::vector<double> ms, errors;
  double worstWrongCertainty = 0;
  for (int t = 0; t < trials; ++t) {
    const features::Orientation truth = features::Orientation::fromDegrees(
        anyYaw(rng), script.startPitch_deg + pitchRange * unit(rng), 0.0);
    const place::Keyframe query = describe(pano.render(truth), camera, usurf, script.jpegQuality);
    const auto t0 = std::chrono::steady_clock::now();
    const place::PlaceEstimate e = place::recognize(memory, query, camera.fx, params.place);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    const double error = place::headingError_deg(e.cameraToWorld, graph::toQuaternion(truth));
    if (!e.known) {
      ++unknown;
    } else if (error <= kCorrect_deg) {
      ++correct;
      errors.push_back(error);
    } else {
      ++wrong;
      worstWrongCertainty = std::max(worstWrongCertainty, e.certainty);
      if (std::getenv("MICROSNAP_DEBUG_RELOC")) {
        std::cerr << "wrong: truth yaw " << features::radToDeg(truth.yaw_rad) << " pitch "
                  << features::radToDeg(truth.pitch_rad) << ", error " << error << ", certainty "
                  << e.certainty << ", inliers " << e.inliers << " rival " << e.rivalInliers
                  << " keyframe " << e.keyframe << "\n";
      }
    }
  }
  std::ostringstream out;
  out << "{\"bench\": \"relocalize\", \"script\": \"" << script.path << "\", \"trials\": " << trials
      << ", \"keyframes\": " << memory.size() << ", \"keyframes_mapped\": " << mapped
      << ", \"correct\": " << correct << ", \"confidently_wrong\": " << wrong
      << ", \"unknown\": " << unknown << ", \"correct_percent\": " << 100.0 * correct / trials
      << ", \"heading_error_median_deg\": " << median(errors)
      << ", \"heading_error_max_deg\": "
      << (errors.empty() ? 0.0 : *std::max_element(errors.begin(), errors.end()))
      << ", \"worst_wrong_certainty\": " << worstWrongCertainty
      << ", \"query_ms\": {\"median\": " << median(ms)
      << ", \"p90\": " << percentile(ms, 0.9) << ", \"max\": " << percentile(ms, 1.0) << "}}";
  std::cout << out.str() << "\n";
  std::cerr << correct << " of " << trials << " kidnaps relocalized within " << kCorrect_deg
            << " deg, " << wrong << " confidently wrong, " << unknown << " unknown; "
            << memory.size() << " keyframes, query " << median(ms) << " ms median\n";
  return wrong == 0 ? 0 : 1;
}

}  // namespace microsnap::app
