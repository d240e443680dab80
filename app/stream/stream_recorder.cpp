#include "app/stream/stream_recorder.h"

#include "app/stream/stream_processor.h"

namespace microsnap::app {

CameraInfo cameraInfoOf(const net::Hello& h) {
  CameraInfo c;
  copyIntrinsics(h, c);
  c.radtan = h.radtan;
  c.distortion = h.distortion;
  c.rate_hz = h.frameRate_hz;
  c.origin_ns = h.origin_ns;
  c.start = h.start;
  return c;
}

namespace {

CameraInfo from(const net::Hello& h, std::int64_t origin_ns, const Eigen::Quaterniond& start) {
  CameraInfo c = cameraInfoOf(h);
  const Eigen::Quaterniond q = start.normalized();
  c.origin_ns = origin_ns;
  c.start = {q.w(), q.x(), q.y(), q.z()};
  return c;
}

}  // namespace

StreamRecorder::StreamRecorder(const std::string& dir, const CameraInfo& camera,
                               double gyroRate_hz, std::int64_t gyroFrom_ns)
    : dir_(dir),
      writer_(dir, camera, gyroRate_hz),
      hasGyro_(gyroRate_hz > 0),
      gyroFrom_ns_(gyroFrom_ns) {}

StreamRecorder::StreamRecorder(const std::string& dir, const net::Hello& hello)
    : StreamRecorder(dir, cameraInfoOf(hello), hello.gyroRate_hz,
                     std::numeric_limits<std::int64_t>::min()) {}

StreamRecorder::StreamRecorder(const std::string& dir, const net::Hello& hello,
                               std::int64_t origin_ns, const Eigen::Quaterniond& start)
    : StreamRecorder(dir, from(hello, origin_ns, start), hello.gyroRate_hz, origin_ns) {}

void StreamRecorder::take(const net::StreamItem& item) {
  if (const auto* f = std::get_if<net::FrameItem>(&item)) {
    static constexpr std::uint8_t kPng[] = {0x89, 'P', 'N', 'G'};
    const bool png = f->bytes.size() >= 4 && std::equal(kPng, kPng + 4, f->bytes.begin());
    writer_.addFrame(f->capture_ns, f->bytes, png ? "png" : "jpg");
  } else if (const auto* g = std::get_if<net::GyroItem>(&item)) {
    if (!hasGyro_) return;
    for (const net::GyroReading& r : g->readings) {
      if (r.t_ns < gyroFrom_ns_) continue;
      writer_.addGyro(r.t_ns, Eigen::Vector3d(r.rate_rad_s[0], r.rate_rad_s[1], r.rate_rad_s[2]));
    }
  }
}

void SessionRecorder::take(const net::StreamItem& item) {
  if (const auto* h = std::get_if<net::HelloItem>(&item)) {
    const SessionRule::Hello verdict = rule_.onHello(*h, frames() > 0).verdict;
    if (verdict == SessionRule::Hello::Restart) early_.clear();  // the old camera's gyro
    return;
  }
  if (std::holds_alternative<net::EndItem>(item) || rule_.item() != SessionRule::Item::Take) {
    return;
  }
  if (!writer_) {
    if (!std::holds_alternative<net::FrameItem>(item)) {
      early_.push_back(item);
      if (early_.size() > kEarlyGyro) early_.pop_front();
      return;
    }
    writer_ = std::make_unique<StreamRecorder>(dir_, *rule_.hello());
    for (const net::StreamItem& g : early_) writer_->take(g);
    early_.clear();
  }
  writer_->take(item);
}

}  // namespace microsnap::app
