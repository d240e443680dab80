// Records a stream's items (hello, gyro, frames) in the EuRoC/ASL layout of
// RecordingWriter.  `microsnap live --record` records a whole stream; the
// window's Record button records from the moment it is pressed, with the
// recording's world frame fixed at the orientation the processing had then,
// so its replay continues the map's frame rather than starting a new one.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <string>

#include "app/recording/recording.h"
#include "app/stream/session_rule.h"
#include "net/stream.h"

namespace microsnap::app {

// sensor.yaml's content for a stream's hello (its own origin and start).
CameraInfo cameraInfoOf(const net::Hello& h);

class StreamRecorder {
 public:
  // The whole stream: its hello's camera, origin and start.
  StreamRecorder(const std::string& dir, const net::Hello& hello);
  // From a moment: gyro readings at or after origin_ns only, `start`
  // (camera-to-world) holding at origin_ns.  Both throw RecordingError naming
  // the folder.
  StreamRecorder(const std::string& dir, const net::Hello& hello, std::int64_t origin_ns,
                 const Eigen::Quaterniond& start);

  // Frames (stored as sent: .png when PNG, else .jpg) and gyro readings; a
  // hello or an end is ignored.  Throws RecordingError when writing fails and
  // std::invalid_argument for a time that does not increase.
  void take(const net::StreamItem& item);
  // Where the camera truly looked at t_ns (a virtual camera's truth), as the
  // recording's ground truth (RecordingWriter::addTruth).
  void addTruth(std::int64_t t_ns, const Eigen::Quaterniond& cameraToWorld) {
    writer_.addTruth(t_ns, cameraToWorld);
  }
  void close() { writer_.close(); }

  [[nodiscard]] const std::string& dir() const { return dir_; }
  [[nodiscard]] int frames() const { return writer_.framesWritten(); }
  [[nodiscard]] std::int64_t gyro() const { return writer_.gyroWritten(); }

 private:
  StreamRecorder(const std::string& dir, const CameraInfo& camera, double gyroRate_hz,
                 std::int64_t gyroFrom_ns);

  std::string dir_;
  RecordingWriter writer_;
  bool hasGyro_;
  std::int64_t gyroFrom_ns_;
};

// A whole stream into a recording, by the processing's SessionRule: the
// recording's camera is the hello in force at its first frame (a hello with
// no frame after it, as a forged one, leaves no trace), a later session with
// another camera is not recorded into it, and gyro before the first frame
// waits for it (the newest kEarlyGyro items).  `microsnap live --record`.
class SessionRecorder {
 public:
  // Nothing is written before the first frame.
  explicit SessionRecorder(std::string dir) : dir_(std::move(dir)) {}

  // Throws RecordingError when writing fails (then nothing more is written).
  void take(const net::StreamItem& item);
  void close() {
    if (writer_) writer_->close();
  }

  [[nodiscard]] const std::string& dir() const { return dir_; }
  [[nodiscard]] int frames() const { return writer_ ? writer_->frames() : 0; }
  [[nodiscard]] std::int64_t gyro() const { return writer_ ? writer_->gyro() : 0; }
  static constexpr std::size_t kEarlyGyro = 4096;

 private:
  std::string dir_;
  SessionRule rule_;
  std::deque<net::StreamItem> early_;
  std::unique_ptr<StreamRecorder> writer_;
};

}  // namespace microsnap::app
