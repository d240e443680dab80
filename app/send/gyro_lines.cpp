#include "app/send/gyro_lines.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "net/limits.h"

namespace microsnap::app {

namespace {

std::string_view trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t") - first + 1);
}

std::vector<std::string_view> fieldsOf(std::string_view line) {
  std::vector<std::string_view> fields;
  for (std::size_t from = 0;;) {
    const std::size_t comma = line.find(',', from);
    const std::string_view field = trimmed(line.substr(from, comma - from));
    // A comma that ends the line ends the last field (HyperIMU's older lines).
    if (comma == std::string_view::npos) {
      if (!field.empty() || fields.empty()) fields.push_back(field);
      return fields;
    }
    fields.push_back(field);
    from = comma + 1;
  }
}

// The whole field as a number ("+1.5" too), else nullopt.
std::optional<double> numberOf(std::string_view field) {
  if (field.size() > 1 && field[0] == '+' && field[1] != '-') field.remove_prefix(1);
  double v = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec != std::errc() || end != field.data() + field.size()) return std::nullopt;
  return v;
}

// A MAC address as HyperIMU may put it first: six hex pairs joined by ':'.
bool isMac(std::string_view f) {
  if (f.size() != 17) return false;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (i % 3 == 2 ? f[i] != ':' : !std::isxdigit(static_cast<unsigned char>(f[i]))) return false;
  }
  return true;
}

std::string shown(std::string_view field) {
  return std::string(field.substr(0, 32)) + (field.size() > 32 ? "..." : "");
}

std::string numberText(double v) {
  std::ostringstream o;
  o.precision(4);
  o << v;
  return o.str();
}

// Parses one line's fields for one format; refuse() records the first fault.
class LineParser {
 public:
  LineParser(std::string_view line, const GyroLineFormat& f)
      : f_(f), fields_(fieldsOf(line)), prefix_(std::string(gyroFormatName(f.format)) + ": ") {}

  GyroLine parse() {
    switch (f_.format) {
      case GyroFormat::Csv:
        if (fields_.size() != 3 && fields_.size() != 4) {
          return refuse(std::to_string(fields_.size()) +
                        " fields, expected gx,gy,gz or t_s,gx,gy,gz");
        }
        if (fields_.size() == 4 && !number(0)) return out_;
        return ratesFrom(fields_.size() - 3);
      case GyroFormat::Sensorstream:
        return sensorstream();
      case GyroFormat::Hyperimu:
        return hyperimu();
    }
    return refuse("unknown format");
  }

 private:
  GyroLine refuse(const std::string& why) {
    out_.kind = GyroLine::Kind::Refused;
    out_.why = prefix_ + why;
    return out_;
  }

  std::optional<double> number(std::size_t i) {
    if (i >= fields_.size()) {
      refuse("field " + std::to_string(i) + " is missing (the line has " +
             std::to_string(fields_.size()) + ")");
      return std::nullopt;
    }
    const std::optional<double> v = numberOf(fields_[i]);
    if (!v || !std::isfinite(*v)) {
      refuse("field " + std::to_string(i) + " '" + shown(fields_[i]) + "' is not " +
             (v ? "finite" : "a number"));
      return std::nullopt;
    }
    return v;
  }

  // Fields i, i+1, i+2 as the gyro's x, y, z.
  GyroLine ratesFrom(std::size_t i) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::optional<double> v = number(i + k);
      if (!v) return out_;
      const double rate = f_.degrees ? *v * std::numbers::pi / 180.0 : *v;
      if (std::abs(rate) > net::kMaxAngularRate_rad_s) {
        return refuse("field " + std::to_string(i + k) + " '" + shown(fields_[i + k]) + "' (" +
                      numberText(rate) + " rad/s) is beyond the +-" +
                      numberText(net::kMaxAngularRate_rad_s) + " rad/s a gyroscope measures");
      }
      out_.rate_rad_s[k] = rate;
    }
    out_.kind = GyroLine::Kind::Reading;
    return out_;
  }

  // A timestamp, then each sensor's id and its three values.
  GyroLine sensorstream() {
    if (!number(0)) return out_;
    for (std::size_t i = 1; i < fields_.size(); i += 4) {
      const std::optional<double> id = numberOf(fields_[i]);
      if (!id || *id != std::floor(*id) || *id < 0 || *id > 1000) {
        return refuse("field " + std::to_string(i) + " '" + shown(fields_[i]) +
                      "' is not a sensor id (each sensor's three values follow its id)");
      }
      if (*id == 4) return ratesFrom(i + 1);
    }
    return refuse("no gyroscope (sensor id 4) in the line");
  }

  GyroLine hyperimu() {
    if (f_.column >= 0) return ratesFrom(static_cast<std::size_t>(f_.column));
    std::vector<std::size_t> values;  // the fields that are not a MAC address
    for (std::size_t i = 0; i < fields_.size(); ++i) {
      if (isMac(fields_[i])) continue;
      if (!number(i)) return out_;
      values.push_back(i);
    }
    if (values.size() == 3 || values.size() == 4) {
      const std::size_t x = values[values.size() - 3];
      if (values.back() - x == 2) return ratesFrom(x);
    }
    return refuse(std::to_string(values.size()) +
                  " values in the line: give the 0-based field of the gyro's x value with "
                  "--gyro-columns N (auto takes a line of 3 values, or a timestamp and 3)");
  }

  const GyroLineFormat& f_;
  std::vector<std::string_view> fields_;
  std::string prefix_;
  GyroLine out_;
};

}  // namespace

std::optional<GyroFormat> gyroFormatNamed(std::string_view name) {
  if (name == "sensorstream") return GyroFormat::Sensorstream;
  if (name == "hyperimu") return GyroFormat::Hyperimu;
  if (name == "csv") return GyroFormat::Csv;
  return std::nullopt;
}

const char* gyroFormatName(GyroFormat f) {
  switch (f) {
    case GyroFormat::Sensorstream:
      return "sensorstream";
    case GyroFormat::Hyperimu:
      return "hyperimu";
    case GyroFormat::Csv:
      return "csv";
  }
  return "?";
}

GyroLine parseGyroLine(std::string_view line, const GyroLineFormat& f) {
  if (line.size() > kMaxGyroLineBytes) {
    return {GyroLine::Kind::Refused,
            {},
            std::string(gyroFormatName(f.format)) + ": a line of " + std::to_string(line.size()) +
                " bytes (at most " + std::to_string(kMaxGyroLineBytes) + ")"};
  }
  const std::string_view text = trimmed(line);
  // Comment lines: ours start with '#', HyperIMU's header lines with '@'.
  if (text.empty() || (f.format == GyroFormat::Csv && text[0] == '#') ||
      (f.format == GyroFormat::Hyperimu && text[0] == '@')) {
    return {};
  }
  return LineParser(text, f).parse();
}

GyroDatagram parseGyroDatagram(std::string_view bytes, const GyroLineFormat& f) {
  GyroDatagram d;
  if (bytes.size() > kMaxGyroDatagramBytes) {
    d.refused = 1;
    d.lastWhy = std::string(gyroFormatName(f.format)) + ": a datagram of " +
                std::to_string(bytes.size()) + " bytes (at most " +
                std::to_string(kMaxGyroDatagramBytes) + ")";
    return d;
  }
  const std::string_view ends = f.format == GyroFormat::Hyperimu ? "\r\n#" : "\r\n";
  for (std::size_t from = 0; from <= bytes.size();) {
    const std::size_t end = std::min(bytes.find_first_of(ends, from), bytes.size());
    const GyroLine line = parseGyroLine(bytes.substr(from, end - from), f);
    if (line.kind == GyroLine::Kind::Reading) d.rates_rad_s.push_back(line.rate_rad_s);
    if (line.kind == GyroLine::Kind::Refused) {
      ++d.refused;
      d.lastWhy = line.why;
    }
    from = end + 1;
  }
  return d;
}

AxisMap parseAxisMap(std::string_view text) {
  // (Built by appending: GCC 12 warns, wrongly, of an overlap in "'" + s + "'".)
  std::string given(1, '\'');
  given.append(shown(text)).append(1, '\'');
  AxisMap m;
  std::array<bool, 3> used{};
  std::size_t from = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t comma = text.find(',', from);
    if ((i < 2) == (comma == std::string_view::npos)) {
      throw std::invalid_argument(given + " is not three signed axes such as x,-y,-z");
    }
    std::string_view a = trimmed(text.substr(from, comma - from));
    from = comma + 1;
    m.sign[i] = 1;
    if (!a.empty() && (a[0] == '-' || a[0] == '+')) {
      m.sign[i] = a[0] == '-' ? -1 : 1;
      a.remove_prefix(1);
    }
    if (a.size() != 1 || a[0] < 'x' || a[0] > 'z') {
      throw std::invalid_argument(given + ": axis " + std::to_string(i + 1) + " '" + shown(a) +
                                  "' is not x, y or z (with an optional sign)");
    }
    m.from[i] = a[0] - 'x';
    if (used[m.from[i]]) {
      throw std::invalid_argument(given + " names device axis " + std::string(1, a[0]) +
                                  " twice: each axis exactly once");
    }
    used[m.from[i]] = true;
  }
  // The signed permutation's determinant: the permutation's parity times the signs.
  const bool even = (m.from[0] + 1) % 3 == m.from[1];
  const double det = (even ? 1.0 : -1.0) * m.sign[0] * m.sign[1] * m.sign[2];
  if (det < 0) {
    throw std::invalid_argument(given +
                                " is a mirror image (determinant -1), not a rotation: flip the "
                                "sign of one axis");
  }
  return m;
}

}  // namespace microsnap::app
