#include "app/cli/cli.h"

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace microsnap::app {

// The words are split into options by CLI11 (so "--name=value" works as well
// as "--name value", and a negative number is a value); the messages are
// ours, naming the command and the option.
Options::Options(std::string command, const std::vector<std::string>& args,
                 const std::set<std::string>& valueOptions, const std::set<std::string>& flags)
    : command_(std::move(command)) {
  for (const std::string& a : args) {
    if (a == "--") throw UsageError(command_ + ": unexpected argument '--'");
    const std::size_t eq = a.find('=');
    if (a.rfind("--", 0) == 0 && eq != std::string::npos && flags.contains(a.substr(2, eq - 2))) {
      throw UsageError(command_ + ": " + a.substr(0, eq) + " takes no value");
    }
  }
  CLI::App app(command_);
  app.set_help_flag();  // no --help of CLI11's: `microsnap help` tells the commands
  std::map<std::string, std::string> values;
  for (const std::string& name : valueOptions) {
    app.add_option("--" + name, values[name]);
  }
  for (const std::string& name : flags) app.add_flag("--" + name);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // as CLI11 takes them
  try {
    app.parse(reversed);
  } catch (const CLI::ExtrasError&) {
    const std::vector<std::string> extras = app.remaining();
    const std::string first = extras.empty() ? std::string() : extras.front();
    if (first.rfind("--", 0) == 0) {
      throw UsageError(command_ + ": unknown option '" + first.substr(0, first.find('=')) + "'");
    }
    throw UsageError(command_ + ": unexpected argument '" + first + "'");
  } catch (const CLI::ParseError& e) {
    // A value option given without its value, or given twice.
    for (const std::string& name : valueOptions) {
      if (app.count("--" + name) > 1) {
        throw UsageError(command_ + ": --" + name + " is given more than once");
      }
    }
    for (const std::string& a : args) {
      const std::string name = a.rfind("--", 0) == 0 ? a.substr(2, a.find('=') - 2) : "";
      if (valueOptions.contains(name) && app.count(a.substr(0, a.find('='))) == 0) {
        throw UsageError(command_ + ": --" + name + " needs a value");
      }
    }
    throw UsageError(command_ + ": " + e.what());
  }
  for (const std::string& name : valueOptions) {
    if (app.count("--" + name) == 0) continue;
    // "--record --quiet": the next option is not a value.
    const std::string& v = values[name];
    const std::string next = v.rfind("--", 0) == 0 ? v.substr(2, v.find('=') - 2) : "";
    if (valueOptions.contains(next) || flags.contains(next)) {
      throw UsageError(command_ + ": --" + name + " needs a value");
    }
    values_[name] = v;
  }
  for (const std::string& name : flags) {
    if (app.count("--" + name) > 1) {
      throw UsageError(command_ + ": --" + name + " is given more than once");
    }
    if (app.count("--" + name) > 0) flags_.insert(name);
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
