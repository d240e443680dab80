// microsnap live: receive a sender's stream over UDP and map it as it comes.
//   receiver thread (net/) -> HandoffQueue (newest frame wins) -> this thread:
//   StreamProcessor (decode, U-SURF, stage, route) -> JSON lines on stdout.
// With --record DIR a recorder thread writes every received item, in the
// EuRoC/ASL layout, from its own queue, so a slow frame never costs the
// recording a frame.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include "app/cli/commands.h"
#include "app/cli/map_options.h"
#include "app/cli/page_line.h"
#include "app/cli/stream_options.h"
#include "app/report/json.h"
#include "app/stream/queue_items.h"
#include "app/stream/stream_processor.h"
#include "app/stream/stream_recorder.h"
#include "app/window_session/ui_session.h"
#include "net/receiver.h"

namespace microsnap::app {

namespace {

std::atomic<bool> gStop{false};

extern "C" void onSignal(int) {
  gStop = true;
}

// Writes what the receiver hands it, on its own thread, until the stream
// ends; what is recorded follows the processing's session rule
// (SessionRecorder).  A failing disk stops the recording (said once), never
// the live run.
class Recorder {
 public:
  Recorder(std::string dir, net::HandoffQueue& queue) : recording_(std::move(dir)), queue_(queue) {
    thread_ = std::jthread([this] { run(); });
  }
  ~Recorder() { join(); }
  void join() {
    if (thread_.joinable()) thread_.join();
  }
  [[nodiscard]] std::string json() const {
    return "{\"dir\": " + jsonString(recording_.dir()) +
           ", \"frames\": " + std::to_string(recording_.frames()) +
           ", \"gyro\": " + std::to_string(recording_.gyro()) +
           ", \"dropped_frames\": " + std::to_string(queue_.droppedFrames()) +
           ", \"error\": " + (error_.empty() ? "null" : jsonString(error_)) + "}";
  }

 private:
  void run() {
    while (true) {
      auto item = queue_.pop(std::chrono::milliseconds(200));
      if (!item) {
        if (queue_.closed()) break;
        continue;
      }
      if (std::holds_alternative<net::EndItem>(*item)) break;
      if (!error_.empty()) continue;
      try {
        recording_.take(*item);
      } catch (const std::exception& e) {
        error_ = e.what();
        std::cerr << "error: recording stopped: " << error_ << "\n";
      }
    }
    try {
      recording_.close();
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
      std::cerr << "error: recording not closed: " << e.what() << "\n";
    }
  }

  SessionRecorder recording_;
  net::HandoffQueue& queue_;
  std::string error_;
  std::jthread thread_;  // joined by join() once the stream has ended
};

void announce(const net::HelloItem& h) {
  std::cerr << "sender '" << h.hello.name << "' at " << h.sender << ": " << h.hello.width << "x"
            << h.hello.height << ", " << h.hello.frameRate_hz << " fps, gyro "
            << (h.hello.gyroRate_hz > 0 ? std::to_string(h.hello.gyroRate_hz) + " Hz" : "none")
            << std::endl;
}

// --record: the folder exists (made if need be), is a folder, can be written
// and holds no recording yet; else a UsageError naming it, before streaming.
void prepareRecordingFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) {
    throw UsageError("--record: '" + dir + "' is not a folder and cannot be made one" +
                     (ec ? ": " + ec.message() : ""));
  }
  if (fs::exists(fs::path(dir) / "cam0" / "data.csv")) {
    throw UsageError("--record: '" + dir +
                     "' already holds a recording (cam0/data.csv); choose a new folder");
  }
  const fs::path probe = fs::path(dir) / ".microsnap-write-test";
  const bool writable = std::ofstream(probe).good();
  fs::remove(probe, ec);
  if (!writable) throw UsageError("--record: cannot write in '" + dir + "'");
}

// Seconds since the receiver last accepted a datagram of its session, or since
// `started` while no session has begun.
double secondsWithoutAcceptedDatagram(const net::Receiver& receiver,
                                      std::chrono::steady_clock::time_point started) {
  const double silence = receiver.silence_s();
  return silence >= 0
             ? silence
             : std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

// Why a run mapped no frame, from the counts: every cause that occurred.
std::string whyNoFrame(const net::ReceiverStats& s, const StreamCounts& c) {
  std::vector<std::string> causes;
  auto add = [&](std::uint64_t n, const std::string& what) {
    if (n > 0) causes.push_back(std::to_string(n) + " " + what);
  };
  const auto rejected = [&](net::Reject r) { return s.rejected[static_cast<std::size_t>(r)]; };
  if (s.datagrams == 0) {
    return s.web ? "no datagram arrived (is the sender sending to this port, or the web page open "
                   "and streaming?)"
                 : "no datagram arrived (is the sender sending to this port?)";
  }
  add(s.foreignAddress, "datagrams from an address other than --accept-from");
  add(rejected(net::Reject::BadVersion),
      "datagrams of another protocol version (both ends need the same microsnap)");
  add(rejected(net::Reject::Unauthenticated), "datagrams without a tag (the sender has no key)");
  add(rejected(net::Reject::BadTag), "datagrams with a wrong tag (the key files differ)");
  add(s.staleHellos, "keyed hellos stamped more than 60 s from this clock (set both clocks)");
  add(s.unbound,
      "keyed datagrams not bound to this receiver (a sender that cannot read answers needs "
      "--allow-unbound; else a replayed capture)");
  add(s.replayed, "replayed datagrams");
  add(rejected(net::Reject::Malformed), "malformed datagrams (last: " + s.lastMalformed + ")");
  add(s.otherSession, "datagrams of other sessions while session " + std::to_string(s.session) +
                          " held the receiver");
  add(s.beforeHello, "datagrams before any hello");
  add(s.framesDroppedTotal(), "frames dropped in reassembly");
  add(static_cast<std::uint64_t>(c.undecodable + c.rejected), "frames received but not usable");
  add(static_cast<std::uint64_t>(c.otherCamera), "frames and gyro items of another camera");
  if (causes.empty()) return s.hellos > 0 ? "the sender sent no frame" : "no hello arrived";
  std::string out;
  for (const std::string& cause : causes) out += (out.empty() ? "" : "; ") + cause;
  return out;
}

// `--web` alone is `--web 8443`: its port may be left out.
std::vector<std::string> withWebPort(std::vector<std::string> args) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--web" && (i + 1 == args.size() || args[i + 1].starts_with("--"))) {
      args.insert(args.begin() + static_cast<std::ptrdiff_t>(i) + 1, "8443");
    }
  }
  return args;
}

// --web's options as the receiver's web configuration; nullopt without --web.
std::optional<net::WebConfig> webConfigFrom(const Options& o) {
  const bool any = o.has("web-bind") || o.has("web-cert-dir") || o.has("web-root") ||
                   o.has("web-token") || o.flag("web-http");
  if (!o.has("web")) {
    if (any)
      throw UsageError(
          "--web-bind, --web-cert-dir, --web-root, --web-token and --web-http need --web");
    return std::nullopt;
  }
  if (o.has("key-file")) {
    throw UsageError(
        "--web with --key-file: a page cannot sign its datagrams with the key file's key (its "
        "WebSocket is authenticated by the run's token, over TLS); use one of the two");
  }
  net::WebConfig web;
  web.port = static_cast<std::uint16_t>(o.integer("web", 8443, 0, 65535));
  web.tls = !o.flag("web-http");
  web.bindAddress = o.text("web-bind", "");
  web.certificateDir = o.text("web-cert-dir", "");
  web.root = o.text("web-root", std::string(MICROSNAP_ASSETS_DIR) + "/web");
  web.token = o.text("web-token", "");
  if (o.has("web-token")) {
    const bool plain = std::all_of(web.token.begin(), web.token.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    });
    if (web.token.size() < 8 || web.token.size() > 64 || !plain) {
      throw UsageError("--web-token expects 8..64 lowercase letters and digits, got '" +
                       web.token.substr(0, 80) + "'");
    }
  }
  return web;
}

// Where a phone opens the page: the server's URL with this machine's
// addresses in place of "every address", and the token after '#' (kept out
// of requests and logs; the page hands it to its WebSocket).
void announceWeb(const net::WebServer& web) {
  std::string url = web.url();
  const std::string token = "/#token=" + web.token();
  std::cerr << "web sender page: ";
  const auto port = std::to_string(web.port());
  if (url.find("[::]") != std::string::npos || url.find("0.0.0.0") != std::string::npos) {
    const std::string scheme = url.substr(0, url.find("://") + 3);
    bool first = true;
    for (const std::string& a : net::interfaceAddresses()) {
      std::cerr << (first ? "" : "  or ") << scheme
                << (a.find(':') != std::string::npos ? "[" + a + "]" : a) << ":" << port << token;
      first = false;
    }
    std::cerr << (first ? "" : "  or ") << scheme << "localhost:" << port << token << "\n";
  } else {
    std::cerr << url << token << "\n";
  }
  if (!web.fingerprint().empty()) {
    std::cerr << "web certificate " << (web.certificateMade() ? "made" : "kept")
              << ", SHA-256 fingerprint " << web.fingerprint()
              << " (the browser shows it: check it before you accept the certificate)\n";
  }
  std::cerr << std::flush;
}

}  // namespace

int runLive(const std::vector<std::string>& givenArgs) {
  const std::vector<std::string> args = withWebPort(givenArgs);
  std::set<std::string> valueOptions = {
      "bind", "port",     "accept-from",  "key-file", "record",    "idle", "queue", "deadline",
      "web",  "web-bind", "web-cert-dir", "web-root", "web-token", "map",  "save"};
  valueOptions.insert(kStreamOptions.begin(), kStreamOptions.end());
  valueOptions.insert(kUiOptionNames.begin(), kUiOptionNames.end());
  const Options o("microsnap live", args, valueOptions,
                  {"quiet", "ui", "no-ui", "no-answers", "allow-unbound", "web-http"});
  const bool withUi = o.flag("ui") && !o.flag("no-ui");
  net::ReceiverConfig config;
  config.bindAddress = o.text("bind", "");  // every address, IPv6 and IPv4
  config.port = static_cast<std::uint16_t>(o.integer("port", 5600, 0, 65535));
  config.acceptFrom = o.text("accept-from", "");
  config.answers.enabled = !o.flag("no-answers");
  config.allowUnbound = o.flag("allow-unbound");
  config.web = webConfigFrom(o);
  if (o.has("deadline")) {
    config.answers.deadline_ns = static_cast<std::int64_t>(o.real("deadline", 0, 1, 1000) * 1e6);
  }
  const double idle_s = o.real("idle", 0, 0, 1e6);
  const int queueFrames = o.integer("queue", 4, 1, 1000);
  PipelineParams params;
  TargetPlan target;
  try {
    if (o.has("key-file")) config.key = net::loadKeyFile(o.text("key-file", ""));
    params = streamParamsFrom(o);
    target = targetFrom(o);
  } catch (const ScriptError& e) {
    throw UsageError(std::string("--params-from: ") + e.what());
  } catch (const UsageError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  const std::string recordDir = o.text("record", "");
  if (!recordDir.empty()) prepareRecordingFolder(recordDir);  // before a datagram is taken

  net::HandoffQueue queue(static_cast<std::size_t>(queueFrames),
                          net::HandoffQueue::Policy::NewestWins);
  // The recording keeps every frame the receiver hands on: a disk that falls
  // 256 frames behind holds the receiver up (the socket then loses datagrams,
  // counted), never a frame silently missing from the recording.
  std::unique_ptr<net::HandoffQueue> recordQueue;
  if (!recordDir.empty()) {
    recordQueue =
        std::make_unique<net::HandoffQueue>(256, net::HandoffQueue::Policy::Block, 1 << 16);
  }
  net::Receiver receiver(config, queue, recordQueue.get());
  receiver.start();  // std::runtime_error naming address and port
  std::unique_ptr<Recorder> recorder;
  if (recordQueue) recorder = std::make_unique<Recorder>(recordDir, *recordQueue);
  std::cerr << "listening on " << receiver.boundEndpoint()
            << (config.key.empty() ? "" : " (authenticated)")
            << (recordDir.empty() ? "" : ", recording to " + recordDir) << std::endl;
  if (receiver.web()) announceWeb(*receiver.web());

  gStop = false;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const bool quiet = o.flag("quiet");
  const bool web = receiver.web() != nullptr;
  StreamProcessor processor(
      params, target,
      quiet && !web ? StreamProcessor::LineSink{}
                    : [&](const std::string& line) {
                        if (!quiet) std::cout << line << "\n";
                        if (!web) return;
                        if (auto page = pageLine(line)) receiver.toPages(std::move(*page));
                      },
      [](const std::string& w) { std::cerr << "warning: " << w << "\n"; });
  startOnMapFrom(o, processor);
  if (withUi) {
    const std::string name = "live " + receiver.boundEndpoint() +
                             (web ? " and the web page at " + receiver.web()->url() : "");
    runStreamWithUi(
        processor, queue, name, [&] { return receiver.stats().lines(); },
        windowOptionsFrom(o), &gStop);
  } else {
    const auto started = std::chrono::steady_clock::now();
    bool announced = false;
    QueueItems items(queue, "live " + receiver.boundEndpoint(), {}, std::chrono::milliseconds(100));
    while (!gStop) {
      auto item = items.next();
      if (!item) {  // the queue is empty: everything that arrived is processed
        if (!items.waiting()) break;
        if (idle_s > 0 && secondsWithoutAcceptedDatagram(receiver, started) >= idle_s) {
          std::cerr << "no datagram accepted for " << idle_s << " s: stopping\n";
          break;
        }
        continue;
      }
      if (!announced && std::holds_alternative<net::HelloItem>(*item)) {
        announce(std::get<net::HelloItem>(*item));
        announced = true;
      }
      if (!processor.consume(std::move(*item))) break;
    }
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  receiver.stop();
  if (recordQueue) {
    recordQueue->push(net::EndItem{"stopped"});  // after everything the receiver pushed
    recorder->join();
  }
  const net::ReceiverStats stats = receiver.stats();
  std::cout << "{\"summary\": true, \"mode\": \"live\", \"end\": "
            << jsonString(!processor.endReason().empty() ? processor.endReason()
                          : gStop                        ? "signal"
                          : withUi                       ? "window closed"
                                                         : "idle")
            << ", " << processor.summaryMembers() << ", \"receiver\": " << stats.json()
            << ", \"recording\": " << (recorder ? recorder->json() : "null") << "}" << std::endl;
  if (processor.counts().frames == 0) {
    std::cerr << "error: no frame was mapped: " << whyNoFrame(stats, processor.counts()) << "\n";
    return 1;
  }
  return saveMapFrom(o, processor, "microsnap live " + receiver.boundEndpoint()) ? 0 : 1;
}

}  // namespace microsnap::app
