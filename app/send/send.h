// microsnap-send: the handheld side.  A source yields frames (and gyro
// readings when it has a gyroscope); the sender resizes them to the stream
// size, converts to gray, JPEG-encodes and streams them with the protocol of
// docs/PROTOCOL.md, paced by their timestamps.
#pragma once

#include <cstdint>
#include <functional>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "app/send/gyro_lines.h"
#include "net/protocol.h"
#include "net/sender.h"

namespace microsnap::app {

struct SendConfig {
  enum class Source { Script, Camera, Video, Images, Recording };
  Source source = Source::Script;
  std::string location;  // script file, camera index or URL, video file, folder, recording
  std::string host = "127.0.0.1";
  std::uint16_t port = 5600;
  net::Key key;
  int quality = 0;     // JPEG quality 1..100; 0: the source's default (script: its own, else 90)
  double fps = 0;      // 0: the source's own rate (images: 24)
  double speed = 1.0;  // 1: real time; 2: twice as fast (not for a camera)
  // Stream size.  0x0: the source's own size, scaled down (never up) to fit
  // within kFitWidth x kFitHeight with its aspect kept; a script keeps its own camera.
  int width = 0, height = 0;
  static constexpr int kFitWidth = 640, kFitHeight = 480;
  double hfov_deg = 60;  // for sources without intrinsics
  std::string name = "microsnap-send";
  int maxFrames = 0;  // 0: all
  double heartbeat_s = 1.0;
  // Read the receiver's answers and send again what its Nacks name; false:
  // the one-way stream of a sender that cannot receive.
  bool answers = true;
  // Parity with each frame (adaptive by default) and, from the receiver's
  // reports, the JPEG quality and frame rate lowered while the link loses or
  // queues (net/rate_control.h).
  net::RateControl::Params rate;
  // A gyroscope beside a camera (Source::Camera only): a phone's sensor app
  // streaming lines over UDP, or a Linux IIO device (docs/PHONE_GYRO.md).
  struct Gyro {
    enum class Input { None, Udp, Iio };
    Input input = Input::None;
    std::string bind;        // UDP: the address listened on; empty: every address
    std::uint16_t port = 0;  // UDP
    GyroLineFormat format;   // UDP
    std::string device;      // IIO: a device's folder, or "auto"
    double rate_hz = 100;    // nominal: the hello's gyro rate, and IIO's poll rate
    AxisMap axes;            // the device's axes onto the camera's
  };
  Gyro gyro;
};

struct SendReport {
  int frames = 0;         // sent
  int skipped = 0;        // unreadable images, script-dropped frames
  int rateSkipped = 0;    // left out while the rate control lowered the frame rate
  int quality = 0;        // the JPEG quality of the last frame sent
  net::RateState rate;    // where the rate control stands
  std::int64_t gyro = 0;  // readings sent
  bool hasGyro = false;
  net::SenderStats net;
  double seconds = 0;
  std::vector<std::string> problems;  // what was skipped and why
  std::vector<std::string> gyroInput;  // a camera's gyroscope: what it gave and refused
};

// The stream size for a source of `source` pixels: `config`'s when set, else
// the source's own scaled to fit kFitWidth x kFitHeight, aspect kept.
cv::Size streamSize(const cv::Size& source, const SendConfig& config);

// Streams the source to config.host:port.  Throws std::runtime_error naming
// the source when it cannot be opened at all.  `sender` (tests) replaces the
// UDP sender built from the config; `progress` is called after every frame.
SendReport runSend(const SendConfig& config, net::Sender* sender = nullptr,
                   const std::function<void(const SendReport&)>& progress = {});

// The microsnap-send command line; returns the exit code.
int runSendCommand(const std::vector<std::string>& args);

}  // namespace microsnap::app
