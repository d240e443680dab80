// microsnap live: receive a sender's stream over UDP and map it as it comes.
//   receiver thread (net/) -> HandoffQueue (newest frame wins) -> this thread:
//   StreamProcessor (decode, U-SURF, stage, route) -> JSON lines on stdout.
// With --record DIR a recorder thread writes every received item, in the
// EuRoC/ASL layout, from its own queue, so a slow frame never costs the
// recording a frame.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include "app/cli/commands.h"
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
  if (s.datagrams == 0) return "no datagram arrived (is the sender sending to this port?)";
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

}  // namespace

int runLive(const std::vector<std::string>& args) {
  std::set<std::string> valueOptions = {"bind", "port",  "accept-from", "key-file",
                                        "record", "idle", "queue",       "deadline"};
  valueOptions.insert(kStreamOptions.begin(), kStreamOptions.end());
  valueOptions.insert(kUiOptionNames.begin(), kUiOptionNames.end());
  const Options o("microsnap live", args, valueOptions, {"quiet", "ui", "no-ui", "no-answers", "allow-unbound"});
  const bool withUi = o.flag("ui") && !o.flag("no-ui");
  net::ReceiverConfig config;
  config.bindAddress = o.text("bind", "");  // every address, IPv6 and IPv4
  config.port = static_cast<std::uint16_t>(o.integer("port", 5600, 0, 65535));
  config.acceptFrom = o.text("accept-from", "");
  config.answers.enabled = !o.flag("no-answers");
  config.allowUnbound = o.flag("allow-unbound");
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

  gStop = false;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const bool quiet = o.flag("quiet");
  StreamProcessor processor(
      params, target,
      quiet ? StreamProcessor::LineSink{}
            : [](const std::string& line) { std::cout << line << "\n"; },
      [](const std::string& w) { std::cerr << "warning: " << w << "\n"; });
  if (withUi) {
    const std::string name = "live " + receiver.boundEndpoint();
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
  return 0;
}

}  // namespace microsnap::app
