// What the recording's files share: text helpers for messages and numbers, the csv headers, the
// one-day rule for timestamps, the rotation check and what a sensor.yaml may weigh.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <opencv2/core/matx.hpp>
#include <optional>
#include <string>
#include <string_view>

// A namespace of its own: these inline helpers must not meet another layer's of the same name.
namespace microsnap::app::recording_detail {

// What a sensor.yaml may weigh: far more than any sensor's.
inline constexpr std::size_t kMaxYamlBytes = std::size_t{1} << 20;

inline constexpr const char* kCameraHeader = "#timestamp [ns],filename";
inline constexpr const char* kTruthHeader =
    "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
    "q_RS_z [], (v_RS_R, b_w_RS_S, b_a_RS_S)";
inline constexpr const char* kImuHeader =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";
// EuRoC's ground truth: the 8 columns microsnap writes (a public sequence's 17 are read too).
inline constexpr const char* kTruthHeaderWritten =
    "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
    "q_RS_z []";

inline std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

// A bad token for a message: short and printable, whatever bytes the file held.
inline std::string excerpt(std::string_view s, std::size_t kMax = 40) {
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (s.size() > kMax) out += "...";
  return out + "'";
}

inline std::string at(const std::string& path, int line) {
  return path + ":" + std::to_string(line);
}

inline std::optional<double> parseDouble(std::string_view s) {
  double value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

// A timestamp in ns, or why it is not one.
inline std::optional<std::int64_t> parseTimestamp(std::string_view s, std::string& why) {
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec == std::errc::result_out_of_range) {
    why = "timestamp " + excerpt(s) + " is out of range";
  } else if (s.empty() || ec != std::errc() || end != s.data() + s.size()) {
    why = "timestamp " + excerpt(s) + " is not a whole number of ns";
  } else if (value <= 0) {
    why = "timestamp " + std::to_string(value) + " is not positive";
  } else {
    return value;
  }
  return std::nullopt;
}

// Timestamps more than this apart cannot belong to one recording: a row that far
// from its neighbours is a broken row (9e18 ns is 285 years), not a pause.
inline constexpr std::int64_t kMaxTimeGap_ns = 86'400'000'000'000;  // one day

inline std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", s);
  return b;
}

inline double gapSeconds(std::int64_t a, std::int64_t b) {  // b - a, without int64 overflow
  return 1e-9 * (static_cast<double>(b) - static_cast<double>(a));
}

inline bool near(std::int64_t a, std::int64_t b) {
  return std::abs(gapSeconds(a, b)) <= 1e-9 * static_cast<double>(kMaxTimeGap_ns);
}

// EuRoC prints about 12 digits, so a true rotation is orthonormal to about 1e-11.
inline bool isRotation(const cv::Matx33d& R) {
  constexpr double kTolerance = 1e-6;
  return cv::norm(R.t() * R - cv::Matx33d::eye()) <= kTolerance && cv::determinant(R) > 0;
}

}  // namespace microsnap::app::recording_detail
