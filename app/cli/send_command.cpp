// microsnap-send's command line.
#include <unistd.h>

#include <cmath>
#include <iostream>

#include "app/cli/cli.h"
#include "app/cli/link_options.h"
#include "app/send/send.h"
#include "net/address.h"
#include "net/limits.h"

namespace microsnap::app {

namespace {

constexpr const char* kSendUsage = R"(usage: microsnap-send SOURCE [OPTIONS]

Streams frames (and gyro readings, when the source has them) to `microsnap live`
over UDP, with the protocol of docs/PROTOCOL.md.

Sources (exactly one):
  --script FILE         the virtual camera over a panorama, moved by a headless script
                        (docs/HEADLESS.md): exact ground truth, simulated gyro
  --camera INDEX|URL    a camera through OpenCV's VideoCapture (no gyro)
  --video FILE          a video file (no gyro)
  --images DIR          the image files of a folder, in name order (no gyro)
  --recording DIR       an EuRoC/ASL recording: its frames and gyro at their timestamps

Options:
  --to HOST:PORT        where microsnap live listens (127.0.0.1:5600; IPv6 in brackets,
                        [::1]:5600)
  --key-file FILE       sign every datagram with HMAC-SHA-256 and this pre-shared key
  --quality Q           JPEG quality 1..100 (90; --script: the script's own)
  --fps F               frame rate (default: the source's own; images 24)
  --speed X             X times real time, 0.1..100 (1; a camera runs at its own pace)
  --size WxH            stream size (default: the source's, scaled down to fit 640x480
                        with its aspect kept; a script keeps its own camera)
  --hfov DEG            horizontal field of view of a camera, video or image folder (60)
  --name NAME           the sender's name in its hello (microsnap-send)
  --max-frames N        stop after N frames
  --one-way             do not read the receiver's answers (by default the fragments
                        its Nacks name are sent again, each at most three times, and
                        its reports set the parity, the JPEG quality and frame rate)
  --fec auto|off|N%     Reed-Solomon parity per block of each frame's fragments:
                        auto follows the receiver's reports (none on a clean link, up
                        to 60% at heavy loss); N% is fixed (for --one-way links)
  --no-adapt            keep --quality and the frame rate whatever the reports say
                        (by default loss above 10% or queueing above 100 ms lowers
                        the quality 15 points a second, 4 steps, then the frame rate)
  --quiet               no progress line
)";

SendConfig configFrom(const Options& o) {
  SendConfig c;
  int sources = 0;
  const std::pair<const char*, SendConfig::Source> kinds[] = {
      {"script", SendConfig::Source::Script},
      {"camera", SendConfig::Source::Camera},
      {"video", SendConfig::Source::Video},
      {"images", SendConfig::Source::Images},
      {"recording", SendConfig::Source::Recording}};
  for (const auto& [name, kind] : kinds) {
    if (o.has(name)) {
      ++sources;
      c.source = kind;
      c.location = o.text(name, "");
    }
  }
  if (sources != 1) {
    throw UsageError(
        "microsnap-send: give exactly one source: --script, --camera, --video, --images or "
        "--recording");
  }
  const std::string to = o.text("to", "127.0.0.1:5600");
  try {
    const net::HostPort target = net::parseHostPort(to);
    c.host = target.host;
    c.port = target.port;
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("microsnap-send: --to: ") + e.what());
  }
  if (o.has("key-file")) c.key = net::loadKeyFile(o.text("key-file", ""));
  c.quality = o.integer("quality", 0, 1, 100);
  c.fps = o.real("fps", 0, 0.1, 1000);
  c.speed = o.real("speed", 1.0, 0.1, 100);
  if (o.has("size")) {
    const std::string size = o.text("size", "");
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(size.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 16 ||
        h < 16 || w > net::kMaxImageSide_px || h > net::kMaxImageSide_px) {
      throw UsageError("microsnap-send: --size expects WxH (16.." +
                       std::to_string(net::kMaxImageSide_px) + "), got '" + size + "'");
    }
    c.width = w;
    c.height = h;
  }
  c.hfov_deg = o.real("hfov", 60, 1, 179);
  c.name = o.text("name", c.name);
  if (c.name.size() > net::kMaxNameBytes) {
    throw UsageError("microsnap-send: --name is longer than 64 bytes");
  }
  c.maxFrames = o.integer("max-frames", 0, 1, 100000000);
  return c;
}

}  // namespace

int runSendCommand(const std::vector<std::string>& args) {
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h" || args[0] == "help")) {
    std::cout << kSendUsage;
    return 0;
  }
  SendConfig config;
  bool quiet = false;
  try {
    const Options o("microsnap-send", args,
                    {"script", "camera", "video", "images", "recording", "to", "key-file",
                     "quality", "fps", "speed", "size", "hfov", "name", "max-frames", "fec"},
                    {"quiet", "one-way", "no-adapt"});
    config = configFrom(o);
    config.answers = !o.flag("one-way");
    config.rate = fecOption(o, "microsnap-send");
    config.rate.adaptRate = !o.flag("no-adapt");
    quiet = o.flag("quiet");
  } catch (const UsageError& e) {
    std::cerr << "error: " << e.what() << "\n\n" << kSendUsage;
    return 2;
  } catch (const std::exception& e) {  // an unreadable key file
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  const bool tty = isatty(STDERR_FILENO) != 0;
  try {
    const SendReport r = runSend(config, nullptr, [&](const SendReport& p) {
      if (!quiet && tty) {
        std::cerr << "\rsent " << p.frames << " frames, " << p.gyro << " gyro readings, "
                  << p.net.datagrams << " datagrams in " << static_cast<int>(p.seconds) << " s";
        if (p.rate.reports > 0) {
          std::cerr << "; link " << static_cast<int>(std::lround(100 * p.rate.loss)) << "% lost, "
                    << static_cast<int>(std::lround(p.rate.delay_ms)) << " ms queued: quality "
                    << p.quality << ", 1 frame in " << p.rate.rateDivisor << ", parity "
                    << static_cast<int>(std::lround(100 * p.rate.parity)) << "%";
        }
        std::cerr << "   " << std::flush;
      }
    });
    if (!quiet && tty) std::cerr << "\n";
    for (const std::string& p : r.problems) std::cerr << "warning: " << p << "\n";
    if (!quiet) {
      std::cerr << "sent " << r.frames << " frames (" << r.skipped << " skipped), " << r.gyro
                << " gyro readings" << (r.hasGyro ? "" : " (the source has no gyroscope)") << ", "
                << r.net.datagrams << " datagrams, " << r.net.bytes << " bytes in " << r.seconds
                << " s to " << config.host << ":" << config.port;
      if (config.answers) {
        std::cerr << "; " << r.net.nacks << " Nacks answered, " << r.net.resent
                  << " fragments sent again, " << r.net.parity << " parity shards; "
                  << r.net.reports << " reports, " << r.rateSkipped
                  << " frames left out by the rate control, last quality " << r.quality;
      }
      std::cerr << "\n";
    }
    return r.frames > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace microsnap::app
