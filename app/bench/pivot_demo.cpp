// microsnap demo: the pivot experiment on the bundled panorama, told as it
// happens -- the route's rotation to a target near the start as the camera
// turns, the moment the loop closes and the route switches to the short way.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "app/cli/commands.h"
#include "app/simulation/experiment.h"

namespace microsnap::app {

std::string bundledScriptPath(const std::string& name) {
  return std::string(MICROSNAP_ASSETS_DIR) + "/scripts/" + name;
}

int runPivotDemo(const std::vector<std::string>& args) {
  const Options o("microsnap demo", args, {"script"});
  const HeadlessScript script = loadScript(o.text("script", bundledScriptPath("pivot.msnap")));
  std::cout << "microsnap pivot demo: " << script.path << "\n"
            << "  the camera turns right at 30 deg/s; the target is the feature nearest azimuth "
               "5 deg. Route = rotation to turn from the view to the target (negative: left).\n";
  double nextReport = 0.0;
  bool closed = false, switched = false;
  double previousNet = 0.0;
  const ExperimentSummary s = runExperiment(script, [&](const FrameRecord& f) {
    const graph::Route& r = f.route.route;
    char line[200];
    if (!closed && f.loopClosures > 0) {
      closed = true;
      std::snprintf(line, sizeof line,
                    "  turned %6.1f deg: LOOP CLOSED (%d old features re-found after a full turn)",
                    f.yawTurned_deg, f.loopClosures);
      std::cout << line << "\n";
    }
    if (r.reachable && !switched && closed &&
        std::abs(previousNet) - std::abs(r.net.dyaw_deg) > 180) {
      switched = true;
      std::snprintf(line, sizeof line,
                    "  turned %6.1f deg: route switched to the short way round: %+.1f deg instead "
                    "of %+.1f deg",
                    f.yawTurned_deg, r.net.dyaw_deg, previousNet);
      std::cout << line << "\n";
    }
    if (r.reachable) previousNet = r.net.dyaw_deg;
    if (f.yawTurned_deg + 1e-9 < nextReport) return;
    nextReport += 30.0;
    if (!f.route.targetSet || !r.reachable) {
      std::snprintf(line, sizeof line, "  turned %6.1f deg: %5d nodes, %6d arcs, no route yet",
                    f.yawTurned_deg, f.nodes, f.arcs);
    } else {
      std::snprintf(line, sizeof line,
                    "  turned %6.1f deg: %5d nodes, %6d arcs, route %+7.1f deg yaw %+5.1f pitch "
                    "(true %+7.1f, error %4.1f) over %zu arcs",
                    f.yawTurned_deg, f.nodes, f.arcs, r.net.dyaw_deg, r.net.dpitch_deg,
                    f.route.trueYaw_deg, f.route.error_deg, r.path.size() - 1);
    }
    std::cout << line << "\n";
  });
  char line[240];
  std::snprintf(
      line, sizeof line,
      "  %d frames, %d nodes, %d arcs; closures %d accepted (%d false), %d refused by the "
      "guard, %d implausible; route error mean %.2f deg, max %.2f deg; pipeline %.2f ms "
      "per frame (median)",
      s.frames, s.nodes, s.arcs, s.closuresAccepted, s.falseClosures, s.closuresRejected,
      s.closuresImplausible, s.routeErrorMean_deg, s.routeErrorMax_deg, s.medianMs.pipeline_ms());
  std::cout << line << "\n";
  for (const ExpectationResult& e : s.expectations) {
    std::cout << "  " << (e.passed ? "ok    " : "FAILED") << " line " << e.expectation.line << ": "
              << e.detail << "\n";
  }
  return s.passed() ? 0 : 1;
}

}  // namespace microsnap::app
