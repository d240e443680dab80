// microsnap: the desktop application's entry point and command dispatch.
#include <algorithm>
#include <exception>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "app/bench/net_bench.h"
#include "app/cli/stream_options.h"
#include "app/window_session/ui_session.h"
#include "ui/window.h"

namespace {

constexpr const char* kUsage = R"(usage: microsnap [COMMAND] [OPTIONS]

Commands:
  (none) [--screenshot FILE --after-frames N --click-bearing AZ,EL --state FILE]
                        the window on the bundled pivot script, with the window's
                        options below (the demo below when there is no display)
  demo [--script FILE]  the pivot experiment on the bundled panorama, as text:
                        the route to a target as the camera turns, the loop closing
  demo features         U-SURF on views of the bundled panorama:
                        features and time per view, annotated PNG
  headless SCRIPT [--quiet]
                        a scripted experiment (docs/HEADLESS.md): JSON per frame and a
                        summary; exit 0 expectations hold, 1 one failed, 2 bad script
  live [--port P] [--record DIR] [--target AZ,EL] ...
                        receive a microsnap-send stream over UDP and map it live:
                        JSON per frame and a summary (docs/PROTOCOL.md)
  replay DIR [--fast | --speed X] [--start S] [--target AZ,EL] ...
                        a recording in the EuRoC/ASL layout (ours or a public EuRoC
                        sequence) through the same processing, with a progress bar
  bench features        speed and quality of U-SURF beside OpenCV's ORB, as JSON
  bench pipeline [--panorama FILE] [--seconds S] [--prior-nodes N] [--route dijkstra|astar]
                        frames per second of the whole stage on a pivot, as JSON
  bench route [--nodes N] [--queries Q] [--neighbours K (12: ~14 arcs per node)]
                        route time on synthetic view graphs, Dijkstra and A*, as JSON
  bench net [--seconds S] [--flood-rate N] [--quality Q]
                        the stream on loopback: 30 fps of ~110 kB JPEG + 200 Hz gyro,
                        loss and the receiver thread's CPU share, clean and under a flood
  bench ui [--frames N] [--script FILE] [--repeat N]
                        the window's frame time with 4k and 100k nodes, and the
                        processing rate with the window open against headless
  help                  this text

Options of live:
  --bind ADDR           listen on this address (default: every address, IPv6 and IPv4,
                        or IPv4 alone on a host without IPv6)
  --port P              UDP port (5600; 0 picks a free one and prints it)
  --accept-from IP      only datagrams from this sender address
  --key-file FILE       require HMAC-SHA-256 with this pre-shared key (docs/PROTOCOL.md)
  --record DIR          write everything received to DIR in the EuRoC/ASL layout (made
                        before streaming; one that cannot be written is an error)
  --idle S              stop when no datagram has been accepted for S seconds: none of
                        the session's since its last, or none at all since the start
                        (default: stop at the sender's bye or Ctrl-C)
  --queue N             frames the processing queue holds; beyond, the oldest is dropped (4)
  --quiet               the summary only
  Exit status: 0 when at least one frame was mapped; 1 when none was, with the reason
  (nothing arrived, another protocol version or key, another session holding the
  receiver, ...); 2 for a bad option, key file or --record folder.
Options of replay:
  --fast                as fast as possible (default: real time by the timestamps)
  --speed X             X times real time
  --start S             begin S seconds into the recording
  --progress, --no-progress   the progress bar (default: when stderr is a terminal)
  --quiet               the summary only
Options of live and replay:
%STREAM%Options of headless, live and replay: the window
  --ui                  open the window (camera, graph, route, stats, source, settings);
                        in it, click a node to route to it, R records, F1 helps
  --no-ui               no window (the default)
  --screenshot FILE     save the window as PNG after --after-frames frames, then close
  --after-frames N      frames processed before the screenshot (60)
  --click-bearing AZ,EL click the graph at this bearing halfway there, as a user would
  --state FILE          the window's state as JSON with the screenshot (for tests)
Options of demo features and bench features:
  --panorama FILE       equirectangular panorama (default: the bundled one)
  --views N             number of views (demo 8, bench 40)
  --step DEG            yaw between views (9)
  --pitch DEG           pitch of every view (0)
  --threshold T         hessianThreshold (1000)
  --octaves N           nOctaves (3)
  --layers N            nOctaveLayers (2: filter sizes 9, 15, 21, 27 in octave 1)
  --max-keypoints N     keep the N strongest (0: all)
  --sample-step N       sampling step of the first octave (1)
demo features only:
  --out FILE            annotated PNG (microsnap-features.png)
bench features only:
  --orb-features N      ORB's nfeatures (500)
  --sweeps N            passes over all views; each view keeps its best time (5)
  --no-orb              measure U-SURF alone
)";

// No command: the window on the bundled pivot, with the window's options if
// any are given; without a display, the experiment told as text, unless
// window options ask for what only a window does.  `--script FILE` alone is
// the demo's (microsnap demo --script FILE), as it always was.
int runWithoutCommand(const std::vector<std::string>& args) {
  using namespace microsnap::app;
  std::set<std::string> values(kUiOptionNames.begin(), kUiOptionNames.end());
  values.insert("script");
  const Options o("microsnap", args, values);
  const auto asked = std::find_if(kUiOptionNames.begin(), kUiOptionNames.end(),
                                  [&](const std::string& name) { return o.has(name); });
  const bool windowAsked = asked != kUiOptionNames.end();
  if (!windowAsked && o.has("script")) return runPivotDemo(args);
  const microsnap::ui::WindowOptions window = windowOptionsFrom(o);  // its mistakes first
  if (microsnap::ui::displayAvailable()) return runBundledUi(window, o.text("script", ""));
  if (windowAsked) {
    std::cerr << "error: microsnap: --" << *asked
              << " is an option of the window, and no display can be opened (is DISPLAY "
                 "set? without one, run it under xvfb-run); 'microsnap demo' tells the "
                 "experiment as text\n";
    return 2;
  }
  std::cerr << "(no display: the pivot experiment as text; see README for the window)\n";
  return runPivotDemo(args);
}

// The usage text with the options live and replay share filled in.
std::string usage() {
  std::string u = kUsage;
  const std::string mark = "%STREAM%";
  u.replace(u.find(mark), mark.size(), microsnap::app::kStreamOptionsHelp);
  return u;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace microsnap::app;
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (!args.empty() && (args[0] == "help" || args[0] == "--help" || args[0] == "-h")) {
      std::cout << usage();
      return 0;
    }
    if (args.empty() || args[0].rfind("--", 0) == 0) return runWithoutCommand(args);
    if (args[0] == "demo") {
      if (!args.empty()) args.erase(args.begin());
      if (!args.empty() && args[0] == "features")
        return runFeatureDemo({args.begin() + 1, args.end()});
      return runPivotDemo(args);
    }
    if (args[0] == "headless") return runHeadless({args.begin() + 1, args.end()});
    if (args[0] == "live") return runLive({args.begin() + 1, args.end()});
    if (args[0] == "replay") return runReplay({args.begin() + 1, args.end()});
    if (args[0] == "bench") {
      const std::string what = args.size() >= 2 ? args[1] : "";
      const std::vector<std::string> rest(args.begin() + std::min<std::size_t>(2, args.size()),
                                          args.end());
      if (what == "features") return runFeatureBench(rest);
      if (what == "pipeline") return runPipelineBench(rest);
      if (what == "route") return runRouteBench(rest);
      if (what == "net") return runNetBench(rest);
      if (what == "ui") return runUiBench(rest);
      throw UsageError(
          "microsnap bench: expected 'bench features', 'bench pipeline', 'bench route', "
          "'bench net' or 'bench ui'");
    }
    throw UsageError("microsnap: unknown command '" + args[0] + "'");
  } catch (const UsageError& e) {
    std::cerr << "error: " << e.what() << "\n\n" << usage();
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
