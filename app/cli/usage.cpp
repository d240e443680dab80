#include "app/cli/usage.h"

#include "app/cli/commands.h"
#include "app/cli/map_options.h"
#include "app/cli/stream_options.h"
#include "app/pipeline/pipeline.h"

namespace microsnap::app {

namespace {

constexpr const char* kCommands = R"(usage: microsnap [COMMAND] [OPTIONS]

Commands:
  (none) [--screenshot FILE --after-frames N --click-bearing AZ,EL --state FILE]
                        the window on the bundled pivot script, with the window's
                        options below (the demo below when there is no display)
  demo [--script FILE]  the pivot experiment on the bundled panorama, as text:
                        the route to a target as the camera turns, the loop closing
  demo features         U-SURF on views of the bundled panorama:
                        features and time per view, annotated PNG
  headless SCRIPT [--quiet] [--record DIR] [--save MAP] [--map MAP]
                        a scripted experiment (docs/HEADLESS.md): JSON per frame and a
                        summary; exit 0 expectations hold, 1 one failed, 2 bad script;
                        --record writes the stream to DIR as a recording with the virtual
                        camera's truth as its ground truth (replay it with --expect);
                        --save keeps the map in the SQLite file MAP (docs/MAP_FILE.md);
                        --map starts on a saved map, relocalized first
                        (docs/RELOCALIZATION.md)
  live [--port P] [--web [PORT]] [--record DIR] [--target AZ,EL] ...
                        receive a microsnap-send stream over UDP (and with --web a
                        phone's browser over HTTPS) and map it live: JSON per frame
                        and a summary (docs/PROTOCOL.md, docs/WEB_SENDER.md)
  replay DIR [--fast | --speed X] [--start S] [--target AZ,EL] [--expect FILE] ...
                        a recording in the EuRoC/ASL layout (ours or a public EuRoC
                        sequence) or a TUM RGB-D sequence (rgb.txt, groundtruth.txt)
                        through the same processing, with a progress bar
  eval SET [--method usurf|orb|whole-image|bow] [--sequence L] [--contrast-window W]
           [--out REPORT.json] [--mcl-particles N] [--mcl-sigma S] [--mcl-scatter F]
           [--mcl-gain G] [--mcl-contrast-window W] [--mcl-uniform-scatter]
           [--mcl-seed N]
           [--extent S1 [--extent-unit U]] [--plots DIR]
           [--progress | --no-progress]
                        seed 001's localization benchmark on a set (docs/EVAL.md):
                        SET/ref/, SET/query/ images and SET/ground_truth.csv, or
                        Nordland's SET/summer/ and SET/winter/, a panorama rendered
                        from SET/panorama_set.json, a EuRoC or TUM recording with
                        ground truth (told from what SET holds); every
                        query against every reference: WTA accuracy, Recall@1/5, the
                        precision-recall curve and its AUC, the aliasing A, Monte Carlo
                        localization over the route, the evaluator E = A*L/(S*R), the
                        median time per query, as JSON (also written to --out);
                        --sequence L matches sequences of L queries (SeqSLAM); --plots
                        writes pr_curve.png, similarity.png, accuracy_along_route.png;
                        a progress bar on a terminal, plain lines with --progress; exit
                        2 for a bad option or set, the file and line named
  map info MAP          what a map file (docs/MAP_FILE.md) says of itself: its schema,
                        source, creation time, nodes, arcs and parameters
  map export MAP --format graphml|csv|lgf --out PATH [--force]
                        the map's view graph for other tools: a GraphML or LEMON LGF
                        file, or (csv) a folder receiving nodes.csv and arcs.csv; an
                        existing file, or a folder holding files, is kept unless --force
  relay [--listen [HOST:]PORT] [--to HOST:PORT] [--link SPEC] [--back SPEC] [--seconds S]
                        a UDP relay through a lossy link: what comes to --listen
                        (127.0.0.1:5601) goes on to --to (127.0.0.1:5600) lost,
                        delayed or reordered as SPEC says (as bench net's --link), the
                        answers back through --back (default: SPEC, seeded apart);
                        counts as JSON at Ctrl-C or after S seconds
  bench features        speed and quality of U-SURF beside OpenCV's ORB, as JSON
  bench pipeline [--panorama FILE] [--seconds S] [--prior-nodes N] [--pitch-rate DEG_S]
                 [--route tree|dijkstra|astar|bidirectional] [--weighting 0|1]
                        frames per second of the whole stage on a pivot, as JSON
  bench route [--nodes N] [--queries Q] [--neighbours K (12: ~14 arcs per node)]
              [--map MAP] [--landmarks L] [--seed S]
                        route time on a synthetic view graph, or with --map on a saved
                        map's: Dijkstra, A* and bidirectional A* on the graph and on a
                        snapshot, and A* with L landmarks (16 with --map, else 0), as
                        JSON; exits 1 if any route's length differs from Dijkstra's
  bench net [--seconds S] [--flood-rate N] [--quality Q] [--link SPEC] [--sweep]
            [--one-way] [--fec auto|off|N%] [--no-adapt]
                        the stream on loopback: 30 fps of ~110 kB JPEG + 200 Hz gyro,
                        loss and the receiver thread's CPU share, clean and under a flood;
                        through a lossy link SPEC ("loss=2%,burst=5,delay=20ms,jitter=5ms,
                        dup=1%,reorder=1%,seed=1"), or --sweep: none, 1%, 5%, 2% in
                        bursts of 5, 20%: frames delivered, latency, bytes sent, with
                        the answers (nacks, reports), parity and rate adaptation of
                        microsnap-send unless turned off
  bench ui [--frames N] [--script FILE] [--repeat N]
                        the window's frame time with 4k and 100k nodes, and the
                        processing rate with the window open against headless
  bench aliasing [--panorama FILE[,FILE...]] [--seeds N] [--keep DIR]
                        the context guard alone against aliasing: each panorama with a
                        quarter of it copied 120 degrees away, a 420-degree pivot with no
                        bound on closures (closureSlack_deg 360), with the gyro and with
                        vision, seeds 1..N (3): false closures per run as JSON; exit 1
                        on a false closure or a gyro run whose loop never closed;
                        --keep DIR keeps the aliased panoramas there
  bench map [--nodes N] [--arcs-per-node A] [--keyframes K] [--features F] [--repeat R]
            [--dir DIR]
                        save and load time of a synthetic map of N nodes (100000) with
                        about A arcs each (20) and K keyframes (0) of F features (300)
                        with a 256-word vocabulary, median of R runs (3), written in DIR
                        (the temporary folder), the loaded graph's digest checked; a table
  bench relocalize [--script S] [--trials N] [--keyframes K] [--pitch DEG] [--seed N]
                        kidnap trials: the script (the pivot) maps its panorama, then
                        the camera is put down at N random headings (100) and pitches
                        within DEG (10) of the script's, and each view is localized
                        against the keyframes (padded to K with another panorama's
                        views): correct within 5 deg, confidently wrong, unknown, and
                        the query's time, as JSON; exit 1 on a confidently wrong answer
  help [params]         this text; with params, the parameters alone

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
  --deadline MS         ask the sender again for a frame's lost fragments (Nacks) until MS
                        after its first arrived, 1..1000 (default: 1.5 frame periods)
  --no-answers          send the sender nothing: lost fragments lose their frame (and,
                        keyed, sessions are not bound to this receiver)
  --allow-unbound       keyed: also take senders that cannot read answers (microsnap-send
                        --one-way), whose captured sessions could be replayed here
  --web [PORT]          also serve the web sender page over HTTPS on PORT (8443): a
                        phone opens the address printed (with its #token=) and streams
                        its camera and gyroscope; the route shows on its screen
  --web-bind ADDR       the page's address (default: every address; --web-http: 127.0.0.1)
  --web-cert-dir DIR    where the self-signed certificate is kept (made on first use):
                        $XDG_CONFIG_HOME/microsnap/web or ~/.config/microsnap/web
  --web-token TOKEN     the token a page must present, 8..64 of a-z 0-9 (default: random)
  --web-http            plain HTTP, on a loopback address only (tests on this machine)
  --web-root DIR        the page's files (default: the build's assets/web)
  --quiet               the summary only
  Exit status: 0 when at least one frame was mapped; 1 when none was, with the reason
  (nothing arrived, another protocol version or key, another session holding the
  receiver, ...); 2 for a bad option, key file or --record folder.
Options of replay:
  --fast                as fast as possible (default: real time by the timestamps)
  --speed X             X times real time
  --start S             begin S seconds into the recording
  --no-gyro             leave the recording's gyro out: the orientation from vision alone
  --camera FILE         the camera of this sensor.yaml (EuRoC's keys) instead of the
                        recording's: a TUM RGB-D sequence whose name is not TUM's
  --expect FILE         score against the recording's ground truth: FILE holds `expect`
                        (and `target`) lines of the script grammar; exit 1 if one fails
  --same-place DEG      with a ground truth: two sightings of a node whose true bearings
                        differ by more are two places (a false closure) (2)
  --progress, --no-progress   the progress bar (default: when stderr is a terminal)
  --quiet               the summary only
Options of live and replay:
%STREAM%%MAP%Options of headless, live and replay: the window
  --ui                  open the window (camera, graph, route, stats, source, settings,
                        benchmark); in it, click a node to route to it, R records, F1 helps
  --no-ui               no window (the default)
  --screenshot FILE     save the window as PNG after --after-frames frames, then close
  --after-frames N      frames processed before the screenshot (60)
  --click-bearing AZ,EL click the graph at this bearing halfway there, as a user would
  --state FILE          the window's state as JSON with the screenshot (for tests)
  --benchmark SET       open the Benchmark panel and run microsnap eval on SET at once;
                        the screenshot waits for the run (docs/EVAL.md)
  --benchmark-method M  the method of that run (usurf)
Options of demo features and bench features:
  --panorama FILE       equirectangular panorama (default: the bundled one)
  --views N             number of views (demo 8, bench 40)
  --step DEG            yaw between views (9)
  --pitch DEG           pitch of every view (0)
%USURF%demo features only:
  --out FILE            annotated PNG (microsnap-features.png)
bench features only:
  --orb-features N      ORB's nfeatures (500)
  --sweeps N            passes over all views; each view keeps its best time (5)
  --no-orb              measure U-SURF alone
)";

constexpr const char* kParameters =
    R"(
Parameters: `param NAME VALUE` in a headless script, --param NAME=VALUE in live and
replay, and in the window's Settings those with a slider (`microsnap help params`
prints this list alone):
)";

}  // namespace

std::string usage(bool parameters) {
  std::string u = kCommands;
  const std::string mark = "%STREAM%";
  u.replace(u.find(mark), mark.size(), kStreamOptionsHelp);
  const std::string maps = "%MAP%";
  u.replace(u.find(maps), maps.size(), kMapOptionsHelp);
  const std::string usurf = "%USURF%";
  u.replace(u.find(usurf), usurf.size(), usurfOptionsHelp());
  if (parameters) u += kParameters + parametersHelp();
  return u;
}

}  // namespace microsnap::app
