#include "app/send/send.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <thread>

#include "app/pipeline/image_decode.h"
#include "app/recording/recording.h"
#include "app/send/capture_items.h"
#include "app/send/gyro_items.h"
#include "app/send/iio_gyro.h"
#include "app/simulation/script_items.h"
#include "app/stream/pacer.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;

// The source a config names: a script's virtual camera (its frames JPEG at
// --quality, else its own, else 90), a recording, a camera, a video, images.
std::unique_ptr<ItemSource> openSource(const SendConfig& c) {
  switch (c.source) {
    case SendConfig::Source::Script: {
      HeadlessScript script = loadScript(c.location);
      script.jpegQuality =
          c.quality > 0 ? c.quality : (script.jpegQuality > 0 ? script.jpegQuality : 90);
      return std::make_unique<ScriptItems>(std::move(script));
    }
    case SendConfig::Source::Camera: {
      auto camera = std::make_unique<CaptureItems>(c.location, true, c);
      const SendConfig::Gyro& g = c.gyro;
      std::unique_ptr<GyroFeed> gyro;
      if (g.input == SendConfig::Gyro::Input::Udp) {
        gyro = std::make_unique<UdpGyroFeed>(GyroUdpConfig{g.bind, g.port, g.format}, g.rate_hz,
                                             g.axes);
      } else if (g.input == SendConfig::Gyro::Input::Iio) {
        gyro = std::make_unique<IioGyroFeed>(IioGyro(g.device), g.rate_hz, g.axes);
      } else {
        return camera;
      }
      return std::make_unique<GyroMergedItems>(std::move(camera), std::move(gyro), g.rate_hz);
    }
    case SendConfig::Source::Video:
      return std::make_unique<CaptureItems>(c.location, false, c);
    case SendConfig::Source::Images:
      return std::make_unique<ImageFolderItems>(c.location, c);
    case SendConfig::Source::Recording: {
      Recording r = Recording::open(c.location);
      if (r.frames().empty()) {
        throw std::runtime_error("recording '" + c.location + "' has no readable frame rows");
      }
      return std::make_unique<RecordingItems>(std::move(r));
    }
  }
  throw std::logic_error("unknown source");
}

// The source's hello for the stream size: intrinsics scaled with the image.
net::Hello streamHello(const net::Hello& source, const cv::Size& out, const SendConfig& c) {
  if (source.k3 != 0) {
    throw std::runtime_error(
        "the source's camera has a k3 radial term (a TUM RGB-D camera), which the protocol's "
        "hello cannot carry: replay it with `microsnap replay` instead");
  }
  net::Hello h = source;
  h.width = static_cast<std::uint16_t>(out.width);
  h.height = static_cast<std::uint16_t>(out.height);
  const double sx = static_cast<double>(out.width) / source.width;
  const double sy = static_cast<double>(out.height) / source.height;
  h.fx = source.fx * sx;
  h.fy = source.fy * sy;
  // Pixel centres at integers: x' = (x + 0.5) sx - 0.5.
  h.cx = (source.cx + 0.5) * sx - 0.5;
  h.cy = (source.cy + 0.5) * sy - 0.5;
  // Radial-tangential distortion is in normalised coordinates: unchanged by the resize.
  if (c.source == SendConfig::Source::Recording && c.fps > 0) h.frameRate_hz = c.fps;
  h.name = c.name.substr(0, net::kMaxNameBytes);
  return h;
}

// The frame as the stream carries it: a gray JPEG of the stream size, passed
// on unchanged when it is one already (our own recordings', the sender's
// own sources'); false when it is no image.
bool toStream(std::vector<std::uint8_t>& bytes, const cv::Size& out, int quality, bool reencode) {
  const ImageHeader h = readImageHeader(bytes);
  if (!reencode && h.format == ImageFormat::Jpeg && h.gray && h.width == out.width &&
      h.height == out.height) {
    return true;
  }
  const cv::Mat image = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  if (image.empty()) return false;
  bytes = streamJpeg(image, out, quality);
  return true;
}

}  // namespace

cv::Size streamSize(const cv::Size& source, const SendConfig& config) {
  if (config.width > 0 && config.height > 0) return {config.width, config.height};
  const double scale = std::min({1.0, static_cast<double>(SendConfig::kFitWidth) / source.width,
                                 static_cast<double>(SendConfig::kFitHeight) / source.height});
  return {std::max(16, static_cast<int>(std::lround(source.width * scale))),
          std::max(16, static_cast<int>(std::lround(source.height * scale)))};
}

SendReport runSend(const SendConfig& config, net::Sender* sender,
                   const std::function<void(const SendReport&)>& progress) {
  std::unique_ptr<ItemSource> source = openSource(config);
  std::unique_ptr<net::Sender> own;
  if (!sender) {
    own = std::make_unique<net::Sender>(config.host, config.port, config.key);
    sender = own.get();
    net::RateControl::Params rate = config.rate;
    // One way, nothing reports on the link: "auto" parity is none.
    if (!config.answers && rate.fec == net::RateControl::Fec::Adaptive) rate.fec = net::RateControl::Fec::Off;
    own->setRateControl(rate);
    if (config.answers) own->listenForAnswers();
  }
  const int quality = config.quality > 0 ? config.quality : 90;
  SendReport report;
  const auto wallStart = Clock::now();
  auto lastHello = wallStart;
  // A paced source's clock starts anywhere: it is moved onto ours at its
  // first frame.  A live camera is stamped with our clock already.
  Pacer pacer(source->live() ? 0.0 : config.speed);
  std::optional<std::int64_t> shift_ns;
  std::optional<net::Hello> hello;  // the stream's, once its size is known
  cv::Size out;
  double interval_s = 0;
  std::vector<net::GyroReading> gyro;  // readings up to the next frame, sent with it
  int framesSeen = 0;
  auto sendGyro = [&] {
    if (gyro.empty() || !shift_ns) return;
    for (net::GyroReading& r : gyro) r.t_ns += *shift_ns;
    sender->gyro(gyro);
    report.gyro += static_cast<std::int64_t>(gyro.size());
    gyro.clear();
  };
  while (config.maxFrames <= 0 || report.frames < config.maxFrames) {
    std::optional<net::StreamItem> item = source->next();
    if (!item || std::holds_alternative<net::EndItem>(*item)) break;
    if (auto* h = std::get_if<net::HelloItem>(&*item)) {
      const net::Hello& native = h->hello;
      const cv::Size size(native.width, native.height);
      out = config.source == SendConfig::Source::Script ? size : streamSize(size, config);
      hello = streamHello(native, out, config);
      report.hasGyro = hello->gyroRate_hz > 0;
      interval_s = hello->frameRate_hz > 0
                       ? 1.0 / (hello->frameRate_hz * (source->live() ? 1.0 : config.speed))
                       : 0.0;
      const double aspectIn = static_cast<double>(size.width) / size.height;
      const double aspectOut = static_cast<double>(out.width) / out.height;
      if (std::abs(aspectOut / aspectIn - 1.0) > 0.01) {
        report.problems.push_back("--size " + std::to_string(out.width) + "x" +
                                  std::to_string(out.height) + " stretches the source's " +
                                  std::to_string(size.width) + "x" + std::to_string(size.height) +
                                  " (fx and fy are scaled apart to match)");
      }
      continue;
    }
    if (auto* g = std::get_if<net::GyroItem>(&*item)) {
      gyro.insert(gyro.end(), g->readings.begin(), g->readings.end());
      continue;
    }
    auto& f = std::get<net::FrameItem>(*item);
    if (!hello) continue;  // every source says hello first
    // What the receiver's reports call for: every n-th frame, at a lower quality.
    report.rate = sender->rate();
    if (framesSeen++ % report.rate.rateDivisor != 0) {
      ++report.rateSkipped;
      continue;
    }
    const int adapted = net::RateControl::qualityAt(quality, report.rate.qualityStep);
    if (!toStream(f.bytes, out, adapted, adapted != quality)) {
      report.problems.push_back(f.source + ": not a decodable image; skipped");
      ++report.skipped;
      continue;
    }
    if (!shift_ns) {
      shift_ns = source->live() ? 0 : net::Sender::now_ns() - f.capture_ns;
      hello->origin_ns += *shift_ns;
      sender->hello(*hello);
      // Keyed: the receiver answers the hello with its nonce, and a receiver
      // that requires it refuses frames not bound to it; wait for the answer
      // (the hello again every 50 ms, 300 ms at most; else stream unbound).
      for (int i = 0; config.answers && !config.key.empty() && i < 6 &&
                      !sender->waitBound(std::chrono::milliseconds(50));
           ++i) {
        sender->hello(*hello);
      }
    }
    pacer.waitFor(source->secondsOf(f.capture_ns));
    // Once a heartbeat, and with every frame until the receiver has answered
    // (one way, it cannot: with each of the first kOneWayHellos frames): a
    // lost hello would lose every frame up to the next.
    constexpr int kOneWayHellos = 10;
    if (Clock::now() - lastHello >= std::chrono::duration<double>(config.heartbeat_s) ||
        (config.answers ? !sender->heard() : report.frames < kOneWayHellos)) {
      sender->hello(*hello);
      lastHello = Clock::now();
    }
    sendGyro();
    // Fragments leave spread over a quarter of the frame interval, not in one
    // burst: gentler on socket buffers and access points, 10 ms of latency at 24 fps.
    sender->frame(f.bytes, f.capture_ns + *shift_ns,
                  std::chrono::nanoseconds(static_cast<std::int64_t>(0.25e9 * interval_s)));
    ++report.frames;
    report.quality = adapted;
    report.net = sender->stats();
    report.seconds = std::chrono::duration<double>(Clock::now() - wallStart).count();
    if (progress) progress(report);
  }
  sendGyro();
  if (!shift_ns) report.problems.push_back("the source gave no frames");
  report.skipped += source->skipped();
  if (config.gyro.input != SendConfig::Gyro::Input::None) report.gyroInput = source->status();
  report.problems.insert(report.problems.end(), source->problems().begin(),
                         source->problems().end());
  // The last frames' Nacks come within the receiver's retry rounds (about 25 ms):
  // the bye (which ends the receiver's session) waits for them.
  if (config.answers) std::this_thread::sleep_for(std::chrono::milliseconds(40));
  sender->bye();
  report.net = sender->stats();
  report.rate = sender->rate();
  report.seconds = std::chrono::duration<double>(Clock::now() - wallStart).count();
  return report;
}

}  // namespace microsnap::app
