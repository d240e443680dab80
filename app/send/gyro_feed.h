// A gyroscope beside the camera, read on a thread of its own: readings
// stamped with the steady clock the camera's frames are stamped with
// (net::Sender::now_ns) as they arrive, turned into the camera frame, and
// held until the frame stream takes those up to a frame's time.  Two feeds: a
// phone's sensor app over UDP (here) and a Linux IIO device (iio_gyro.h).
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "app/send/gyro_lines.h"
#include "net/protocol.h"

namespace microsnap::app {

// Times for the readings of one arrival (a datagram, a poll): the last at
// the arrival, those before it spread over the time since the previous
// arrival (at most one nominal period apart).  A reading less than kMinGap_ns
// after the last one kept is dropped and counted: a flood, faster than 2 kHz.
class GyroStamper {
 public:
  explicit GyroStamper(double rate_hz) : period_ns_(1e9 / rate_hz) {}
  std::vector<net::GyroReading> stamp(std::int64_t arrival_ns,
                                      const std::vector<std::array<double, 3>>& rates_rad_s);
  [[nodiscard]] std::int64_t flooded() const { return flooded_; }
  static constexpr std::int64_t kMinGap_ns = 500'000;

 private:
  double period_ns_;
  std::optional<std::int64_t> lastArrival_ns_, lastKept_ns_;
  std::int64_t flooded_ = 0;
};

struct GyroFeedCounts {
  std::int64_t readings = 0;   // stamped and held for the stream
  std::int64_t refused = 0;    // lines (UDP) or reads (IIO) that gave no reading
  std::int64_t flooded = 0;    // dropped: faster than 2 kHz
  std::int64_t unclaimed = 0;  // dropped: held kMaxHeld readings with no frame to take them
  std::string lastWhy;         // the last refusal's reason
};

class GyroFeed {
 public:
  virtual ~GyroFeed() = default;
  GyroFeed(const GyroFeed&) = delete;
  GyroFeed& operator=(const GyroFeed&) = delete;

  // The readings stamped at or before upTo_ns, in time order; no longer held.
  std::vector<net::GyroReading> take(std::int64_t upTo_ns);
  [[nodiscard]] GyroFeedCounts counts() const;
  // For the sender's summary: "gyro over UDP: 812 readings, 2 lines refused (last: ...)".
  [[nodiscard]] std::string summary() const;
  static constexpr std::size_t kMaxHeld = 20000;  // 10 s at 2 kHz

 protected:
  // `what` begins the summary ("gyro over UDP"); `refusedUnit` counts refusals ("lines").
  GyroFeed(std::string what, std::string refusedUnit, double rate_hz, const AxisMap& axes);
  // One arrival (from the reading thread): its readings in the device's axes,
  // and the refusals that came with it.
  void arrived(std::int64_t arrival_ns, const std::vector<std::array<double, 3>>& device_rad_s,
               int refused = 0, const std::string& why = {});

 private:
  const std::string what_, refusedUnit_;
  const AxisMap axes_;
  mutable std::mutex mutex_;
  GyroStamper stamper_;
  std::deque<net::GyroReading> held_;
  GyroFeedCounts counts_;
};

struct GyroUdpConfig {
  std::string bind;        // an IP address; empty: every address (IPv6 and IPv4)
  std::uint16_t port = 0;  // 0: any free port (tests)
  GyroLineFormat format;
};

// A phone's sensor app streaming text lines to a UDP port (gyro_lines.h).
class UdpGyroFeed : public GyroFeed {
 public:
  // Binds and starts reading.  Throws std::runtime_error naming the address
  // when it is none or cannot be bound.
  UdpGyroFeed(const GyroUdpConfig& c, double rate_hz, const AxisMap& axes);
  ~UdpGyroFeed() override;
  [[nodiscard]] std::uint16_t port() const;  // the bound one

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace microsnap::app
