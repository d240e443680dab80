// microsnap bench net: a Sender and a Receiver in one process on loopback.
// The sender runs on the calling thread, paced by the wall clock like a
// camera; a consumer thread takes the HandoffQueue as processing would.  The
// same stream runs twice: clean, and while a flood thread sends garbage and
// another session's fragments at a fixed rate.
#include "app/bench/net_bench.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "app/cli/cli.h"
#include "app/cli/link_options.h"
#include "app/report/statistics.h"
#include "net/handoff_queue.h"
#include "net/link_relay.h"
#include "net/rate_control.h"
#include "net/receiver.h"
#include "net/sender.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;
using Bytes = std::vector<std::uint8_t>;

struct NetBenchParams {
  double seconds = 10;
  double frameRate_hz = 30;
  double gyroRate_hz = 200;
  int floodRate_hz = 100'000;
  int jpegQuality = 95;
  std::size_t queueFrames = 4;  // as microsnap live
  bool answers = true;          // the receiver's Nacks and the sender's retransmission
  net::RateControl::Params rate;  // parity and rate adaptation (adaptive by default)
};

// The stream's JPEGs at each of the rate control's quality steps.
using JpegLadder = std::vector<std::vector<Bytes>>;

double millisecondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double secondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// 640x480 colour noise at a tenth of the resolution, scaled up: a texture
// that JPEG compresses about as well as a detailed scene (~110 kB at 95).
std::vector<Bytes> makeJpegs(int count, int quality) {
  std::vector<Bytes> out;
  for (int i = 0; i < count; ++i) {
    cv::RNG rng(static_cast<std::uint64_t>(i) + 1);
    cv::Mat coarse(48, 64, CV_8UC3);
    rng.fill(coarse, cv::RNG::UNIFORM, 0, 256);
    cv::Mat image;
    cv::resize(coarse, image, cv::Size(640, 480), 0, 0, cv::INTER_CUBIC);
    Bytes jpeg;
    cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality});
    out.push_back(std::move(jpeg));
  }
  return out;
}

// What processing saw: frames, gyro, the longest wait between two frames,
// and each frame's latency from its capture (on the sender's clock, which
// here is this process's) to the moment processing took it.
struct Consumed {
  std::uint64_t frames = 0, gyroReadings = 0;
  double maxGap_ms = 0;
  std::vector<double> latency_ms;
};

Consumed consume(net::HandoffQueue& queue, const std::atomic<bool>& stopped,
                 Clock::time_point streamStart) {
  Consumed c;
  std::optional<Clock::time_point> last;
  for (;;) {
    auto item = queue.pop(std::chrono::milliseconds(50));
    if (!item) {
      if (stopped) break;
      continue;
    }
    if (std::holds_alternative<net::EndItem>(*item)) break;
    if (const auto* g = std::get_if<net::GyroItem>(&*item)) c.gyroReadings += g->readings.size();
    if (const auto* f = std::get_if<net::FrameItem>(&*item)) {
      const auto now = Clock::now();
      if (last) c.maxGap_ms = std::max(c.maxGap_ms, millisecondsBetween(*last, now));
      last = now;
      ++c.frames;
      c.latency_ms.push_back(millisecondsBetween(streamStart, now) - 1e-6 * static_cast<double>(f->capture_ns));
    }
  }
  return c;
}

// Datagrams the flood cycles through: half random bytes, half valid fragments
// of a session other than the stream's (those cost the receiver a CRC).
std::vector<Bytes> floodDatagrams() {
  std::mt19937 rng(5);
  std::vector<Bytes> out;
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> length(64, net::kMaxDatagramBytes);
  Bytes jpeg(300'000);
  for (auto& b : jpeg) b = static_cast<std::uint8_t>(byte(rng));
  const auto fragments = net::fragment(jpeg, 0, 0);
  net::Header other;
  other.session = 0xBADC0DE;
  for (std::size_t i = 0; i < 256; ++i) {
    Bytes garbage(length(rng));
    for (auto& b : garbage) b = static_cast<std::uint8_t>(byte(rng));
    out.push_back(std::move(garbage));
    other.sequence = static_cast<std::uint32_t>(i);
    out.push_back(net::encode(other, fragments[i % fragments.size()], {}));
  }
  return out;
}

// Sends `rate_hz` datagrams a second in 1 ms slices until `stop`; returns how many.
std::uint64_t flood(std::uint16_t port, int rate_hz, const std::atomic<bool>& stop) {
  const auto datagrams = floodDatagrams();
  net::Sender sender("127.0.0.1", port, {});
  const auto start = Clock::now();
  std::uint64_t sent = 0;
  for (std::int64_t slice = 1; !stop; ++slice) {
    const auto due = static_cast<std::uint64_t>(slice * rate_hz / 1000);
    for (; sent < due; ++sent) sender.raw(datagrams[sent % datagrams.size()]);
    std::this_thread::sleep_until(start + std::chrono::milliseconds(slice));
  }
  return sent;
}

net::Hello benchHello(const NetBenchParams& p) {
  net::Hello h;
  h.width = 640;
  h.height = 480;
  h.fx = h.fy = 500;
  h.cx = 319.5;
  h.cy = 239.5;
  h.frameRate_hz = p.frameRate_hz;
  h.gyroRate_hz = p.gyroRate_hz;
  h.name = "bench net";
  return h;
}

struct StreamSent {
  std::uint64_t frames = 0, gyroReadings = 0, datagrams = 0;
  std::uint64_t captured = 0, skipped = 0;  // frames the camera made; left out by the rate control
  double jpegBytes = 0;                     // of the frames sent
  int lowestQuality = 100, finalQuality = 100, finalRateDivisor = 1;
  double wall_s = 0;
};

// The camera: a frame every 1/frameRate s, the gyro readings due by then
// before it, a hello once a second, a bye at the end.
StreamSent sendStream(net::Sender& sender, const NetBenchParams& p, const JpegLadder& ladder,
                      Clock::time_point start) {
  StreamSent s;
  const auto framePeriod = std::chrono::duration<double>(1.0 / p.frameRate_hz);
  const auto frames = static_cast<std::uint64_t>(p.seconds * p.frameRate_hz);
  std::uint64_t gyroSent = 0;
  std::mt19937 rng(3);
  std::normal_distribution<double> rate(0.0, 0.3);
  for (std::uint64_t i = 0; i < frames; ++i) {
    const auto due = start + std::chrono::duration_cast<Clock::duration>(framePeriod * i);
    std::this_thread::sleep_until(due);
    const double t_s = secondsBetween(start, Clock::now());
    // Once a second, and (answers on) with every frame until the receiver has
    // answered: a lost hello would lose every frame up to the next.
    if (i % static_cast<std::uint64_t>(std::max(1.0, p.frameRate_hz)) == 0 ||
        (p.answers && !sender.heard())) {
      sender.hello(benchHello(p));
    }
    std::vector<net::GyroReading> gyro;
    for (; static_cast<double>(gyroSent) < t_s * p.gyroRate_hz; ++gyroSent) {
      const auto t_ns =
          static_cast<std::int64_t>(static_cast<double>(gyroSent) * 1e9 / p.gyroRate_hz);
      gyro.push_back({t_ns, {rate(rng), rate(rng), rate(rng)}});
    }
    if (!gyro.empty()) sender.gyro(gyro);
    // As microsnap-send does: the quality step and the frame rate the
    // receiver's reports call for.
    const net::RateState rate = sender.rate();
    const int quality = net::RateControl::qualityAt(p.jpegQuality, rate.qualityStep);
    s.lowestQuality = std::min(s.lowestQuality, quality);
    s.finalQuality = quality;
    s.finalRateDivisor = rate.rateDivisor;
    if (i % static_cast<std::uint64_t>(rate.rateDivisor) != 0) {
      ++s.skipped;
      continue;
    }
    const std::vector<Bytes>& jpegs = ladder[static_cast<std::size_t>(rate.qualityStep)];
    const Bytes& jpeg = jpegs[i % jpegs.size()];
    s.jpegBytes += static_cast<double>(jpeg.size());
    ++s.frames;
    sender.frame(jpeg, static_cast<std::int64_t>(t_s * 1e9));
  }
  s.wall_s = secondsBetween(start, Clock::now());
  // Two frame periods for the last frames' answers before the bye ends the session.
  std::this_thread::sleep_for(std::chrono::duration<double>(2.0 / p.frameRate_hz));
  sender.bye();
  s.captured = frames;
  s.gyroReadings = gyroSent;
  s.datagrams = sender.stats().datagrams;
  return s;
}

struct PhaseResult {
  StreamSent sent;
  net::ReceiverStats stats;
  Consumed consumed;
  std::uint64_t floodSent = 0;
  double floodWall_s = 0;
  std::uint64_t bytesSent = 0, resent = 0, parity = 0, reports = 0;  // by the stream's sender
  std::optional<net::LinkModel::Counts> link;
  std::uint64_t linkBytesDelivered = 0;
};

// Waits (at most a few seconds) for the receiver to have the bye and every
// datagram it could still get: loopback delivers in order, so that is soon.
// A lossy link may have lost the bye: then 200 ms without a datagram will do.
void settle(const net::Receiver& receiver) {
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  std::uint64_t seen = receiver.stats().datagrams;
  auto lastChange = Clock::now();
  while (!receiver.stats().bye && Clock::now() < deadline &&
         Clock::now() - lastChange < std::chrono::milliseconds(200)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (const std::uint64_t now = receiver.stats().datagrams; now != seen) {
      seen = now;
      lastChange = Clock::now();
    }
  }
}

// `link` (may be null): the stream goes through an in-process LinkRelay.
PhaseResult runPhase(const NetBenchParams& p, const JpegLadder& jpegs, bool flooded,
                     const net::LinkSpec* link = nullptr) {
  net::HandoffQueue queue(p.queueFrames, net::HandoffQueue::Policy::NewestWins);
  net::ReceiverConfig config;
  config.bindAddress = "127.0.0.1";
  config.port = 0;
  config.answers.enabled = p.answers;
  net::Receiver receiver(config, queue);
  receiver.start();
  std::atomic<bool> stopped{false}, floodStop{false};
  PhaseResult r;
  const auto streamStart = Clock::now() + std::chrono::milliseconds(20);
  std::thread consumer([&] { r.consumed = consume(queue, stopped, streamStart); });
  std::thread flooder;
  const auto floodStart = Clock::now();
  if (flooded) {
    flooder = std::thread([&] { r.floodSent = flood(receiver.port(), p.floodRate_hz, floodStop); });
  }
  net::Sender sender("127.0.0.1", receiver.port(), {});
  net::RateControl::Params rate = p.rate;
  // One way, nothing reports on the link: "auto" parity is none.
  if (!p.answers && rate.fec == net::RateControl::Fec::Adaptive) rate.fec = net::RateControl::Fec::Off;
  sender.setRateControl(rate);
  // Through the link: the stream's datagrams via the relay to the receiver
  // from the relay's own socket, and the receiver's answers (to that socket)
  // back through the same link's model, seeded apart, to the sender.
  std::optional<net::Sender> onward;
  std::optional<net::LinkRelay> relay, back;
  if (link) {
    net::LinkSpec backSpec = *link;
    backSpec.seed = link->seed + 1;
    back.emplace(backSpec, [&](const Bytes& d) { sender.answer(d); });
    onward.emplace("127.0.0.1", receiver.port(), net::Key{});
    relay.emplace(*link, [&](const Bytes& d) { onward->raw(d); });
    if (p.answers) {
      onward->listenForAnswers([&](std::span<const std::uint8_t> d) {
        back->send(Bytes(d.begin(), d.end()));
      });
    }
    sender.setTap([&](Bytes d) { relay->send(std::move(d)); });
  } else if (p.answers) {
    sender.listenForAnswers();
  }
  r.sent = sendStream(sender, p, jpegs, streamStart);
  if (relay) relay->flush();
  r.bytesSent = sender.stats().bytes;
  r.resent = sender.stats().resent;
  r.parity = sender.stats().parity;
  r.reports = sender.stats().reports;
  floodStop = true;
  if (flooder.joinable()) flooder.join();
  r.floodWall_s = secondsBetween(floodStart, Clock::now());
  settle(receiver);
  if (relay) {
    r.link = relay->counts();
    r.linkBytesDelivered = relay->bytesDelivered();
  }
  receiver.stop();
  stopped = true;
  consumer.join();
  r.stats = receiver.stats();
  return r;
}

double ratio(double part, double whole) {
  return whole > 0 ? part / whole : 0.0;
}

std::string phaseJson(const PhaseResult& r, bool flooded) {
  const net::ReceiverStats& s = r.stats;
  const double wall = r.sent.wall_s;
  const std::uint64_t lost = s.framesDroppedTotal() + s.framesUnseen;
  // Sent to the receiver but never read: the socket buffer overflowed.
  const std::uint64_t sent = r.sent.datagrams + r.floodSent;
  std::ostringstream o;
  o.precision(4);
  o << "{\"frames_sent\": " << r.sent.frames << ", \"frames_complete\": " << s.framesComplete
    << ", \"frames_dropped\": " << lost << ", \"frames_queue_dropped\": " << s.framesQueueDropped
    << ", \"frames_consumed\": " << r.consumed.frames << ", \"frame_loss\": "
    << ratio(static_cast<double>(r.sent.frames -
                                 std::min<std::uint64_t>(s.framesComplete, r.sent.frames)),
             static_cast<double>(r.sent.frames))
    << ", \"gyro_sent\": " << r.sent.gyroReadings << ", \"gyro_received\": " << s.gyroReadings
    << ", \"gyro_consumed\": " << r.consumed.gyroReadings << ", \"gyro_loss\": "
    << ratio(static_cast<double>(r.sent.gyroReadings -
                                 std::min<std::uint64_t>(s.gyroReadings, r.sent.gyroReadings)),
             static_cast<double>(r.sent.gyroReadings))
    << ", \"stream_datagrams\": " << r.sent.datagrams << ", \"datagrams\": " << s.datagrams
    << ", \"lost_in_kernel\": " << sent - std::min(sent, s.datagrams)
    << ", \"datagrams_per_s\": " << ratio(static_cast<double>(s.datagrams), wall)
    << ", \"mb_per_s\": " << ratio(static_cast<double>(s.bytes) * 1e-6, wall)
    << ", \"receiver_cpu_share\": " << ratio(s.threadCpu_s, wall)
    << ", \"consumer_max_gap_ms\": " << r.consumed.maxGap_ms
    << ", \"rejected\": " << s.rejectedTotal() << ", \"other_session\": " << s.otherSession
    << ", \"socket_buffer_bytes\": " << s.socketBufferBytes << ", \"wall_s\": " << wall;
  if (flooded) {
    o << ", \"flood_sent\": " << r.floodSent
      << ", \"flood_per_s\": " << ratio(static_cast<double>(r.floodSent), r.floodWall_s)
      << ", \"stream_complete\": "
      << (s.framesComplete == r.sent.frames && s.gyroReadings == r.sent.gyroReadings ? "true"
                                                                                     : "false");
  }
  o << "}";
  return o.str();
}

// A phase through the lossy link: frames delivered, their latency (and what
// the link added to the clean run's), and the bytes it cost.
std::string linkPhaseJson(const PhaseResult& r, const PhaseResult& clean) {
  const net::ReceiverStats& s = r.stats;
  const double middle = median(r.consumed.latency_ms);
  const double cleanMiddle = median(clean.consumed.latency_ms);
  const double payload =
      r.sent.jpegBytes +
      static_cast<double>(r.sent.gyroReadings) * static_cast<double>(net::kGyroSampleBytes);
  std::ostringstream o;
  o.precision(4);
  o << "{\"frames_captured\": " << r.sent.captured << ", \"frames_skipped\": " << r.sent.skipped
    << ", \"frames_sent\": " << r.sent.frames << ", \"frames_complete\": " << s.framesComplete
    << ", \"delivered\": "
    << ratio(static_cast<double>(std::min<std::uint64_t>(s.framesComplete, r.sent.frames)),
             static_cast<double>(r.sent.frames))
    << ", \"frames_consumed\": " << r.consumed.frames
    << ", \"gyro_delivered\": "
    << ratio(static_cast<double>(std::min<std::uint64_t>(s.gyroReadings, r.sent.gyroReadings)),
             static_cast<double>(r.sent.gyroReadings))
    << ", \"latency_ms\": {\"median\": " << middle
    << ", \"p95\": " << percentile(r.consumed.latency_ms, 0.95) << "}"
    << ", \"added_latency_ms\": {\"median\": " << middle - cleanMiddle << ", \"p95\": "
    << percentile(r.consumed.latency_ms, 0.95) - percentile(clean.consumed.latency_ms, 0.95)
    << "}, \"frames_dropped\": {";
  for (std::size_t i = 0; i < s.framesDropped.size(); ++i) {
    o << (i ? ", " : "") << "\"" << net::frameDropName(static_cast<net::FrameDrop>(i))
      << "\": " << s.framesDropped[i];
  }
  o << "}, \"frames_unseen\": " << s.framesUnseen << ", \"datagrams_sent\": " << r.sent.datagrams;
  if (r.link) {
    o << ", \"datagrams_lost\": " << r.link->lost << ", \"loss_bursts\": " << r.link->bursts
      << ", \"datagrams_duplicated\": " << r.link->duplicated
      << ", \"bytes_on_air\": " << r.linkBytesDelivered;
  }
  o << ", \"nacks\": " << s.nacksSent << ", \"resent\": " << r.resent
    << ", \"parity_sent\": " << r.parity << ", \"fragments_rebuilt\": " << s.fragmentsRebuilt
    << ", \"reports\": " << r.reports << ", \"quality\": {\"lowest\": " << r.sent.lowestQuality
    << ", \"final\": " << r.sent.finalQuality << "}, \"rate_divisor_final\": "
    << r.sent.finalRateDivisor
    << ", \"bytes_sent\": " << r.bytesSent
    << ", \"overhead\": " << ratio(static_cast<double>(r.bytesSent), payload) - 1 << "}";
  return o.str();
}

double meanBytes(const std::vector<Bytes>& jpegs) {
  double sum = 0;
  for (const Bytes& j : jpegs) sum += static_cast<double>(j.size());
  return jpegs.empty() ? 0.0 : sum / static_cast<double>(jpegs.size());
}

// --sweep: the links the stream is measured on (the targets' settings).
constexpr const char* kSweep[] = {"none", "loss=1%", "loss=5%", "loss=2%,burst=5", "loss=20%"};

}  // namespace

int runNetBench(const std::vector<std::string>& args) {
  const Options o("microsnap bench net", args, {"seconds", "flood-rate", "quality", "link", "fec"},
                  {"sweep", "one-way", "no-adapt"});
  NetBenchParams p;
  p.seconds = o.real("seconds", p.seconds, 1.0, 3600.0);
  p.floodRate_hz = o.integer("flood-rate", p.floodRate_hz, 0, 10'000'000);
  p.jpegQuality = o.integer("quality", p.jpegQuality, 10, 100);
  p.answers = !o.flag("one-way");
  p.rate = fecOption(o, "microsnap bench net");
  p.rate.adaptRate = !o.flag("no-adapt");
  std::vector<net::LinkSpec> links;
  if (o.has("link")) {
    try {
      links.push_back(net::LinkSpec::parse(o.text("link", "")));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("microsnap bench net: --link: ") + e.what());
    }
  }
  if (o.flag("sweep")) {
    for (const char* spec : kSweep) links.push_back(net::LinkSpec::parse(spec));
  }
  JpegLadder jpegs;
  for (int step = 0; step <= net::RateControl::kQualitySteps; ++step) {
    jpegs.push_back(makeJpegs(8, net::RateControl::qualityAt(p.jpegQuality, step)));
  }
  const PhaseResult clean = runPhase(p, jpegs, false);
  std::ostringstream out;
  out.precision(4);
  out << "{\"transport\": \"udp loopback\", \"seconds\": " << p.seconds
      << ", \"frame_rate_hz\": " << p.frameRate_hz << ", \"gyro_rate_hz\": " << p.gyroRate_hz
      << ", \"jpeg\": \"640x480 q" << p.jpegQuality
      << "\", \"jpeg_bytes_mean\": " << meanBytes(jpegs[0])
      << ", \"jpeg_bytes_mean_lowest_quality\": " << meanBytes(jpegs.back())
      << ", \"fec\": \"" << fecText(p.rate) << "\", \"adapt\": " << (p.rate.adaptRate ? "true" : "false")
      << ", \"hardware_threads\": " << std::thread::hardware_concurrency()
      << ", \"answers\": " << (p.answers ? "true" : "false")
      << ", \"clean\": " << phaseJson(clean, false);
  if (p.floodRate_hz > 0) {
    const PhaseResult flooded = runPhase(p, jpegs, true);
    out << ", \"flood_rate_hz\": " << p.floodRate_hz
        << ", \"flooded\": " << phaseJson(flooded, true);
  }
  if (!links.empty()) {
    out << ", \"links\": [";
    for (std::size_t i = 0; i < links.size(); ++i) {
      const PhaseResult r = runPhase(p, jpegs, false, &links[i]);
      out << (i ? ", " : "") << "{\"spec\": \"" << links[i].toString()
          << "\", \"result\": " << linkPhaseJson(r, clean) << "}";
    }
    out << "]";
  }
  out << "}";
  std::cout << out.str() << std::endl;
  return 0;
}

}  // namespace microsnap::app
