// microsnap headless SCRIPT: one scripted experiment, JSON lines out, exit code
// 0 (all expectations hold), 1 (one failed) or 2 (bad script).
#include <fstream>
#include <iostream>

#include "app/cli/commands.h"
#include "app/cli/map_options.h"
#include "app/cli/stream_options.h"
#include "app/map_file/map_file.h"
#include "app/simulation/experiment.h"
#include "app/simulation/script.h"
#include "app/window_session/ui_session.h"

namespace microsnap::app {

namespace {

int runHeadlessUi(const std::string& path, const ui::WindowOptions& window,
                  const std::string& map = {}) {
  try {
    pipelineParamsOf(loadScript(path));  // a bad script exits 2 before the window opens
  } catch (const ScriptError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  UiSource source;
  source.path = path;  // the script brings its parameters and first target
  source.map = map;    // --map, else the script's own `map` line
  return runWithUi(source, window);
}

}  // namespace

int runBundledUi(const ui::WindowOptions& window, const std::string& script) {
  return runHeadlessUi(
      script.empty() ? std::string(MICROSNAP_ASSETS_DIR) + "/scripts/pivot.msnap" : script, window);
}

int runHeadless(const std::vector<std::string>& args) {
  if (args.empty() || args[0].rfind("--", 0) == 0) {
    throw UsageError("microsnap headless: expected a script file, e.g. assets/scripts/pivot.msnap");
  }
  const std::set<std::string> uiValues(kUiOptionNames.begin(), kUiOptionNames.end());
  std::set<std::string> values = uiValues;
  values.insert("record");
  values.insert("save");
  values.insert("map");
  const Options o("microsnap headless", {args.begin() + 1, args.end()}, values,
                  {"quiet", "ui", "no-ui"});
  if (o.has("record") && o.flag("ui") && !o.flag("no-ui")) {
    throw UsageError("microsnap headless: --record writes a run without the window");
  }
  if (o.has("save") && o.flag("ui") && !o.flag("no-ui")) {
    throw UsageError(
        "microsnap headless: --save keeps the map of a run without the window (in the window: "
        "Save map, M)");
  }
  if (o.flag("ui") && !o.flag("no-ui")) {
    return runHeadlessUi(args[0], windowOptionsFrom(o), checkedMapFrom(o));
  }
  const std::string savePath = o.text("save", "");
  HeadlessScript script;
  ExperimentSummary summary;
  try {
    script = loadScript(args[0]);
    if (o.has("map")) script.map = o.text("map", "");  // the script's own `map` line, replaced
    if (o.has("record") && script.moves()) {
      std::cerr << script.path
                << ": the camera moves ('move'): the recording holds no ground truth "
                   "(replay scores a turning camera's orientation, and would count the "
                   "moving camera's parallax as false closures)\n";
    }
    summary = runExperiment(
        script,
        [&](const FrameRecord& f) {
          if (!o.flag("quiet")) std::cout << frameJson(f) << "\n";
        },
        o.text("record", ""),
        [&](const Pipeline& p) {
          if (savePath.empty()) return;
          const graph::ViewGraph& g = p.stage().graph();
          MapInfo info;
          info.source = "microsnap headless " + script.path;
          info.params = pipelineParamsOf(script).stage.toString();
          saveMap(g, &p.keyframes(), savePath, info);
          std::cerr << "saved the map (" << g.nodeCount() << " nodes, " << g.arcCount() << " arcs, "
                    << p.keyframes().size() << " keyframes) to " << savePath << "\n";
        });
  } catch (const ScriptError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const RecordingError& e) {  // --record's folder
    std::cerr << "error: --record: " << e.what() << "\n";
    return 2;
  } catch (const MapError& e) {  // --save's file
    std::cerr << "error: --save: " << e.what() << "\n";
    return 2;
  } catch (const std::runtime_error& e) {  // the panorama could not be read
    std::cerr << args[0] << ": " << e.what() << "\n";
    return 2;
  }
  std::cout << summaryJson(script, summary) << std::endl;
  for (const ExpectationResult& e : summary.expectations) {
    if (!e.passed) {
      std::cerr << script.path << ":" << e.expectation.line << ": expectation failed: " << e.detail
                << "\n";
    }
  }
  return summary.passed() ? 0 : 1;
}

}  // namespace microsnap::app
