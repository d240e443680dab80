// A table of a layer's parameters (in the spirit of RTAB-Map's Parameters.h):
// each row names a parameter, its type, the values set() accepts, its unit, a
// line of help, the Settings panel's slider range, and reaches into the
// params struct.  The struct's initializers are the defaults, read through the
// row, so the stage, the command line, scripts, the Settings panel and the
// help cannot disagree on a name, a range or a default.
#pragma once

#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

namespace microsnap::graph {

enum class ParamType { Integer, Real, Choice };

// What parsing, help and the Settings panel read of a row (the struct aside).
struct ParamInfo {
  std::string_view name;
  ParamType type = ParamType::Real;
  double min = 0, max = 0;       // what set() accepts, inclusive; Choice: 0..choices-1
  std::string_view unit;         // "px", "deg", "s", "frames", ...; "" for a plain number
  std::string_view description;  // one line
  std::span<const std::string_view> choices = {};  // Choice: the names, by value
  // The Settings panel's drag range, within [min, max] (typed values may use
  // all of it); a row without one (min == max) is not offered there.
  double sliderMin = 0, sliderMax = 0;

  [[nodiscard]] constexpr bool inSettings() const { return sliderMin < sliderMax; }
};

// The longest value text set() reads: every valid value fits many times over.
inline constexpr std::size_t kMaxParamText = 32;

// The value `text` gives the parameter: a number in [min, max] (whole for
// Integer, finite, nothing after it, at most kMaxParamText characters) or a
// choice's name (its index).  Otherwise std::invalid_argument, one text for
// every row: "parameter NAME: 'TEXT' is not a number in [MIN, MAX] UNIT".
double parseParam(const ParamInfo& info, std::string_view text);
// "unknown parameter 'NAME'".
std::invalid_argument unknownParam(std::string_view name);
// A value as set() reads it back: "3", "0.3", "1000000000", "dijkstra".
std::string formatParam(const ParamInfo& info, double value);
// What set() accepts, in words: "a whole number in [1, 100] frames",
// "a number in [0, 2]", "one of dijkstra, astar".
std::string valuesOf(const ParamInfo& info);
// Two lines for help and docs: name, values, (default) and the Settings
// slider's range if any; the description.
std::string describeParam(const ParamInfo& info, double defaultValue);

// One row: the description and how to read and write the value in a Params.
template <typename Params>
struct ParamRow {
  ParamInfo info;
  double (*get)(const Params&) = nullptr;
  void (*put)(Params&, double) = nullptr;  // a value parseParam() accepted

  // The same row offered in the Settings panel, dragged within [lo, hi].
  [[nodiscard]] constexpr ParamRow slider(double lo, double hi) const {
    ParamRow r = *this;
    r.info.sliderMin = lo;
    r.info.sliderMax = hi;
    return r;
  }
};

// `p.*Path...`: a member of `p`, or a member of a member.
template <auto... Path, typename Params>
constexpr auto& reach(Params& p) {
  return (p.*....*Path);  // a fold: ((p.*a).*b)...
}

// A row for an arithmetic or enum member reached by `Path`, e.g.
// row<PipelineParams, &PipelineParams::usurf, &UsurfParams::hessianThreshold>.
template <typename Params, auto... Path>
constexpr ParamRow<Params> row(const ParamInfo& info) {
  return {info,
          [](const Params& p) -> double {
            const auto& m = reach<Path...>(p);
            if constexpr (std::is_enum_v<std::remove_cvref_t<decltype(m)>>) {
              return static_cast<double>(static_cast<long long>(m));
            } else {
              return static_cast<double>(m);
            }
          },
          [](Params& p, double v) {
            auto& m = reach<Path...>(p);
            using T = std::remove_cvref_t<decltype(m)>;
            if constexpr (std::is_floating_point_v<T>) {
              m = static_cast<T>(v);
            } else {
              m = static_cast<T>(static_cast<long long>(v));
            }
          }};
}

template <typename Params>
const ParamRow<Params>* findParam(std::span<const ParamRow<Params>> table, std::string_view name) {
  for (const ParamRow<Params>& r : table) {
    if (r.info.name == name) return &r;
  }
  return nullptr;
}

// Sets `name` in `p` from `value`: false when the table has no such row;
// std::invalid_argument (parseParam's) when the value is refused, `p` unchanged.
template <typename Params>
bool setParam(std::span<const ParamRow<Params>> table, Params& p, std::string_view name,
              std::string_view value) {
  const ParamRow<Params>* r = findParam(table, name);
  if (r == nullptr) return false;
  r->put(p, parseParam(r->info, value));
  return true;
}

// Every row described (describeParam), with the struct's defaults.
template <typename Params>
std::string describeParams(std::span<const ParamRow<Params>> table) {
  const Params defaults{};
  std::string out;
  for (const ParamRow<Params>& r : table) out += describeParam(r.info, r.get(defaults));
  return out;
}

// "name=value name=value ...", every row of `p`, for logs.
template <typename Params>
std::string paramsToString(std::span<const ParamRow<Params>> table, const Params& p) {
  std::string out;
  for (const ParamRow<Params>& r : table) {
    if (!out.empty()) out += ' ';
    out += std::string(r.info.name) + '=' + formatParam(r.info, r.get(p));
  }
  return out;
}

}  // namespace microsnap::graph
