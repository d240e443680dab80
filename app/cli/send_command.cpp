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
  --camera INDEX|URL    a camera through OpenCV's VideoCapture: an index, or a URL such
                        as a phone camera app's MJPEG (http://phone:8080/video) or RTSP
                        stream; no gyro unless --gyro-udp or --gyro-iio gives one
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

A gyroscope beside --camera (docs/PHONE_GYRO.md): its readings are stamped as they
arrive, on the clock the frames are stamped with, and the receiver estimates the
latency between the two (`clock_offset` in its summary):
  --gyro-udp PORT       read a phone sensor app's text lines on this UDP port
  --gyro-format F       what the app sends (needed with --gyro-udp): sensorstream
                        (Sensorstream IMU+GPS), hyperimu (HyperIMU) or csv (per line
                        gx,gy,gz or t_s,gx,gy,gz; '#' starts a comment line)
  --gyro-columns N|auto hyperimu: the 0-based field of the gyro's x value, y and z
                        following it (auto: a line of 3 values, or a timestamp and 3)
  --gyro-units rad|deg  the app's rates in rad/s (the default) or deg/s
  --gyro-bind ADDR      listen on this address only (default: every address)
  --gyro-iio DEVICE     poll a Linux IIO gyroscope: /sys/bus/iio/devices/iio:deviceN,
                        or auto (the first device with in_anglvel_x_raw)
  --gyro-rate HZ        the gyro's nominal rate, 1..2000 (100); IIO: the poll rate
  --gyro-axes X,Y,Z     the camera's x (right), y (down) and z (forward) as signed
                        device axes (x,-y,-z: a phone's rear camera, the phone upright;
                        Android's axes are x right, y up, z out of the screen)
)";

// The gyroscope beside a camera, each option only where it means something.
SendConfig::Gyro gyroFrom(const Options& o, SendConfig::Source source) {
  SendConfig::Gyro g;
  const bool udp = o.has("gyro-udp"), iio = o.has("gyro-iio");
  if (udp && iio) throw UsageError("microsnap-send: give one gyroscope, --gyro-udp or --gyro-iio");
  for (const char* name : {"gyro-format", "gyro-columns", "gyro-units", "gyro-bind"}) {
    if (!udp && o.has(name)) {
      throw UsageError(std::string("microsnap-send: --") + name + " goes with --gyro-udp");
    }
  }
  for (const char* name : {"gyro-rate", "gyro-axes"}) {
    if (!udp && !iio && o.has(name)) {
      throw UsageError(std::string("microsnap-send: --") + name +
                       " goes with --gyro-udp or --gyro-iio");
    }
  }
  if (!udp && !iio) return g;
  if (source != SendConfig::Source::Camera) {
    throw UsageError(
        "microsnap-send: --gyro-udp and --gyro-iio go with --camera (a script and a recording "
        "bring their own gyro; a video or an image folder has no clock to match readings to)");
  }
  g.rate_hz = o.real("gyro-rate", 100, 1, 2000);
  if (o.has("gyro-axes")) {
    try {
      g.axes = parseAxisMap(o.text("gyro-axes", ""));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("microsnap-send: --gyro-axes ") + e.what());
    }
  }
  if (iio) {
    g.input = SendConfig::Gyro::Input::Iio;
    g.device = o.text("gyro-iio", "");
    if (g.device.empty()) throw UsageError("microsnap-send: --gyro-iio expects a device or auto");
    return g;
  }
  g.input = SendConfig::Gyro::Input::Udp;
  g.port = static_cast<std::uint16_t>(o.integer("gyro-udp", 0, 1, 65535));
  const std::string format = o.text("gyro-format", "");
  const std::optional<GyroFormat> f = gyroFormatNamed(format);
  if (!f) {
    throw UsageError(
        "microsnap-send: --gyro-udp needs --gyro-format sensorstream, hyperimu or "
        "csv" +
        (format.empty() ? std::string() : ", got '" + format + "'"));
  }
  g.format.format = *f;
  if (o.has("gyro-columns")) {
    if (*f != GyroFormat::Hyperimu) {
      throw UsageError("microsnap-send: --gyro-columns goes with --gyro-format hyperimu");
    }
    if (o.text("gyro-columns", "") != "auto")
      g.format.column = o.integer("gyro-columns", -1, 0, 511);
  }
  const std::string units = o.text("gyro-units", "rad");
  if (units != "rad" && units != "deg") {
    throw UsageError("microsnap-send: --gyro-units expects rad or deg, got '" + units + "'");
  }
  g.format.degrees = units == "deg";
  g.bind = o.text("gyro-bind", "");
  if (o.has("gyro-bind") && !net::parseIpAddress(g.bind)) {
    throw UsageError("microsnap-send: --gyro-bind expects an IP address, got '" + g.bind + "'");
  }
  return g;
}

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
  c.gyro = gyroFrom(o, c.source);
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
    const Options o(
        "microsnap-send", args,
        {"script",     "camera",     "video",    "images",    "recording",   "to",
         "key-file",   "quality",    "fps",      "speed",     "size",        "hfov",
         "name",       "max-frames", "fec",      "gyro-udp",  "gyro-format", "gyro-columns",
         "gyro-units", "gyro-bind",  "gyro-iio", "gyro-rate", "gyro-axes"},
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
      for (const std::string& line : r.gyroInput) std::cerr << line << "\n";
    }
    return r.frames > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace microsnap::app
