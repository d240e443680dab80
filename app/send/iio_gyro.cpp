#include "app/send/iio_gyro.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "net/sender.h"

namespace microsnap::app {

namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxSysfsBytes = 64;

std::string axisFile(const std::string& dir, char axis, const char* what) {
  return dir + "/in_anglvel_" + axis + "_" + what;
}

bool exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

// The first device under `root` (iio:device2 before iio:device10) with an angular rate.
std::string firstGyro(const std::string& root) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root, ec)) {
    if (exists(e.path().string() + "/in_anglvel_x_raw")) names.push_back(e.path().string());
  }
  if (names.empty()) {
    throw std::runtime_error("--gyro-iio auto: no IIO device under " + root +
                             " has in_anglvel_x_raw (a gyroscope)");
  }
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  return names.front();
}

}  // namespace

double readSysfsNumber(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot read " + path + ": " + std::strerror(errno));
  struct stat st {};
  char buffer[kMaxSysfsBytes + 1];
  ssize_t n = -1;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) n = ::read(fd, buffer, sizeof buffer);
  const int error = errno;
  ::close(fd);
  if (!S_ISREG(st.st_mode)) throw std::runtime_error(path + " is not a regular file");
  if (n < 0) throw std::runtime_error("cannot read " + path + ": " + std::strerror(error));
  if (static_cast<std::size_t>(n) > kMaxSysfsBytes) {
    throw std::runtime_error(path + " holds more than the " + std::to_string(kMaxSysfsBytes) +
                             " bytes of a number");
  }
  std::string_view text(buffer, static_cast<std::size_t>(n));
  const auto first = text.find_first_not_of(" \t\r\n");
  const auto last = text.find_last_not_of(" \t\r\n");
  text =
      first == std::string_view::npos ? std::string_view() : text.substr(first, last - first + 1);
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    throw std::runtime_error(path + ": '" + std::string(text) + "' is not a number");
  }
  return v;
}

IioGyro::IioGyro(const std::string& device, const std::string& devicesRoot)
    : dir_(device == "auto" ? firstGyro(devicesRoot) : device) {
  std::error_code ec;
  if (!fs::is_directory(dir_, ec)) {
    throw std::runtime_error("IIO device '" + dir_ + "' is not a folder");
  }
  const std::string shared = dir_ + "/in_anglvel_scale";
  const std::string sharedOffset = dir_ + "/in_anglvel_offset";
  for (int i = 0; i < 3; ++i) {
    const char axis = static_cast<char>('x' + i);
    const std::string own = axisFile(dir_, axis, "scale");
    if (!exists(own) && !exists(shared)) {
      throw std::runtime_error("IIO device '" + dir_ + "': neither " + shared + " nor " + own +
                               " (the scale to rad/s) is there");
    }
    scale_[i] = readSysfsNumber(exists(own) ? own : shared);
    const std::string offset = axisFile(dir_, axis, "offset");
    if (exists(offset)) {
      offset_[i] = readSysfsNumber(offset);
    } else if (exists(sharedOffset)) {
      offset_[i] = readSysfsNumber(sharedOffset);
    }
  }
  (void)read();
}

std::array<double, 3> IioGyro::read() const {
  std::array<double, 3> rate{};
  for (int i = 0; i < 3; ++i) {
    const double raw = readSysfsNumber(axisFile(dir_, static_cast<char>('x' + i), "raw"));
    rate[i] = (raw + offset_[i]) * scale_[i];
  }
  return rate;
}

IioGyroFeed::IioGyroFeed(IioGyro gyro, double rate_hz, const AxisMap& axes)
    : GyroFeed("gyro from IIO " + gyro.device(), "reads", rate_hz, axes), gyro_(std::move(gyro)) {
  const auto period = std::chrono::nanoseconds(std::llround(1e9 / rate_hz));
  poller_ = std::jthread([this, period](std::stop_token stop) {
    std::mutex m;
    std::condition_variable_any wake;
    auto next = std::chrono::steady_clock::now();
    while (!stop.stop_requested()) {
      const std::int64_t at_ns = net::Sender::now_ns();
      try {
        arrived(at_ns, {gyro_.read()});
      } catch (const std::runtime_error& e) {
        arrived(at_ns, {}, 1, e.what());
      }
      // Polls on a fixed grid; one that fell behind starts the grid again.
      next += period;
      next = std::max(next, std::chrono::steady_clock::now());
      std::unique_lock lock(m);
      wake.wait_until(lock, stop, next, [] { return false; });
    }
  });
}

}  // namespace microsnap::app
