#include "app/cli/cli.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace microsnap::app {

Options::Options(std::string command, const std::vector<std::string>& args,
                 const std::set<std::string>& valueOptions, const std::set<std::string>& flags)
    : command_(std::move(command)) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0) {
      throw UsageError(command_ + ": unexpected argument '" + a + "'");
    }
    const std::string name = a.substr(2);
    if (flags.contains(name)) {
      flags_.insert(name);
    } else if (valueOptions.contains(name)) {
      if (i + 1 >= args.size()) throw UsageError(command_ + ": " + a + " needs a value");
      values_[name] = args[++i];
    } else {
      throw UsageError(command_ + ": unknown option '" + a + "'");
    }
  }
}

std::string Options::text(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

int Options::integer(const std::string& name, int fallback, int min, int max) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  const std::string& s = it->second;
  int v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || v < min || v > max) {
    std::ostringstream m;
    m << command_ << ": --" << name << " expects a whole number in " << min << ".." << max
      << ", got '" << s << "'";
    throw UsageError(m.str());
  }
  return v;
}

double Options::real(const std::string& name, double fallback, double min, double max) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  const std::string& s = it->second;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v) || v < min || v > max) {
    std::ostringstream m;
    m << command_ << ": --" << name << " expects a number in [" << min << ", " << max << "], got '"
      << s << "'";
    throw UsageError(m.str());
  }
  return v;
}

std::optional<std::pair<double, double>> Options::bearing(const std::string& name) const {
  if (!has(name)) return std::nullopt;
  const std::string s = text(name, "");
  double az = 0, el = 0;
  char comma = 0, extra = 0;
  if (s.size() > 64 || std::sscanf(s.c_str(), "%lf%c%lf%c", &az, &comma, &el, &extra) != 3 ||
      comma != ',' || !(az >= -360 && az <= 360) || !(el >= -90 && el <= 90)) {
    throw UsageError("--" + name +
                     " expects AZ,EL in degrees (azimuth -360..360, elevation -90..90), got '" +
                     s.substr(0, 64) + (s.size() > 64 ? "...'" : "'"));
  }
  return std::make_pair(az, el);
}

}  // namespace microsnap::app
