// microsnap bench aliasing: the context guard alone against aliasing, on any
// panorama.  Each panorama is aliased as assets/aliased is (a quarter of its
// width, azimuth -30..+60 degrees, copied onto -150..-60: one stretch of the
// scene twice, 120 degrees apart), and a pivot of 420 degrees is run inside it
// with the bound on how far a closure may move the estimate turned off
// (closureSlack_deg 360): every copied feature that matches the original
// reaches the guard.  Per panorama, orientation source and seed: closures
// accepted, false closures, loops closed, the route's error.  JSON lines;
// exit 1 on a false closure, or when a run with the gyro never closed its loop.
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "app/cli/commands.h"
#include "app/report/json.h"
#include "app/simulation/experiment.h"

namespace microsnap::app {

namespace {

namespace fs = std::filesystem;

// The panorama at `in` with its stretch copied, written as JPEG to `out`.
void writeAliased(const std::string& in, const fs::path& out) {
  const cv::Mat pano = cv::imread(in, cv::IMREAD_COLOR);
  if (pano.empty()) throw std::runtime_error(in + ": not an image that can be read");
  if (pano.cols < 64 || pano.cols != 2 * pano.rows) {
    throw std::runtime_error(in + ": not an equirectangular panorama (2:1), " +
                             std::to_string(pano.cols) + "x" + std::to_string(pano.rows));
  }
  cv::Mat aliased = pano.clone();
  const int w = pano.cols, quarter = w / 4;
  pano.colRange(5 * w / 12, 5 * w / 12 + quarter)
      .copyTo(aliased.colRange(w / 12, w / 12 + quarter));
  if (!cv::imwrite(out.string(), aliased, {cv::IMWRITE_JPEG_QUALITY, 88})) {
    throw std::runtime_error(out.string() + ": cannot be written");
  }
}

HeadlessScript aliasedPivot(const std::string& panorama, bool gyro, std::uint64_t seed) {
  HeadlessScript s;
  s.path = "(bench aliasing)";
  s.panorama = panorama;
  s.seed = seed;
  s.startPitch_deg = -5.0;
  if (gyro) {
    s.gyro.noise_deg_s = 0.05;
  } else {
    s.gyro.rate_hz = 0;  // gyro none: vision gives the orientation
  }
  s.motion.push_back({.kind = MotionSegment::Kind::Hold, .duration_s = 0.5});
  s.motion.push_back(
      {.kind = MotionSegment::Kind::Rotate, .yawRate_deg_s = 30.0, .duration_s = 14.0});
  s.targets.push_back({TargetSelection::Kind::Bearing, 5.0, -5.0, -1, 0.5, 0});
  s.params.push_back({"closureSlack_deg", "360", 0});
  return s;
}

}  // namespace

int runAliasingBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench aliasing", args, {"panorama", "seeds", "keep"}, {});
  std::vector<std::string> panoramas;
  std::istringstream list(o.text("panorama", bundledPanoramaPath()));
  for (std::string p; std::getline(list, p, ',');) {
    if (!p.empty()) panoramas.push_back(p);
  }
  if (panoramas.empty()) {
    throw UsageError("microsnap bench aliasing: --panorama names no file, got '" +
                     o.text("panorama", "") + "'");
  }
  const int seeds = o.integer("seeds", 3, 1, 100);
  // --keep DIR: the aliased panoramas stay in DIR, to be run by a script.
  const bool keep = o.has("keep");
  const fs::path dir =
      keep ? fs::path(o.text("keep", ""))
           : fs::temp_directory_path() / ("microsnap-aliasing-" + std::to_string(getpid()));
  std::error_code made;
  fs::create_directories(dir, made);
  if (made) {
    throw UsageError("microsnap bench aliasing: " + std::string(keep ? "--keep " : "") +
                     dir.string() + ": cannot be made (" + made.message() + ")");
  }
  int falseTotal = 0, falseMerges = 0, gyroRuns = 0, gyroLoops = 0;
  for (std::size_t i = 0; i < panoramas.size(); ++i) {
    const fs::path aliased =
        dir / (std::to_string(i) + "_" + fs::path(panoramas[i]).stem().string() + "_aliased.jpg");
    writeAliased(panoramas[i], aliased);
    for (const bool gyro : {true, false}) {
      for (int seed = 1; seed <= seeds; ++seed) {
        const ExperimentSummary s =
            runExperiment(aliasedPivot(aliased.string(), gyro, static_cast<std::uint64_t>(seed)));
        falseTotal += s.falseClosures;
        falseMerges += s.falseMerges;
        if (gyro) {
          ++gyroRuns;
          gyroLoops += s.loopClosures > 0 ? 1 : 0;
        }
        std::cout << "{\"panorama\": " << jsonString(panoramas[i]) << ", \"orientation\": \""
                  << (gyro ? "gyro" : "vision") << "\", \"seed\": " << seed
                  << ", \"frames\": " << s.frames << ", \"nodes\": " << s.nodes
                  << ", \"closures_accepted\": " << s.closuresAccepted
                  << ", \"closures_rejected\": " << s.closuresRejected
                  << ", \"false_closures\": " << s.falseClosures
                  << ", \"nodes_merged\": " << s.nodesMerged
                  << ", \"false_merges\": " << s.falseMerges
                  << ", \"loop_closures\": " << s.loopClosures
                  << ", \"first_loop_closure_at_deg\": " << s.firstLoopClosureAt_deg
                  << ", \"route_error_mean_deg\": " << s.routeErrorMean_deg << "}" << std::endl;
      }
    }
    if (!keep) fs::remove(aliased);
  }
  if (!keep) fs::remove_all(dir);
  // A gyro's pivot of 420 degrees that never closes its loop tested nothing:
  // that fails the bench as a false closure does, and so does a merge of two
  // places.
  std::cout << "{\"summary\": true, \"panoramas\": " << panoramas.size() << ", \"seeds\": " << seeds
            << ", \"false_closures\": " << falseTotal << ", \"false_merges\": " << falseMerges
            << ", \"gyro_runs_that_closed_the_loop\": " << gyroLoops
            << ", \"gyro_runs\": " << gyroRuns << "}" << std::endl;
  return falseTotal == 0 && falseMerges == 0 && gyroLoops == gyroRuns ? 0 : 1;
}

}  // namespace microsnap::app
