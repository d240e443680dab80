#include "app/stream/item_source.h"

#include <cmath>


namespace microsnap::app {

RecordingItems::RecordingItems(Recording recording, double start_s, bool withoutGyro)
    : r_(std::move(recording)), withoutGyro_(withoutGyro) {
  if (r_.frames().empty()) throw RecordingError(r_.root() + ": no frame can be replayed");
  first_ns_ = r_.frames().front().t_ns;
  start_ns_ = first_ns_ + static_cast<std::int64_t>(std::llround(start_s * 1e9));
}

std::optional<net::StreamItem> RecordingItems::next() {
  if (!helloDone_) {
    helloDone_ = true;
    net::HelloItem hello{helloOf(r_), r_.root()};
    if (withoutGyro_) hello.hello.gyroRate_hz = 0;
    return hello;
  }
  const auto& frames = r_.frames();
  const auto& gyro = r_.gyro();
  while (i_ < frames.size()) {
    const FrameEntry& e = frames[i_];
    if (!gyroDone_) {
      gyroDone_ = true;
      if (withoutGyro_) g_ = gyro.size();
      net::GyroItem batch;
      for (; g_ < gyro.size() && gyro[g_].t_ns <= e.t_ns; ++g_) {
        const Eigen::Vector3d& w = gyro[g_].rate_rad_s;
        batch.readings.push_back({gyro[g_].t_ns, {w.x(), w.y(), w.z()}});
      }
      if (!batch.readings.empty()) return batch;
    }
    const std::size_t i = i_++;
    gyroDone_ = false;
    if (e.t_ns < start_ns_) continue;
    std::string error;
    auto bytes = r_.readFrame(i, &error);
    if (!bytes) {
      problems_.push_back(error + "; frame skipped");
      ++skipped_;
      continue;
    }
    return net::FrameItem{static_cast<std::uint32_t>(i), e.t_ns, std::move(*bytes), e.file};
  }
  if (endDone_) return std::nullopt;
  endDone_ = true;
  return net::EndItem{"end of recording"};
}

void RecordingItems::rewind() {
  helloDone_ = endDone_ = gyroDone_ = false;
  i_ = g_ = 0;
  skipped_ = 0;
  problems_.clear();
}

double RecordingItems::secondsOf(std::int64_t capture_ns) const {
  return 1e-9 * static_cast<double>(capture_ns - first_ns_);
}

std::vector<std::string> RecordingItems::status() const {
  return {std::to_string(r_.problems().size() + problems_.size()) + " problems in the recording, " +
              std::to_string(skipped_) + " frames unreadable",
          withoutGyro_ && r_.hasGyro()
              ? "gyro left out (--no-gyro): the orientation comes from vision"
          : r_.hasGyro() ? "gyro " + std::to_string(static_cast<int>(std::lround(r_.gyroRate_hz()))) +
                               " Hz, " + std::to_string(r_.gyro().size()) + " readings"
                         : "no gyro: the orientation comes from vision"};
}

}  // namespace microsnap::app
