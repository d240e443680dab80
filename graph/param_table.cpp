#include "graph/param_table.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace microsnap::graph {

namespace {

// A number as a person would write it: whole numbers in full (1000000000,
// not 1e+09), others in the shortest form that reads back the same.
std::string formatNumber(double v) {
  char b[64];
  const bool whole = v == std::floor(v) && std::abs(v) < 1e16;
  const auto [end, ec] = whole ? std::to_chars(b, b + sizeof b, static_cast<long long>(v))
                               : std::to_chars(b, b + sizeof b, v);
  return ec == std::errc() ? std::string(b, end) : std::string("?");
}

// What was given, quoted back safely: control bytes as '?', a long text cut
// (with its length), so a hostile value cannot flood or steer a terminal.
std::string echo(std::string_view text) {
  const bool cut = text.size() > kMaxParamText;
  std::string out(1, '\'');
  for (const char c : text.substr(0, kMaxParamText)) {
    out.push_back(static_cast<unsigned char>(c) < 0x20 || c == 0x7f ? '?' : c);
  }
  out.append(cut ? "...'" : "'");
  if (cut) out.append(" (").append(std::to_string(text.size())).append(" characters)");
  return out;
}

}  // namespace

std::string valuesOf(const ParamInfo& info) {
  if (info.type == ParamType::Choice) {
    std::string out = "one of ";
    for (std::size_t i = 0; i < info.choices.size(); ++i) {
      out.append(i == 0 ? "" : ", ").append(info.choices[i]);
    }
    return out;
  }
  std::string out = info.type == ParamType::Integer ? "a whole number in [" : "a number in [";
  out.append(formatNumber(info.min)).append(", ").append(formatNumber(info.max)).append("]");
  if (!info.unit.empty()) out.append(" ").append(info.unit);
  return out;
}

double parseParam(const ParamInfo& info, std::string_view text) {
  const auto refuse = [&] {
    return std::invalid_argument("parameter " + std::string(info.name) + ": " + echo(text) +
                                 " is not " + valuesOf(info));
  };
  if (info.type == ParamType::Choice) {
    for (std::size_t i = 0; i < info.choices.size(); ++i) {
      if (text == info.choices[i]) return static_cast<double>(i);
    }
    throw refuse();
  }
  if (text.size() > kMaxParamText) throw refuse();
  double v = 0;
  const char* const end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || stop != end || !std::isfinite(v) || v < info.min || v > info.max ||
      (info.type == ParamType::Integer && v != std::floor(v))) {
    throw refuse();
  }
  return v + 0.0;  // -0 reads as 0
}

std::invalid_argument unknownParam(std::string_view name) {
  return std::invalid_argument("unknown parameter " + echo(name));
}

std::string formatParam(const ParamInfo& info, double value) {
  if (info.type == ParamType::Choice) {
    const auto i = static_cast<std::size_t>(value);
    return value >= 0 && i < info.choices.size() ? std::string(info.choices[i]) : "?";
  }
  return formatNumber(value);
}

std::string describeParam(const ParamInfo& info, double defaultValue) {
  constexpr std::size_t kColumn = 22;  // where the values start, as in `microsnap help`
  std::string out = "  ";
  out.append(info.name).append(std::max<std::size_t>(1, kColumn - info.name.size()), ' ');
  out.append(valuesOf(info)).append(" (").append(formatParam(info, defaultValue)).append(")");
  if (info.inSettings()) {
    out.append(", Settings slider [").append(formatNumber(info.sliderMin)).append(", ");
    out.append(formatNumber(info.sliderMax)).append("]");
  }
  out.append("\n  ").append(kColumn, ' ').append(info.description).append("\n");
  return out;
}

}  // namespace microsnap::graph
