// A Linux IIO gyroscope read through sysfs: in_anglvel_{x,y,z}_raw, scaled by
// in_anglvel_scale (or a per-axis in_anglvel_x_scale) after adding
// in_anglvel_{x,y,z}_offset when there is one: (raw + offset) * scale rad/s,
// in the device's axes.  Polled (one read of each file per reading); the
// buffered /dev/iio:deviceN interface is not used.
#pragma once

#include <array>
#include <string>
#include <thread>

#include "app/send/gyro_feed.h"

namespace microsnap::app {

class IioGyro {
 public:
  // `device`: a device's folder (/sys/bus/iio/devices/iio:device0), or "auto":
  // the first under `devicesRoot`, in number order, with in_anglvel_x_raw.
  // Reads the scales and offsets, and one reading.  Throws std::runtime_error
  // naming the file that is missing or holds no number.
  explicit IioGyro(const std::string& device,
                   const std::string& devicesRoot = "/sys/bus/iio/devices");
  // One reading, rad/s in the device's axes; std::runtime_error naming the file.
  [[nodiscard]] std::array<double, 3> read() const;
  [[nodiscard]] const std::string& device() const { return dir_; }

 private:
  std::string dir_;
  std::array<double, 3> scale_{}, offset_{};
};

// A sysfs attribute as a number: at most 64 bytes, a regular file, one
// number and white space.  Throws std::runtime_error naming the file.
double readSysfsNumber(const std::string& path);

// An IIO gyroscope polled at rate_hz on a thread of its own.
class IioGyroFeed : public GyroFeed {
 public:
  IioGyroFeed(IioGyro gyro, double rate_hz, const AxisMap& axes);
  ~IioGyroFeed() override { poller_ = std::jthread(); }

 private:
  IioGyro gyro_;
  std::jthread poller_;  // last: it uses the gyro
};

}  // namespace microsnap::app
