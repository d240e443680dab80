// A sensor.yaml's keys, read with yaml-cpp behind bounds (nested ones as "parent.key").
#pragma once

#include <yaml-cpp/yaml.h>

#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace microsnap::app::recording_detail {

// A value of the file and the line of its key (1-based), for messages.
struct YamlValue {
  YAML::Node node;
  int line = 0;
};
using YamlMap = std::map<std::string, YamlValue>;  // by key, nested keys as "parent.key"

// The file's keys, and one level of nested keys as "parent.key" (T_BS.data): all that EuRoC's
// sensor files use. Throws RecordingError naming the file (and the line, where yaml-cpp gives one)
// when the text cannot be read as such a file: too large, not text, more than a sensor file's
// tokens, not YAML, nested too deep, more than one document, or no keys at its top.
YamlMap readYaml(std::string_view text, const std::string& path,
                 std::vector<std::string>& problems);

// The value as text: a scalar whole, anything else rendered for messages.
std::string valueText(const YAML::Node& node);

}  // namespace microsnap::app::recording_detail
