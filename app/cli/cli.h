// Command-line options of the microsnap commands: "--name value" pairs and
// "--flag"s, checked against what the command knows, with errors that name the
// command, the option and the offending value.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace microsnap::app {

// A mistake in how a command was called; main() prints it with the usage.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Options {
 public:
  // Throws UsageError for an unknown option, a missing value or a stray word.
  Options(std::string command, const std::vector<std::string>& args,
          const std::set<std::string>& valueOptions, const std::set<std::string>& flags = {});

  [[nodiscard]] bool has(const std::string& name) const { return values_.contains(name); }
  [[nodiscard]] bool flag(const std::string& name) const { return flags_.contains(name); }
  [[nodiscard]] std::string text(const std::string& name, const std::string& fallback) const;
  // Whole numbers and finite reals within [min, max]; anything else is a UsageError.
  [[nodiscard]] int integer(const std::string& name, int fallback, int min, int max) const;
  [[nodiscard]] double real(const std::string& name, double fallback, double min, double max) const;
  // A bearing "AZ,EL" in degrees, azimuth in [-360, 360], elevation in [-90, 90];
  // nullopt when not given, a UsageError naming the option for anything else.
  [[nodiscard]] std::optional<std::pair<double, double>> bearing(const std::string& name) const;

 private:
  std::string command_;
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
};

}  // namespace microsnap::app
