// The headless script parser: one keyword per line, checked strictly, so that
// a typo stops the experiment with "FILE:LINE: what" instead of running a
// different experiment than the one written down.
#include "app/simulation/script.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string_view>
#include <tuple>

#include "net/file_read.h"
#include "net/limits.h"

namespace microsnap::app {

ScriptError::ScriptError(const std::string& file, int line, const std::string& what)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + what), file(file), line(line) {}

bool HeadlessScript::isFeatureless(double t_s) const {
  return std::any_of(featureless.begin(), featureless.end(),
                     [&](const Featureless& f) { return t_s >= f.from_s && t_s < f.to_s; });
}

bool HeadlessScript::Person::covers(const features::Bearing& b, double t_s,
                                    double margin_deg) const {
  if (!(t_s >= from_s && t_s < to_s)) return false;
  const double centre = azimuth_deg + speed_deg_s * (t_s - from_s);
  double dy = features::radToDeg(b.azimuth_rad) - centre;
  dy -= 360.0 * std::floor((dy + 180.0) / 360.0);  // [-180, 180)
  return std::abs(dy) <= 0.5 * width_deg + margin_deg &&
         std::abs(features::radToDeg(b.elevation_rad) - elevation_deg) <=
             0.5 * height_deg + margin_deg;
}

int HeadlessScript::placeAt(double t_s) const {
  int place = 0;
  for (const Passage& p : passages) {
    if (p.at_s <= t_s) place = p.to;
  }
  return place;
}

double HeadlessScript::doorAzimuth_deg(const Passage& p) const {
  const Door& d = doors.at(static_cast<std::size_t>(p.door));
  const bool fromA = d.a == p.from;
  return (fromA ? d.azimuthA_deg : d.azimuthB_deg) +
         places.at(static_cast<std::size_t>(p.from)).yawOffset_deg;
}

bool HeadlessScript::moves() const {
  return std::any_of(motion.begin(), motion.end(),
                     [](const MotionSegment& m) { return m.kind == MotionSegment::Kind::Move; });
}

double HeadlessScript::duration_s() const {
  double total = 0.0;
  for (const MotionSegment& m : motion) total += m.duration_s;
  return total;
}

namespace {

constexpr const char* kExpectKinds =
    "route_rotation, loop_closed, no_false_closures, route_error, orientation_error, gyro_bias, "
    "gyro_scale, clock_offset or relocalized";

constexpr double kInf = std::numeric_limits<double>::infinity();

// An interval of allowed values; open or closed at each end.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool openLo = false;
  bool openHi = false;

  [[nodiscard]] bool contains(double v) const {
    return (openLo ? v > lo : v >= lo) && (openHi ? v < hi : v <= hi);
  }
};

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// "is out of range (0, 240]", or "must be > 0" for a range without upper end.
std::string outOfRange(const std::string& token, const Range& r) {
  if (std::isinf(r.hi)) {
    return "'" + token + "' must be " + (r.openLo ? "> " : ">= ") + number(r.lo);
  }
  return "'" + token + "' is out of range " + (r.openLo ? "(" : "[") + number(r.lo) + ", " +
         number(r.hi) + (r.openHi ? ")" : "]");
}

// A script is an experiment of minutes: an hour of motion at 240 fps is 864000
// frames already.  Longer durations are typos (or 1e300), not experiments.
constexpr double kMaxMotion_s = 3600.0;
constexpr double kRoomFraction = 0.8;  // how far from the centre a move may take the camera
const Range kDuration{0.0, kMaxMotion_s, true, false};
const Range kTime{0.0, kMaxMotion_s, false, false};
const Range kAngle{-3600.0, 3600.0};          // ten turns either way
const Range kGyroError_deg_s{-100.0, 100.0};  // far past any MEMS bias

const Range kProbability{0.0, 1.0, false, true};
constexpr std::size_t kMaxPlaces = 16;  // each holds a decoded panorama

// One script line split into tokens, and everything needed to blame it.
class Line {
 public:
  Line(const std::string& file, int number, std::vector<std::string> tokens)
      : file_(file), number_(number), tokens_(std::move(tokens)), subject_(tokens_.front()) {}

  [[nodiscard]] int number() const { return number_; }
  [[nodiscard]] const std::string& keyword() const { return tokens_.front(); }
  [[nodiscard]] std::size_t args() const { return tokens_.size() - 1; }
  [[nodiscard]] const std::string& arg(std::size_t i) const { return tokens_.at(i + 1); }
  // What messages start with: the keyword, or e.g. "expect route_rotation".
  void setSubject(std::string subject) { subject_ = std::move(subject); }

  [[noreturn]] void fail(const std::string& what) const {
    throw ScriptError(file_, number_, subject_ + ": " + what);
  }

  // `what` reads like "3 numbers (yaw rate, pitch rate, duration)".
  void expectArgs(std::size_t n, const std::string& what, std::size_t first = 0) const {
    const std::size_t got = args() - first;
    if (got != n) fail("expected " + what + ", got " + std::to_string(got));
  }

  [[nodiscard]] double real(std::size_t i, const std::string& label, const Range& r) const {
    const std::string& s = arg(i);
    double v = 0.0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (!isNumber(s, end, ec)) fail(labelled(label) + "expected a number, got '" + s + "'");
    if (ec == std::errc::result_out_of_range) fail(labelled(label) + outOfRange(s, r));
    // from_chars accepts "nan" and "inf"; no quantity in a script may be either.
    if (!std::isfinite(v)) fail(labelled(label) + "expected a finite number, got '" + s + "'");
    if (!r.contains(v)) fail(labelled(label) + outOfRange(s, r));
    return v;
  }

  template <typename Int>
  [[nodiscard]] Int integer(std::size_t i, const std::string& label, Int lo, Int hi) const {
    const std::string& s = arg(i);
    Int v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (!isNumber(s, end, ec)) {
      fail(labelled(label) + "expected a whole number, got '" + s + "'");
    }
    const bool overflow = ec == std::errc::result_out_of_range;
    if (overflow || v < lo || v > hi) {
      // "must be >= 0" reads better than "0..9223372036854775807", but not for overflow.
      const bool unbounded = hi == std::numeric_limits<Int>::max() && !overflow;
      fail(labelled(label) + "'" + s + "' " +
           (unbounded ? "must be >= " + std::to_string(lo)
                      : "is out of range " + std::to_string(lo) + ".." + std::to_string(hi)));
    }
    return v;
  }

  // Everything after the keyword, for messages about the shape of a line.
  [[nodiscard]] std::string rest() const {
    std::string out;
    for (std::size_t i = 0; i < args(); ++i) out += (i ? " " : "") + arg(i);
    return out;
  }

 private:
  // The whole token is a number, if perhaps one too large to represent.
  [[nodiscard]] static bool isNumber(const std::string& s, const char* end, std::errc ec) {
    return end == s.data() + s.size() &&
           (ec == std::errc() || ec == std::errc::result_out_of_range);
  }

  [[nodiscard]] static std::string labelled(const std::string& label) {
    return label.empty() ? "" : label + ": ";
  }

  const std::string& file_;
  int number_;
  std::vector<std::string> tokens_;
  std::string subject_;
};

// Whitespace-separated tokens before any '#'.
std::vector<std::string> tokenize(std::string_view text) {
  text = text.substr(0, text.find('#'));
  std::vector<std::string> tokens;
  std::size_t i = 0;
  const auto space = [&](std::size_t k) {
    return std::isspace(static_cast<unsigned char>(text[k])) != 0;
  };
  while (i < text.size()) {
    while (i < text.size() && space(i)) ++i;
    const std::size_t start = i;
    while (i < text.size() && !space(i)) ++i;
    if (i > start) tokens.emplace_back(text.substr(start, i - start));
  }
  return tokens;
}

bool isIdentifier(const std::string& s) {
  const auto alpha = [](char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; };
  const auto word = [&](char c) {
    return alpha(c) || std::isdigit(static_cast<unsigned char>(c)) != 0 || c == '_';
  };
  return !s.empty() && alpha(s.front()) && std::all_of(s.begin(), s.end(), word);
}

class Parser {
 public:
  // expectationsOnly: an expectation file (expect and target lines only).
  explicit Parser(const std::string& path, bool expectationsOnly = false)
      : expectationsOnly_(expectationsOnly) {
    script_.path = path;
  }

  HeadlessScript parse(const std::string& text) {
    std::istringstream in(text);
    std::string raw;
    int number = 0;
    while (std::getline(in, raw)) {
      ++number;
      std::vector<std::string> tokens = tokenize(raw);
      if (!tokens.empty()) parseLine(Line(script_.path, number, std::move(tokens)));
    }
    finish(std::max(number, 1));
    // A kidnap without `to`: a yaw drawn from the script's seed and the
    // line, so that the same script kidnaps the same way every run.
    for (Kidnap& k : script_.kidnaps) {
      if (!std::isnan(k.yaw_deg)) continue;
      std::mt19937_64 rng(script_.seed * 1000003u + static_cast<std::uint64_t>(k.line));
      k.yaw_deg = std::uniform_real_distribution<double>(-180.0, 180.0)(rng);
    }
    return std::move(script_);
  }

 private:
  using Handler = void (Parser::*)(Line&);

  // keyword: handler, and whether it may appear only once.
  static const std::map<std::string, std::pair<Handler, bool>>& keywords() {
    static const std::map<std::string, std::pair<Handler, bool>> kKeywords = {
        {"panorama", {&Parser::panorama, false}},
        {"door", {&Parser::door, false}},
        {"enter", {&Parser::enter, false}},
        {"camera", {&Parser::camera, true}},
        {"fps", {&Parser::fps, true}},
        {"jpeg", {&Parser::jpeg, true}},
        {"seed", {&Parser::seed, true}},
        {"frame_drop", {&Parser::frameDrop, true}},
        {"gyro", {&Parser::gyro, true}},
        {"start", {&Parser::start, true}},
        {"rotate", {&Parser::rotate, false}},
        {"hold", {&Parser::hold, false}},
        {"sway", {&Parser::sway, false}},
        {"room", {&Parser::room, true}},
        {"move", {&Parser::move, false}},
        {"target", {&Parser::target, false}},
        {"expect", {&Parser::expect, false}},
        {"param", {&Parser::param, false}},
        {"featureless", {&Parser::featureless, false}},
        {"person", {&Parser::person, false}},
        {"kidnap", {&Parser::kidnap, false}},
        {"map", {&Parser::map, true}},
    };
    return kKeywords;
  }

  void parseLine(Line line) {
    const auto& kKeywords = keywords();
    const auto it = kKeywords.find(line.keyword());
    if (it == kKeywords.end()) unknownKeyword(line);
    if (expectationsOnly_ && line.keyword() != "expect" && line.keyword() != "target") {
      throw ScriptError(script_.path, line.number(),
                        "'" + line.keyword() +
                            "' belongs in a script; an expectation file has only expect and "
                            "target lines");
    }
    const auto [handler, single] = it->second;
    if (single) {
      const auto [first, inserted] = firstLine_.emplace(line.keyword(), line.number());
      if (!inserted) line.fail("given twice (first at line " + std::to_string(first->second) + ")");
    }
    (this->*handler)(line);
  }

  [[noreturn]] void unknownKeyword(const Line& line) const {
    std::string lower = line.keyword();
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    // "FPS 30" is a likely slip; say why it is not understood.
    const bool knownInLowercase = lower != line.keyword() && keywords().contains(lower);
    throw ScriptError(script_.path, line.number(),
                      "unknown keyword '" + line.keyword() + "'" +
                          (knownInLowercase ? " (keywords are lowercase)" : ""));
  }

  // A file a line names: relative to the script, not to wherever the runner
  // was started from.
  [[nodiscard]] std::string besideScript(const std::string& path) const {
    const std::filesystem::path p(path);
    return p.is_absolute() ? p.string()
                           : (std::filesystem::path(script_.path).parent_path() / p).string();
  }

  // `panorama FILE` (one place), or `panorama NAME FILE` for each of several.
  void panorama(Line& line) {
    if (line.args() != 1 && line.args() != 2) {
      line.fail("expected 'panorama FILE', or 'panorama NAME FILE' for each place, got '" +
                line.rest() + "'");
    }
    const bool named = line.args() == 2;
    if (const auto first = firstLine_.find("panorama"); first != firstLine_.end()) {
      if (!named || script_.places.empty()) {
        line.fail("given twice (first at line " + std::to_string(first->second) +
                  "); several places each need a name: 'panorama NAME FILE'");
      }
    } else {
      firstLine_.emplace("panorama", line.number());
    }
    if (!named) {
      script_.panorama = besideScript(line.arg(0));
      return;
    }
    const std::string& name = line.arg(0);
    if (!isIdentifier(name)) {
      line.fail("'" + name + "' is not a place name (a letter, then letters, digits or _)");
    }
    if (script_.places.size() >= kMaxPlaces) {
      line.fail("more than " + std::to_string(kMaxPlaces) + " places");
    }
    if (const int known = placeIndex(name); known >= 0) {
      line.fail("place '" + name + "' is named twice (first at line " +
                std::to_string(script_.places[static_cast<std::size_t>(known)].line) + ")");
    }
    script_.places.push_back({name, besideScript(line.arg(1)), 0.0, line.number()});
    if (script_.places.size() == 1) script_.panorama = script_.places.front().panorama;
  }

  [[nodiscard]] int placeIndex(const std::string& name) const {
    for (std::size_t i = 0; i < script_.places.size(); ++i) {
      if (script_.places[i].name == name) return static_cast<int>(i);
    }
    return -1;
  }

  // A place named on a door or enter line must have its panorama line first.
  int knownPlace(const Line& line, std::size_t i) const {
    const int p = placeIndex(line.arg(i));
    if (p < 0) {
      line.fail("no place '" + line.arg(i) + "' (name it first: 'panorama " + line.arg(i) +
                " FILE')");
    }
    return p;
  }

  // door A AZ B AZ: a way between two places, at these azimuths of their panoramas.
  void door(Line& line) {
    line.expectArgs(4, "4 arguments (place, azimuth, place, azimuth)");
    HeadlessScript::Door d{.a = knownPlace(line, 0),
                           .b = knownPlace(line, 2),
                           .azimuthA_deg = line.real(1, "azimuth", {-360.0, 360.0}),
                           .azimuthB_deg = line.real(3, "azimuth", {-360.0, 360.0}),
                           .line = line.number()};
    if (d.a == d.b) line.fail("a door joins two places, not '" + line.arg(0) + "' to itself");
    // Each place's yaw offset follows from the doors walked through to it:
    // two ways between the same places could disagree about it.
    if (sameTree(d.a, d.b)) {
      line.fail("'" + line.arg(0) + "' and '" + line.arg(2) +
                "' are already joined (through the doors before this line); the doors must "
                "form no loop");
    }
    script_.doors.push_back(d);
  }

  // Whether a and b are joined through the doors so far.
  [[nodiscard]] bool sameTree(int a, int b) const {
    std::vector<int> reached{a};
    std::vector<char> seen(script_.places.size(), 0);
    seen[static_cast<std::size_t>(a)] = 1;
    for (std::size_t k = 0; k < reached.size(); ++k) {
      for (const HeadlessScript::Door& d : script_.doors) {
        for (const auto& [from, to] : {std::pair{d.a, d.b}, std::pair{d.b, d.a}}) {
          if (from == reached[k] && !seen[static_cast<std::size_t>(to)]) {
            seen[static_cast<std::size_t>(to)] = 1;
            reached.push_back(to);
          }
        }
      }
    }
    return seen[static_cast<std::size_t>(b)] != 0;
  }

  // enter T NAME: through the door of the camera's place into NAME (checked in finish()).
  void enter(Line& line) {
    line.expectArgs(2, "2 arguments (time, place)");
    HeadlessScript::Passage p{
        .at_s = line.real(0, "time", kTime), .to = knownPlace(line, 1), .line = line.number()};
    if (!script_.passages.empty() && p.at_s <= script_.passages.back().at_s) {
      line.fail("passages come in time order: this one is not after the one at line " +
                std::to_string(script_.passages.back().line));
    }
    script_.passages.push_back(p);
  }

  void map(Line& line) {
    line.expectArgs(1, "1 argument (the saved map's path)");
    script_.map = besideScript(line.arg(0));
  }

  // kidnap T, or kidnap T to YAW PITCH [ROLL]; in time order.
  void kidnap(Line& line) {
    if (line.args() != 1 && line.args() != 4 && line.args() != 5) {
      line.fail("expected 'kidnap T' or 'kidnap T to YAW PITCH [ROLL]', got '" + line.rest() + "'");
    }
    Kidnap k{.at_s = line.real(0, "time", kTime), .line = line.number()};
    if (line.args() == 1) {
      k.yaw_deg = std::numeric_limits<double>::quiet_NaN();  // drawn once the seed is known
    } else {
      if (line.arg(1) != "to") line.fail("expected 'to' after the time, got '" + line.arg(1) + "'");
      k.yaw_deg = line.real(2, "yaw", {-360.0, 360.0});
      k.pitch_deg = line.real(3, "pitch", {-60.0, 60.0});
      if (line.args() == 5) k.roll_deg = line.real(4, "roll", {-180.0, 180.0});
    }
    if (!script_.kidnaps.empty() && k.at_s <= script_.kidnaps.back().at_s) {
      line.fail("kidnaps come in time order: this one is not after the one at line " +
                std::to_string(script_.kidnaps.back().line));
    }
    script_.kidnaps.push_back(k);
  }

  void camera(Line& line) {
    line.expectArgs(3, "3 numbers (width, height, horizontal field of view)");
    script_.width = line.integer<int>(0, "width", 16, net::kMaxImageSide_px);
    script_.height = line.integer<int>(1, "height", 16, net::kMaxImageSide_px);
    script_.hfov_deg =
        line.real(2, "field of view", {net::kMinFieldOfView_deg, net::kMaxFieldOfView_deg});
  }

  void fps(Line& line) {
    line.expectArgs(1, "1 number (frames per second)");
    script_.fps = line.real(0, "", {0.0, 240.0, true, false});
  }

  void jpeg(Line& line) {
    line.expectArgs(1, "1 number (quality 0..100, 0 for none)");
    script_.jpegQuality = line.integer<int>(0, "", 0, 100);
  }

  void seed(Line& line) {
    line.expectArgs(1, "1 number (the random seed)");
    script_.seed = line.integer<std::uint64_t>(0, "", 0, std::numeric_limits<std::uint64_t>::max());
  }

  void frameDrop(Line& line) {
    line.expectArgs(1, "1 number (probability of losing a frame)");
    script_.frameDropProbability = line.real(0, "", kProbability);
  }

  void gyro(Line& line) {
    if (line.args() == 0) line.fail("expected the sample rate in Hz, then options, or none");
    GyroModel& g = script_.gyro;
    if (line.arg(0) == "none") {  // a camera without a gyroscope: vision gives the orientation
      if (line.args() > 1) line.fail("none takes no options");
      g = GyroModel{};
      g.rate_hz = 0;
      return;
    }
    g.rate_hz = line.real(0, "rate", {0.0, 10000.0, true, false});
    std::set<std::string> seen;
    for (std::size_t i = 1; i < line.args();) {
      const std::string& option = line.arg(i);
      const std::size_t n = option == "bias" ? 3 : 1;
      if (option != "noise" && option != "bias" && option != "scale" && option != "drop" &&
          option != "offset") {
        line.fail("unknown option '" + option + "' (expected noise, bias, scale, drop or offset)");
      }
      if (!seen.insert(option).second) line.fail("option '" + option + "' given twice");
      if (line.args() - i - 1 < n) {
        line.fail(option + " expects " + std::to_string(n) + (n == 1 ? " number" : " numbers") +
                  ", got " + std::to_string(line.args() - i - 1));
      }
      if (option == "noise") g.noise_deg_s = line.real(i + 1, "noise", {0.0, 100.0});
      if (option == "scale") g.scale = line.real(i + 1, "scale", {0.0, 10.0, true, false});
      if (option == "drop") g.dropProbability = line.real(i + 1, "drop", kProbability);
      if (option == "offset") g.offset_ms = line.real(i + 1, "offset", {-250.0, 250.0});
      if (option == "bias") {
        for (int axis = 0; axis < 3; ++axis) {
          g.bias_deg_s[axis] =
              line.real(i + 1 + axis, std::string("bias ") + "xyz"[axis], kGyroError_deg_s);
        }
      }
      i += n + 1;
    }
  }

  void start(Line& line) {
    if (line.args() != 2 && line.args() != 3) {
      line.fail("expected 2 or 3 numbers (yaw, pitch[, roll]), got " + std::to_string(line.args()));
    }
    script_.startYaw_deg = line.real(0, "yaw", {-360.0, 360.0});
    script_.startPitch_deg = line.real(1, "pitch", {-89.0, 89.0});
    if (line.args() == 3) script_.startRoll_deg = line.real(2, "roll", {-180.0, 180.0});
  }

  // After a motion's numbers, `roll VALUE` at argument `at` (or nothing):
  // the value, 0 without it.
  static double rollOption(Line& line, std::size_t at, const std::string& what,
                           const std::string& label, const Range& range) {
    if (line.args() == at) return 0.0;
    if (line.arg(at) != "roll") {
      line.fail("expected " + what + ", then nothing or 'roll' and a " + label + ", got '" +
                line.arg(at) + "'");
    }
    if (line.args() != at + 2) {
      line.fail("expected 1 number after 'roll' (" + label + "), got " +
                std::to_string(line.args() - at - 1));
    }
    return line.real(at + 1, label, range);
  }

  void rotate(Line& line) {
    const std::string what = "3 numbers (yaw rate, pitch rate, duration)";
    if (line.args() < 3) line.expectArgs(3, what);
    MotionSegment m{.kind = MotionSegment::Kind::Rotate, .line = line.number()};
    m.yawRate_deg_s = line.real(0, "yaw rate", {-720.0, 720.0});
    m.pitchRate_deg_s = line.real(1, "pitch rate", {-720.0, 720.0});
    m.duration_s = line.real(2, "duration", kDuration);
    m.rollRate_deg_s = rollOption(line, 3, what, "roll rate", {-720.0, 720.0});
    script_.motion.push_back(m);
  }

  void hold(Line& line) {
    line.expectArgs(1, "1 number (duration)");
    MotionSegment m{.kind = MotionSegment::Kind::Hold, .line = line.number()};
    m.duration_s = line.real(0, "duration", kDuration);
    script_.motion.push_back(m);
  }

  void sway(Line& line) {
    const std::string what = "4 numbers (yaw amplitude, pitch amplitude, period, duration)";
    if (line.args() < 4) line.expectArgs(4, what);
    MotionSegment m{.kind = MotionSegment::Kind::Sway, .line = line.number()};
    m.yawAmplitude_deg = line.real(0, "yaw amplitude", {0.0, 90.0});
    m.pitchAmplitude_deg = line.real(1, "pitch amplitude", {0.0, 90.0});
    m.period_s = line.real(2, "period", kDuration);
    m.duration_s = line.real(3, "duration", kDuration);
    m.rollAmplitude_deg = rollOption(line, 4, what, "roll amplitude", {0.0, 90.0});
    script_.motion.push_back(m);
  }

  void room(Line& line) {
    line.expectArgs(1, "1 number (radius, metres)");
    script_.roomRadius_m = line.real(0, "radius", {0.5, 1000.0});
  }

  void move(Line& line) {
    line.expectArgs(4, "4 numbers (dx, dy, dz: metres; duration)");
    MotionSegment m{.kind = MotionSegment::Kind::Move, .line = line.number()};
    m.dx_m = line.real(0, "dx", {-1000.0, 1000.0});
    m.dy_m = line.real(1, "dy", {-1000.0, 1000.0});
    m.dz_m = line.real(2, "dz", {-1000.0, 1000.0});
    m.duration_s = line.real(3, "duration", kDuration);
    script_.motion.push_back(m);
  }

  void featureless(Line& line) {
    line.expectArgs(2, "2 numbers (from, to: seconds)");
    HeadlessScript::Featureless f{.from_s = line.real(0, "from", kTime),
                                  .to_s = line.real(1, "to", kTime),
                                  .line = line.number()};
    if (!(f.to_s > f.from_s)) line.fail("'to' must be after 'from'");
    script_.featureless.push_back(f);
  }

  void person(Line& line) {
    line.expectArgs(7,
                    "7 numbers (azimuth, elevation, width, height: degrees; speed: deg/s; from, "
                    "to: seconds)");
    HeadlessScript::Person p{.azimuth_deg = line.real(0, "azimuth", {-360.0, 360.0}),
                             .elevation_deg = line.real(1, "elevation", {-80.0, 80.0}),
                             .width_deg = line.real(2, "width", {0.5, 90.0}),
                             .height_deg = line.real(3, "height", {0.5, 90.0}),
                             .speed_deg_s = line.real(4, "speed", {-360.0, 360.0}),
                             .from_s = line.real(5, "from", kTime),
                             .to_s = line.real(6, "to", kTime),
                             .line = line.number()};
    if (!(p.to_s > p.from_s)) line.fail("'to' must be after 'from'");
    if (std::abs(p.elevation_deg) + 0.5 * p.height_deg > 85.0) {
      line.fail("the patch reaches within 5 degrees of a pole (|elevation| + height/2 > 85)");
    }
    script_.persons.push_back(p);
  }

  void target(Line& line) {
    if (line.args() == 0) line.fail("expected 'bearing AZ EL' or 'node ID'");
    TargetSelection t{.line = line.number()};
    const std::string& kind = line.arg(0);
    line.setSubject("target " + kind);
    std::size_t next = 0;  // index of an optional "at"
    if (kind == "bearing") {
      if (line.args() < 3) line.expectArgs(2, "2 numbers (azimuth, elevation)", 1);
      t.kind = TargetSelection::Kind::Bearing;
      t.azimuth_deg = line.real(1, "azimuth", {-360.0, 360.0});
      t.elevation_deg = line.real(2, "elevation", {-90.0, 90.0});
      next = 3;
    } else if (kind == "node") {
      if (line.args() < 2) line.expectArgs(1, "1 number (node id)", 1);
      t.kind = TargetSelection::Kind::Node;
      t.nodeId = line.integer<long>(1, "id", 0, std::numeric_limits<long>::max());
      next = 2;
    } else {
      line.setSubject("target");
      line.fail("expected 'bearing' or 'node', got '" + kind + "'");
    }
    if (line.args() > next) t.at_s = optionalAt(line, next);
    script_.targets.push_back(t);
  }

  // "at T" at the end of a target line.
  static double optionalAt(const Line& line, std::size_t i) {
    if (line.arg(i) != "at")
      line.fail("expected 'at T' or the end of the line, got '" + line.arg(i) + "'");
    line.expectArgs(1, "1 number after 'at' (time)", i + 1);
    return line.real(i + 1, "time", kTime);
  }

  void expect(Line& line) {
    if (line.args() == 0) line.fail("expected " + std::string(kExpectKinds));
    const std::string& kind = line.arg(0);
    line.setSubject("expect " + kind);
    Expectation e{.line = line.number()};
    if (kind == "route_rotation") {
      requireShape(line, line.args() == 6 && line.arg(2) == "within" && line.arg(4) == "at",
                   "DEG within TOL at T");
      e.kind = Expectation::Kind::RouteRotation;
      e.value_deg = line.real(1, "rotation", kAngle);
      e.tolerance_deg = line.real(3, "tolerance", {0.0, 360.0, true, false});
      e.at_s = line.real(5, "time", kTime);
    } else if (kind == "loop_closed") {
      requireShape(line, line.args() == 3 && line.arg(1) == "by", "by ANGLE");
      e.kind = Expectation::Kind::LoopClosedBy;
      e.value_deg = line.real(2, "angle", {0.0, 3600.0, true, false});
    } else if (kind == "no_false_closures") {
      requireShape(line, line.args() == 1, "(nothing more)");
      e.kind = Expectation::Kind::NoFalseClosures;
    } else if (kind == "route_error" || kind == "orientation_error") {
      requireShape(line, line.args() == 3 && line.arg(1) == "below", "below DEG");
      e.kind = kind == "route_error" ? Expectation::Kind::RouteErrorBelow
                                     : Expectation::Kind::OrientationErrorBelow;
      e.value_deg = line.real(2, "error", {0.0, 360.0, true, false});
    } else if (kind == "gyro_bias" || kind == "gyro_scale") {
      requireShape(line, line.args() == 3 && line.arg(1) == "within",
                   kind == "gyro_bias" ? "within DEG_S" : "within PERCENT");
      e.kind = kind == "gyro_bias" ? Expectation::Kind::GyroBiasWithin
                                   : Expectation::Kind::GyroScaleWithin;
      e.value_deg = line.real(2, "tolerance", {0.0, 100.0, true, false});
    } else if (kind == "relocalized") {
      requireShape(line, line.args() == 5 && line.arg(1) == "within" && line.arg(3) == "by",
                   "within DEG by T");
      e.kind = Expectation::Kind::RelocalizedBy;
      e.value_deg = line.real(2, "tolerance", {0.0, 180.0, true, false});
      e.at_s = line.real(4, "time", kTime);
    } else if (kind == "clock_offset") {
      requireShape(line, line.args() == 4 && line.arg(2) == "within", "MS within TOL");
      e.kind = Expectation::Kind::ClockOffsetWithin;
      e.value_deg = line.real(1, "offset", {-2000.0, 2000.0});
      e.tolerance_deg = line.real(3, "tolerance", {0.0, 1000.0, true, false});
    } else {
      line.setSubject("expect");
      line.fail("expected " + std::string(kExpectKinds) + ", got '" + kind + "'");
    }
    script_.expectations.push_back(e);
  }

  // Lines with fixed words between the numbers: show the form and what was written.
  static void requireShape(const Line& line, bool ok, const std::string& form) {
    if (!ok) line.fail("expected '" + line.arg(0) + " " + form + "', got '" + line.rest() + "'");
  }

  void param(Line& line) {
    line.expectArgs(2, "2 arguments (name, value)");
    if (!isIdentifier(line.arg(0))) {
      line.fail("'" + line.arg(0) + "' is not a name (a letter, then letters, digits or _)");
    }
    script_.params.push_back({line.arg(0), line.arg(1), line.number()});
  }

  // Checks that need the whole script; `lastLine` is where to blame what is missing.
  void finish(int lastLine) {
    // An expectation file's times are checked against the recording it scores.
    if (expectationsOnly_) return;
    if (!firstLine_.contains("panorama")) {
      throw ScriptError(script_.path, lastLine, "the script has no panorama line");
    }
    if (script_.motion.empty()) {
      throw ScriptError(script_.path, lastLine,
                        "the script has no motion (rotate, hold, sway or move)");
    }
    checkMoves();
    checkPlaces();
    double total = 0;
    for (const MotionSegment& m : script_.motion) {
      total += m.duration_s;
      if (total > kMaxMotion_s) {
        throw ScriptError(script_.path, m.line,
                          "the motion lasts more than " + number(kMaxMotion_s) +
                              " s by here; a script is an experiment of minutes");
      }
    }
    checkTimes();
  }

  // A move needs the room it moves in, and must stay well inside it (the
  // panorama's sphere): a straight path is farthest from the centre at an end.
  void checkMoves() const {
    double x = 0, y = 0, z = 0;
    for (const MotionSegment& m : script_.motion) {
      if (m.kind != MotionSegment::Kind::Move) continue;
      if (script_.roomRadius_m <= 0) {
        throw ScriptError(script_.path, m.line,
                          "move: the camera can only move in a room: give its radius first "
                          "('room RADIUS', metres: the panorama's distance)");
      }
      x += m.dx_m;
      y += m.dy_m;
      z += m.dz_m;
      const double from = std::sqrt(x * x + y * y + z * z);
      if (from > kRoomFraction * script_.roomRadius_m) {
        throw ScriptError(script_.path, m.line,
                          "move: this takes the camera " + number(from) +
                              " m from the room's centre; it must stay within " +
                              number(kRoomFraction * script_.roomRadius_m) + " m (" +
                              number(100 * kRoomFraction) + "% of the room's radius " +
                              number(script_.roomRadius_m) + " m)");
      }
    }
  }

  // Each passage needs a door from where the camera is; each place its yaw
  // offset, from the start place through the doors.
  void checkPlaces() {
    if (script_.places.empty()) return;
    if (script_.places.size() == 1) {
      const HeadlessScript::Place& p = script_.places.front();
      throw ScriptError(script_.path, p.line,
                        "panorama: '" + p.name +
                            "' is the only place named: names are for several places joined by "
                            "doors; one panorama is 'panorama FILE' (a path without spaces)");
    }
    if (script_.roomRadius_m > 0) {
      throw ScriptError(script_.path, firstLine_.at("room"),
                        "room: a camera that moves is for one place; places are at infinity");
    }
    std::vector<char> placed(script_.places.size(), 0);
    placed[0] = 1;
    for (bool grew = true; grew;) {
      grew = false;
      for (const HeadlessScript::Door& d : script_.doors) {
        for (const auto& [from, to, azFrom, azTo] :
             {std::tuple{d.a, d.b, d.azimuthA_deg, d.azimuthB_deg},
              std::tuple{d.b, d.a, d.azimuthB_deg, d.azimuthA_deg}}) {
          const auto f = static_cast<std::size_t>(from), t = static_cast<std::size_t>(to);
          if (!placed[f] || placed[t]) continue;
          // The door seen from `from` lies at azFrom + offset; walked
          // through, the camera looks away from the door at azTo + 180 of
          // the other panorama, with the same heading.
          script_.places[t].yawOffset_deg = script_.places[f].yawOffset_deg + azFrom - azTo - 180.0;
          placed[t] = 1;
          grew = true;
        }
      }
    }
    int at = 0;
    for (HeadlessScript::Passage& p : script_.passages) {
      p.from = at;
      p.door = -1;
      for (std::size_t k = 0; k < script_.doors.size(); ++k) {
        const HeadlessScript::Door& d = script_.doors[k];
        if ((d.a == p.from && d.b == p.to) || (d.b == p.from && d.a == p.to)) {
          p.door = static_cast<int>(k);
        }
      }
      if (p.door < 0) {
        throw ScriptError(script_.path, p.line,
                          "enter: no door from '" +
                              script_.places[static_cast<std::size_t>(at)].name +
                              "' (where the camera is then) to '" +
                              script_.places[static_cast<std::size_t>(p.to)].name + "'");
      }
      at = p.to;
    }
  }

  // Report the earliest line whose time lies beyond the motion.
  void checkTimes() const {
    const double duration = script_.duration_s();
    // A sum of decimal durations may round a hair below a time written as their sum.
    const double slack = 1e-9 * std::max(1.0, duration);
    std::map<int, std::pair<std::string, double>> late;  // line: keyword, time
    for (const TargetSelection& t : script_.targets) {
      if (t.at_s > duration + slack) late.emplace(t.line, std::pair{"target", t.at_s});
    }
    for (const Expectation& e : script_.expectations) {
      if (e.at_s > duration + slack) late.emplace(e.line, std::pair{"expect", e.at_s});
    }
    for (const HeadlessScript::Featureless& f : script_.featureless) {
      if (f.from_s > duration + slack) late.emplace(f.line, std::pair{"featureless", f.from_s});
    }
    for (const HeadlessScript::Person& p : script_.persons) {
      if (p.from_s > duration + slack) late.emplace(p.line, std::pair{"person", p.from_s});
    }
    for (const Kidnap& k : script_.kidnaps) {
      if (k.at_s > duration + slack) late.emplace(k.line, std::pair{"kidnap", k.at_s});
    }
    for (const HeadlessScript::Passage& p : script_.passages) {
      if (p.at_s > duration + slack) late.emplace(p.line, std::pair{"enter", p.at_s});
    }
    if (late.empty()) return;
    const auto& [line, what] = *late.begin();
    throw ScriptError(script_.path, line,
                      what.first + ": time " + number(what.second) +
                          " s is beyond the end of the motion (" + number(duration) + " s)");
  }

  bool expectationsOnly_;
  HeadlessScript script_;
  std::map<std::string, int> firstLine_;  // single-valued keyword: its line
};

}  // namespace

HeadlessScript parseScript(const std::string& text, const std::string& path) {
  return Parser(path).parse(text);
}

ExpectationFile parseExpectations(const std::string& text, const std::string& path) {
  HeadlessScript s = Parser(path, true).parse(text);
  return {path, std::move(s.targets), std::move(s.expectations)};
}

namespace {

template <typename Parsed>
Parsed loadText(const std::string& path, Parsed (*parse)(const std::string&, const std::string&),
                const char* what) {
  constexpr std::size_t kMaxScriptBytes = 1 << 20;  // a script is a page of text
  const net::FileRead text = net::readRegularFile(path, kMaxScriptBytes);
  switch (text.refusal) {
    case net::FileRefusal::None:
      return parse(*text.bytes, path);
    case net::FileRefusal::Missing:
      throw ScriptError(path, 0, std::string("no such ") + what);
    case net::FileRefusal::Directory:
      throw ScriptError(path, 0, std::string("is a directory, not a ") + what);
    default:
      throw ScriptError(path, 0, text.why);
  }
}

}  // namespace

ExpectationFile loadExpectations(const std::string& path) {
  return loadText(path, &parseExpectations, "expectation file");
}

HeadlessScript loadScript(const std::string& path) {
  return loadText(path, &parseScript, "script file");
}

}  // namespace microsnap::app
