// Gyro readings as phone sensor apps send them over UDP: text lines, one
// reading per line, parsed by pure functions (no socket, no clock).  Every
// line is bounded and checked; one that is not a reading is refused with the
// reason, naming the format and the field ("hyperimu: field 3 'abc' is not a
// number").  The formats and the axes are described in docs/PHONE_GYRO.md.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace microsnap::app {

enum class GyroFormat {
  Sensorstream,  // Sensorstream IMU+GPS: "t, 3, ax, ay, az, 4, gx, gy, gz, 5, ..."
  Hyperimu,      // HyperIMU: [timestamp,] [MAC,] three values per sensor; '@' header lines
  Csv,           // ours: "t_s,gx,gy,gz" or "gx,gy,gz"; '#' starts a comment line
};
// "sensorstream", "hyperimu", "csv"; nullopt for anything else.
std::optional<GyroFormat> gyroFormatNamed(std::string_view name);
const char* gyroFormatName(GyroFormat f);

struct GyroLineFormat {
  GyroFormat format = GyroFormat::Csv;
  // HyperIMU: the 0-based field of the gyro's x value (y and z follow), counted
  // over the whole line (a timestamp and a MAC address are fields too); -1:
  // the line's only three numbers, or the three after a leading timestamp.
  int column = -1;
  bool degrees = false;  // values in deg/s (else rad/s)
};

inline constexpr std::size_t kMaxGyroLineBytes = 1024;
inline constexpr std::size_t kMaxGyroDatagramBytes = 64 * 1024;

// One line: a reading (rad/s, the device's axes), nothing (an empty or
// comment line), or refused with why.
struct GyroLine {
  enum class Kind { Reading, Ignored, Refused };
  Kind kind = Kind::Ignored;
  std::array<double, 3> rate_rad_s{};
  std::string why;
};
// `line` without its terminator.  Refused: longer than kMaxGyroLineBytes, a
// missing or non-numeric field, a non-finite value, or a rate beyond
// net::kMaxAngularRate_rad_s on an axis.
GyroLine parseGyroLine(std::string_view line, const GyroLineFormat& f);

// A datagram's lines: split at CR and LF (HyperIMU: at '#' too), each parsed.
struct GyroDatagram {
  std::vector<std::array<double, 3>> rates_rad_s;  // device axes, in line order
  int refused = 0;                                 // lines (a datagram too long: one)
  std::string lastWhy;
};
GyroDatagram parseGyroDatagram(std::string_view bytes, const GyroLineFormat& f);

// How a device's axes map onto the camera frame (x right, y down, z
// forward): camera axis i is sign[i] times device axis from[i].
struct AxisMap {
  std::array<int, 3> from{0, 1, 2};
  std::array<double, 3> sign{1, -1, -1};  // "x,-y,-z": a phone's rear camera, upright
  [[nodiscard]] std::array<double, 3> toCamera(const std::array<double, 3>& device) const {
    return {sign[0] * device[from[0]], sign[1] * device[from[1]], sign[2] * device[from[2]]};
  }
};
// "x,-y,-z": three signed axis letters, camera x, y and z in turn.  Throws
// std::invalid_argument saying why for anything that is not a proper rotation
// (each axis exactly once, determinant +1).
AxisMap parseAxisMap(std::string_view text);

}  // namespace microsnap::app
