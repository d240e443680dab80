// EuRoC/ASL recordings: the text parsers, the reader and the crash-safe writer.
#include "app/recording.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "net/file_read.h"
#include "net/limits.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCameraHeader = "#timestamp [ns],filename";
constexpr const char* kImuHeader =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";

// ---------------------------------------------------------------- text helpers

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

// A bad token for a message: short and printable, whatever bytes the file held.
std::string excerpt(std::string_view s, std::size_t kMax = 40) {
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (s.size() > kMax) out += "...";
  return out + "'";
}

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

std::string at(const std::string& path, int line) {
  return path + ":" + std::to_string(line);
}

std::optional<double> parseDouble(std::string_view s) {
  double value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

// A timestamp in ns, or why it is not one.
std::optional<std::int64_t> parseTimestamp(std::string_view s, std::string& why) {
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

// ---------------------------------------------------------------- csv

// Calls row(fields, line) for each data row; handles what every EuRoC csv shares: CRLF, blank
// and comment lines, the header (the first line, a comment naming the columns), and a last line
// without '\n', which a killed writer leaves and which must not be mistaken for a whole row.
template <typename Row>
void forEachRow(std::string_view text, const std::string& path, const char* header,
                std::initializer_list<std::size_t> columns, std::vector<std::string>& problems,
                Row row) {
  bool first = true;
  int number = 0;
  while (!text.empty()) {
    ++number;
    const std::size_t eol = text.find('\n');
    if (eol == std::string_view::npos) {
      problems.push_back(at(path, number) +
                         ": incomplete last line (no line end: the writer was interrupted); "
                         "line skipped");
      return;
    }
    const std::string_view line = trim(text.substr(0, eol));
    text.remove_prefix(eol + 1);
    if (line.empty()) continue;
    const bool comment = line.front() == '#';
    if (first && comment) {
      const std::size_t n = splitFields(line).size();
      if (std::find(columns.begin(), columns.end(), n) == columns.end()) {
        throw RecordingError(at(path, number) + ": header " + excerpt(line) + " is not '" + header +
                             "'");
      }
    }
    first = false;
    if (!comment) row(splitFields(line), number);
  }
}

// Timestamps more than this apart cannot belong to one recording: a row that far
// from its neighbours is a broken row (9e18 ns is 285 years), not a pause.
constexpr std::int64_t kMaxTimeGap_ns = 86'400'000'000'000;  // one day

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", s);
  return b;
}

double gapSeconds(std::int64_t a, std::int64_t b) {  // b - a, without int64 overflow
  return 1e-9 * (static_cast<double>(b) - static_cast<double>(a));
}

bool near(std::int64_t a, std::int64_t b) {
  return std::abs(gapSeconds(a, b)) <= 1e-9 * static_cast<double>(kMaxTimeGap_ns);
}

// The rows as one timeline, in three passes, each refusal naming its line:
// a row far (more than a day) from the rows around it while they agree with
// each other is an outlier; a row not after the last kept one is out of
// order; and where the timeline still breaks by more than a day, only its
// longest stretch is kept (one problem per stretch dropped).  So one bad
// timestamp costs its own row, never the rows after it.
template <typename Entry>
std::vector<Entry> timeline(std::vector<Entry> rows, const std::string& path,
                            std::vector<std::string>& problems) {
  std::vector<Entry> ordered;
  ordered.reserve(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::int64_t t = rows[i].t_ns;
    const Entry* prev = ordered.empty() ? nullptr : &ordered.back();
    const bool nextAgrees =
        i + 1 < rows.size() &&
        (prev ? near(prev->t_ns, rows[i + 1].t_ns)
              : i + 2 < rows.size() && near(rows[i + 1].t_ns, rows[i + 2].t_ns));
    const std::int64_t ref = prev ? prev->t_ns : (i + 1 < rows.size() ? rows[i + 1].t_ns : t);
    if (!near(ref, t) && nextAgrees) {
      problems.push_back(at(path, rows[i].line) + ": timestamp " + std::to_string(t) + " is " +
                         seconds(gapSeconds(ref, t)) +
                         " s from the rows around it (more than a day); line skipped");
      continue;
    }
    if (prev && t <= prev->t_ns) {
      problems.push_back(at(path, rows[i].line) + ": timestamp " + std::to_string(t) +
                         " is not after " + std::to_string(prev->t_ns) + "; line skipped");
      continue;
    }
    ordered.push_back(std::move(rows[i]));
  }
  // Stretches without a break of more than a day; the longest is the recording.
  std::size_t bestFrom = 0, bestTo = 0;  // [from, to)
  for (std::size_t from = 0; from < ordered.size();) {
    std::size_t to = from + 1;
    while (to < ordered.size() && near(ordered[to - 1].t_ns, ordered[to].t_ns)) ++to;
    if (to - from > bestTo - bestFrom) {
      bestFrom = from;
      bestTo = to;
    }
    from = to;
  }
  for (std::size_t from = 0; from < ordered.size();) {
    std::size_t to = from + 1;
    while (to < ordered.size() && near(ordered[to - 1].t_ns, ordered[to].t_ns)) ++to;
    if (from != bestFrom) {
      problems.push_back(at(path, ordered[from].line) + ".." +
                         std::to_string(ordered[to - 1].line) + ": " + std::to_string(to - from) +
                         " row(s) more than a day from the " + std::to_string(bestTo - bestFrom) +
                         " rows of lines " + std::to_string(ordered[bestFrom].line) + ".." +
                         std::to_string(ordered[bestTo - 1].line) + "; lines skipped");
    }
    from = to;
  }
  if (bestFrom == 0 && bestTo == ordered.size()) return ordered;
  return std::vector<Entry>(std::make_move_iterator(ordered.begin() + static_cast<long>(bestFrom)),
                            std::make_move_iterator(ordered.begin() + static_cast<long>(bestTo)));
}

constexpr std::size_t kMaxFileName = 255;  // NAME_MAX of Linux file systems

bool plainFileName(std::string_view name) {
  return !name.empty() && name != "." && name != ".." &&
         name.find_first_of("/\\") == std::string_view::npos;
}

std::optional<FrameEntry> cameraRow(const std::vector<std::string_view>& fields,
                                    const fs::path& dataDir, std::string& why) {
  if (fields.size() != 2) {
    why = "expected 'timestamp,filename', got " + std::to_string(fields.size()) + " field(s)";
    return std::nullopt;
  }
  const std::optional<std::int64_t> t_ns = parseTimestamp(fields[0], why);
  if (!t_ns) return std::nullopt;
  if (!plainFileName(fields[1])) {
    why = "filename " + excerpt(fields[1]) + " is not a plain file name";
    return std::nullopt;
  }
  if (fields[1].size() > kMaxFileName) {
    why = "filename " + excerpt(fields[1]) + " is longer than " + std::to_string(kMaxFileName) +
          " bytes";
    return std::nullopt;
  }
  return FrameEntry{*t_ns, (dataDir / fields[1]).string(), 0};
}

std::optional<GyroEntry> imuRow(const std::vector<std::string_view>& fields, std::string& why) {
  static const char* const kNames[] = {"w_RS_S_x", "w_RS_S_y", "w_RS_S_z",
                                       "a_RS_S_x", "a_RS_S_y", "a_RS_S_z"};
  if (fields.size() != 7 && fields.size() != 4) {
    why = "expected 'timestamp,wx,wy,wz[,ax,ay,az]', got " + std::to_string(fields.size()) +
          " field(s)";
    return std::nullopt;
  }
  const std::optional<std::int64_t> t_ns = parseTimestamp(fields[0], why);
  if (!t_ns) return std::nullopt;
  GyroEntry entry{*t_ns, Eigen::Vector3d::Zero()};
  for (std::size_t i = 1; i < fields.size(); ++i) {
    const bool accel = i > 3;  // unused, may be empty; but garbage there means a broken row
    const std::optional<double> v = parseDouble(fields[i]);
    if (!v && !(accel && fields[i].empty())) {
      why = std::string(kNames[i - 1]) + " " + excerpt(fields[i]) + " is not a finite number";
      return std::nullopt;
    }
    if (accel) continue;
    if (std::abs(*v) > net::kMaxAngularRate_rad_s) {
      why = std::string(kNames[i - 1]) + " " + excerpt(fields[i]) + " is not a rate within +-" +
            seconds(net::kMaxAngularRate_rad_s) + " rad/s";
      return std::nullopt;
    }
    entry.rate_rad_s[static_cast<int>(i - 1)] = *v;
  }
  return entry;
}

// ---------------------------------------------------------------- yaml

// The flat subset of YAML that EuRoC sensor files use: "key: value" at the top, one level of
// nested keys (stored as "parent.key"), and [flow, sequences] that may span lines.
struct YamlValue {
  std::string text;
  int line = 0;
};
using YamlMap = std::map<std::string, YamlValue>;

// The line without its comment: '#' at the start or after a blank, outside quoted scalars (a
// quote opens one only where a value starts, so "cam0's" in plain text is just a letter).
std::string_view stripComment(std::string_view line) {
  char quote = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    const bool afterBlank = i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t';
    if (quote) {
      if (c == quote) quote = 0;
    } else if ((c == '"' || c == '\'') &&
               (afterBlank || line[i - 1] == '[' || line[i - 1] == ',')) {
      quote = c;
    } else if (c == '#' && afterBlank) {
      return line.substr(0, i);
    }
  }
  return line;
}

std::string_view unquote(std::string_view s) {
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front()) {
    return s.substr(1, s.size() - 2);
  }
  return s;
}

class YamlReader {
 public:
  YamlReader(const std::string& path, std::vector<std::string>& problems)
      : path_(path), problems_(problems) {}

  YamlMap read(std::string_view text) {
    int number = 0;
    while (!text.empty()) {
      const std::size_t eol = text.find('\n');
      readLine(text.substr(0, eol), ++number);
      text.remove_prefix(eol == std::string_view::npos ? text.size() : eol + 1);
    }
    if (open_) problem(open_->line, "'[' is not closed; " + excerpt(openKey_) + " ignored");
    return std::move(map_);
  }

 private:
  void problem(int line, const std::string& what) {
    problems_.push_back(at(path_, line) + ": " + what);
  }

  void readLine(std::string_view raw, int number) {
    const std::string_view line = stripComment(raw);
    const std::string_view content = trim(line);
    const std::size_t indent = line.find_first_not_of(" \t");
    if (open_ && indent == 0 && content.find(':') != std::string_view::npos) {  // a new key
      problem(open_->line, "'[' is not closed before line " + std::to_string(number) + "; " +
                               excerpt(openKey_) + " ignored");
      open_.reset();
    }
    if (open_) return continueSequence(content);
    if (content.empty() || content.front() == '%' || content == "---" || content == "...") return;
    std::size_t colon = content.find(": ");
    if (colon == std::string_view::npos && content.back() == ':') colon = content.size() - 1;
    if (colon == std::string_view::npos || colon == 0) {
      return problem(number, "expected 'key: value', got " + excerpt(content) + "; line ignored");
    }
    const std::string_view key = trim(content.substr(0, colon));
    std::string_view value = trim(content.substr(colon + 1));
    if (value.starts_with("!!") && value.find(' ') == std::string_view::npos) value = {};  // tag
    value = unquote(value);
    if (indent == 0) {
      parent_ = value.empty() ? std::string(key) : std::string();
      store(std::string(key), value, number);
    } else if (parent_.empty()) {
      problem(number, "unexpected indentation before " + excerpt(key) + "; line ignored");
    } else {
      store(parent_ + "." + std::string(key), value, number);
    }
  }

  void store(const std::string& key, std::string_view value, int number) {
    if (value.starts_with('[') && value.find(']') == std::string_view::npos) {
      open_ = YamlValue{std::string(value), number};
      openKey_ = key;
      return;
    }
    if (map_.count(key)) problem(number, excerpt(key) + " repeated; the later value is used");
    map_[key] = YamlValue{std::string(value), number};
  }

  void continueSequence(std::string_view content) {
    open_->text += ' ';
    open_->text += content;
    if (content.find(']') == std::string_view::npos) return;
    const YamlValue value = std::move(*open_);
    open_.reset();
    store(openKey_, value.text, value.line);
  }

  const std::string& path_;
  std::vector<std::string>& problems_;
  YamlMap map_;
  std::string parent_;             // the top-level key whose nested keys follow, if any
  std::optional<YamlValue> open_;  // a '[' sequence still waiting for its ']'
  std::string openKey_;
};

// "[a, b, c]" as exactly `count` finite numbers, or why not.
std::optional<std::vector<double>> numberList(std::string_view text, std::size_t count,
                                              std::string& why) {
  text = trim(text);
  if (text.size() < 2 || text.front() != '[' || text.back() != ']') {
    why = "expected [" + std::to_string(count) + " numbers], got " + excerpt(text);
    return std::nullopt;
  }
  std::vector<double> numbers;
  for (const std::string_view field : splitFields(text.substr(1, text.size() - 2))) {
    const std::optional<double> v = parseDouble(field);
    if (!v) {
      why = excerpt(field) + " is not a finite number";
      return std::nullopt;
    }
    numbers.push_back(*v);
  }
  if (numbers.size() != count) {
    why = "expected " + std::to_string(count) + " numbers, got " + std::to_string(numbers.size());
    return std::nullopt;
  }
  return numbers;
}

struct YamlFile {
  const YamlMap& map;
  const std::string& path;
  std::vector<std::string>& problems;

  const YamlValue* find(const std::string& key) const {
    const auto it = map.find(key);
    return it == map.end() ? nullptr : &it->second;
  }
  void problem(const YamlValue& v, const std::string& key, const std::string& what) const {
    problems.push_back(at(path, v.line) + ": " + key + ": " + what);
  }
};

// EuRoC prints about 12 digits, so a true rotation is orthonormal to about 1e-11.
bool isRotation(const cv::Matx33d& R) {
  constexpr double kTolerance = 1e-6;
  return cv::norm(R.t() * R - cv::Matx33d::eye()) <= kTolerance && cv::determinant(R) > 0;
}

// T_BS's rotation; the identity (with a problem) unless it is a proper rotation.
cv::Matx33d rotationBS(const YamlFile& yaml) {
  const YamlValue* data = yaml.find("T_BS.data");
  if (!data) return cv::Matx33d::eye();
  for (const char* dim : {"T_BS.rows", "T_BS.cols"}) {
    const YamlValue* v = yaml.find(dim);
    if (v && v->text != "4") {
      yaml.problem(*v, dim, "expected 4, got " + excerpt(v->text) + "; identity T_BS used");
      return cv::Matx33d::eye();
    }
  }
  std::string why;
  const std::optional<std::vector<double>> m = numberList(data->text, 16, why);
  if (!m) {
    yaml.problem(*data, "T_BS.data", why + "; identity T_BS used");
    return cv::Matx33d::eye();
  }
  const cv::Matx33d R((*m)[0], (*m)[1], (*m)[2], (*m)[4], (*m)[5], (*m)[6], (*m)[8], (*m)[9],
                      (*m)[10]);
  if (!isRotation(R)) {
    yaml.problem(*data, "T_BS.data", "rotation part is not a rotation; identity T_BS used");
    return cv::Matx33d::eye();
  }
  return R;
}

// microsnap_origin_ns and microsnap_start_wxyz: both or neither; a bad one is
// ignored with a problem (the replay then starts from the identity).
void readStreamOrigin(const YamlFile& yaml, CameraInfo& camera) {
  const YamlValue* origin = yaml.find("microsnap_origin_ns");
  const YamlValue* start = yaml.find("microsnap_start_wxyz");
  if (!origin && !start) return;
  if (!origin || !start) {
    const YamlValue& v = origin ? *origin : *start;
    yaml.problem(v, origin ? "microsnap_origin_ns" : "microsnap_start_wxyz",
                 "needs its partner key; ignored");
    return;
  }
  std::string why;
  const std::optional<std::int64_t> t = parseTimestamp(origin->text, why);
  if (!t) {
    yaml.problem(*origin, "microsnap_origin_ns", why + "; ignored");
    return;
  }
  const std::optional<std::vector<double>> q = numberList(start->text, 4, why);
  if (!q) {
    yaml.problem(*start, "microsnap_start_wxyz", why + "; ignored");
    return;
  }
  const double norm =
      std::sqrt((*q)[0] * (*q)[0] + (*q)[1] * (*q)[1] + (*q)[2] * (*q)[2] + (*q)[3] * (*q)[3]);
  if (std::abs(norm - 1.0) > 1e-6) {
    yaml.problem(*start, "microsnap_start_wxyz", "is not a unit quaternion; ignored");
    return;
  }
  camera.origin_ns = *t;
  camera.originLine = origin->line;
  camera.start = {(*q)[0], (*q)[1], (*q)[2], (*q)[3]};
}

// rate_hz, bounded by what such a sensor can stream (1e300 Hz once made replay spin).
double rateHz(const YamlFile& yaml, double max_hz) {
  const YamlValue* v = yaml.find("rate_hz");
  if (!v) return 0;
  const std::optional<double> rate = parseDouble(v->text);
  if (!rate || *rate <= 0 || *rate > max_hz) {
    yaml.problem(*v, "rate_hz",
                 excerpt(v->text) + " is not a rate in (0, " + seconds(max_hz) + "] Hz; ignored");
    return 0;
  }
  return *rate;
}

// A value the camera cannot do without: missing or bad ones make the recording unusable.
std::vector<double> requiredList(const YamlFile& yaml, const std::string& key, std::size_t count,
                                 const char* form) {
  const YamlValue* v = yaml.find(key);
  if (!v) throw RecordingError(yaml.path + ": no '" + key + ": " + form + "'");
  std::string why;
  const std::optional<std::vector<double>> list = numberList(v->text, count, why);
  if (!list) throw RecordingError(at(yaml.path, v->line) + ": " + key + ": " + why);
  return *list;
}

void readResolution(const YamlFile& yaml, CameraInfo& camera) {
  const std::vector<double> wh = requiredList(yaml, "resolution", 2, "[width, height]");
  constexpr double kMaxSide_px = net::kMaxImageSide_px;
  for (const double side : wh) {
    if (side < 1 || side > kMaxSide_px || side != std::floor(side)) {
      const YamlValue& v = *yaml.find("resolution");
      throw RecordingError(at(yaml.path, v.line) + ": resolution " + excerpt(v.text) +
                           " is not two whole numbers in 1.." +
                           std::to_string(static_cast<int>(kMaxSide_px)));
    }
  }
  camera.width = static_cast<int>(wh[0]);
  camera.height = static_cast<int>(wh[1]);
}

void readIntrinsics(const YamlFile& yaml, CameraInfo& camera) {
  if (const YamlValue* model = yaml.find("camera_model"); model && model->text != "pinhole") {
    throw RecordingError(at(yaml.path, model->line) + ": camera_model " + excerpt(model->text) +
                         " is not supported (pinhole only)");
  }
  const std::vector<double> k = requiredList(yaml, "intrinsics", 4, "[fu, fv, cu, cv]");
  if (const std::string why =
          net::cameraProblem(camera.width, camera.height, k[0], k[1], k[2], k[3]);
      !why.empty()) {
    throw RecordingError(at(yaml.path, yaml.find("intrinsics")->line) + ": intrinsics: " + why);
  }
  camera.fx = k[0];
  camera.fy = k[1];
  camera.cx = k[2];
  camera.cy = k[3];
}

void readDistortion(const YamlFile& yaml, CameraInfo& camera) {
  const YamlValue* model = yaml.find("distortion_model");
  if (!model || model->text == "none") return;
  if (model->text != "radial-tangential" && model->text != "radtan") {
    yaml.problem(*model, "distortion_model", excerpt(model->text) + " is not supported; ignored");
    return;
  }
  const YamlValue* coefficients = yaml.find("distortion_coefficients");
  std::string why = "missing";
  const std::optional<std::vector<double>> d =
      coefficients ? numberList(coefficients->text, 4, why) : std::nullopt;
  if (!d) {
    yaml.problem(coefficients ? *coefficients : *model, "distortion_coefficients",
                 why + "; distortion ignored");
    return;
  }
  std::array<double, 4> k{};
  std::copy(d->begin(), d->end(), k.begin());
  if (const std::string bad = net::cameraProblem(camera.width, camera.height, camera.fx, camera.fy,
                                                 camera.cx, camera.cy, &k);
      !bad.empty()) {
    // No lens has such coefficients; undistorting by them would make a different picture.
    throw RecordingError(at(yaml.path, coefficients->line) + ": distortion_coefficients: " + bad);
  }
  camera.radtan = true;
  camera.distortion = k;
}

// ---------------------------------------------------------------- files

// What a recording's files may weigh: text far larger than any sequence's, an
// image far larger than a 4096x4096 PNG.
constexpr std::size_t kMaxCsvBytes = std::size_t{1} << 30;
constexpr std::size_t kMaxYamlBytes = std::size_t{1} << 20;
constexpr std::size_t kMaxImageBytes = std::size_t{64} << 20;

std::string systemError(const std::string& path, const char* what) {
  return path + ": " + what + ": " + std::strerror(errno);
}

// Written under a temporary name and renamed into place, so a reader never sees half a file.
void writeFileAtomically(const fs::path& path, std::span<const std::uint8_t> bytes) {
  const fs::path tmp = path.parent_path() / ("." + path.filename().string() + ".tmp");
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw RecordingError(systemError(tmp.string(), "cannot create"));
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !written) {
    throw RecordingError(systemError(tmp.string(), "cannot write"));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw RecordingError(systemError(path.string(), "cannot rename into place"));
  }
}

void writeTextAtomically(const fs::path& path, const std::string& text) {
  writeFileAtomically(path, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

std::string fullPrecision(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string yamlList(std::initializer_list<double> values) {
  std::string out = "[";
  for (const double v : values) out += (out.size() > 1 ? ", " : "") + fullPrecision(v);
  return out + "]";
}

std::string transformYaml(const cv::Matx33d& R) {
  std::string out =
      "# Sensor extrinsics wrt. the body-frame (rotation only; no translation).\n"
      "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 3; ++r) {
    out += (r ? ",\n         " : "") + fullPrecision(R(r, 0)) + ", " + fullPrecision(R(r, 1)) +
           ", " + fullPrecision(R(r, 2)) + ", 0.0";
  }
  return out + ",\n         0.0, 0.0, 0.0, 1.0]\n";
}

std::string cameraYaml(const CameraInfo& c) {
  std::string out = "%YAML:1.0\nsensor_type: camera\ncomment: microsnap recording\n\n" +
                    transformYaml(c.R_BS) + "\n";
  if (c.rate_hz > 0) out += "rate_hz: " + fullPrecision(c.rate_hz) + "\n";
  out += "resolution: [" + std::to_string(c.width) + ", " + std::to_string(c.height) + "]\n";
  out += "camera_model: pinhole\nintrinsics: " + yamlList({c.fx, c.fy, c.cx, c.cy}) +
         " #fu, fv, cu, cv\n";
  if (c.origin_ns) {
    out += "microsnap_origin_ns: " + std::to_string(*c.origin_ns) + "\n";
    out += "microsnap_start_wxyz: " + yamlList({c.start[0], c.start[1], c.start[2], c.start[3]}) +
           "\n";
  }
  if (!c.radtan) return out + "distortion_model: none\n";
  const auto& d = c.distortion;
  return out + "distortion_model: radial-tangential\ndistortion_coefficients: " +
         yamlList({d[0], d[1], d[2], d[3]}) + "\n";
}

std::string imuYaml(double rate_hz, const cv::Matx33d& R_BS) {
  return "%YAML:1.0\nsensor_type: imu\ncomment: microsnap recording (gyro only)\n\n" +
         transformYaml(R_BS) + "rate_hz: " + fullPrecision(rate_hz) + "\n";
}

void checkCamera(const CameraInfo& c) {
  const bool finite = std::isfinite(c.fx) && std::isfinite(c.fy) && std::isfinite(c.cx) &&
                      std::isfinite(c.cy) && std::isfinite(c.rate_hz);
  if (c.width < 1 || c.height < 1 || !finite || c.fx <= 0 || c.fy <= 0 || c.rate_hz < 0 ||
      !isRotation(c.R_BS)) {
    // Refused here rather than written: the reader would refuse or ignore them later.
    throw std::invalid_argument(
        "RecordingWriter: camera needs a size, positive focal lengths, a rate >= 0 and a "
        "rotation R_BS");
  }
}

bool plainExtension(std::string_view ext) {
  return !ext.empty() && ext.size() <= 8 && std::all_of(ext.begin(), ext.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c));
  });
}

void checkTimestamp(const char* what, std::int64_t t_ns, std::int64_t last_ns) {
  if (t_ns <= 0 || t_ns <= last_ns) {
    throw std::invalid_argument(std::string("RecordingWriter: ") + what + " timestamp " +
                                std::to_string(t_ns) + " must be positive and after " +
                                std::to_string(last_ns));
  }
}

// Makes what was written survive a power cut too, not only a killed process.
bool fsyncPath(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  return synced;
}

}  // namespace

// ---------------------------------------------------------------- parsers

std::vector<FrameEntry> parseCameraCsv(std::string_view text, const std::string& path,
                                       std::vector<std::string>& problems) {
  const fs::path dataDir = fs::path(path).parent_path() / "data";
  std::vector<FrameEntry> frames;
  forEachRow(text, path, kCameraHeader, {2}, problems, [&](const auto& fields, int line) {
    std::string why;
    if (std::optional<FrameEntry> f = cameraRow(fields, dataDir, why)) {
      f->line = line;
      frames.push_back(std::move(*f));
    } else {
      problems.push_back(at(path, line) + ": " + why + "; line skipped");
    }
  });
  return timeline(std::move(frames), path, problems);
}

std::vector<GyroEntry> parseImuCsv(std::string_view text, const std::string& path,
                                   std::vector<std::string>& problems) {
  std::vector<GyroEntry> gyro;
  forEachRow(text, path, kImuHeader, {4, 7}, problems, [&](const auto& fields, int line) {
    std::string why;
    if (std::optional<GyroEntry> g = imuRow(fields, why)) {
      g->line = line;
      gyro.push_back(*g);
    } else {
      problems.push_back(at(path, line) + ": " + why + "; line skipped");
    }
  });
  return timeline(std::move(gyro), path, problems);
}

CameraInfo parseCameraYaml(std::string_view text, const std::string& path,
                           std::vector<std::string>& problems) {
  const YamlMap map = YamlReader(path, problems).read(text);
  const YamlFile yaml{map, path, problems};
  CameraInfo camera;
  readResolution(yaml, camera);
  readIntrinsics(yaml, camera);
  readDistortion(yaml, camera);
  camera.rate_hz = rateHz(yaml, net::kMaxFrameRate_hz);
  camera.R_BS = rotationBS(yaml);
  readStreamOrigin(yaml, camera);
  return camera;
}

ImuInfo parseImuYaml(std::string_view text, const std::string& path,
                     std::vector<std::string>& problems) {
  const YamlMap map = YamlReader(path, problems).read(text);
  const YamlFile yaml{map, path, problems};
  return ImuInfo{rateHz(yaml, net::kMaxGyroRate_hz), rotationBS(yaml)};
}

cv::Matx33d imuToCamera(const cv::Matx33d& R_BS_cam, const cv::Matx33d& R_BS_imu) {
  if (R_BS_cam == R_BS_imu) return cv::Matx33d::eye();
  return R_BS_cam.t() * R_BS_imu;
}

// ---------------------------------------------------------------- Recording

Recording Recording::open(const std::string& dir) {
  const fs::path base = fs::absolute(dir).lexically_normal();
  std::error_code ec;
  fs::path root = base;
  if (!fs::exists(base / "cam0" / "data.csv", ec) && fs::exists(base / "mav0" / "cam0", ec)) {
    root = base / "mav0";
  }
  Recording recording;
  recording.root_ = root.string();
  recording.readCamera((root / "cam0").string());
  recording.readImu((root / "imu0").string());
  return recording;
}

void Recording::readCamera(const std::string& cam0) {
  const std::string yamlPath = cam0 + "/sensor.yaml";
  const std::string csvPath = cam0 + "/data.csv";
  const net::FileRead csv = net::readRegularFile(csvPath, kMaxCsvBytes);
  if (!csv.bytes) throw RecordingError(csvPath + ": " + csv.why);
  const net::FileRead yaml = net::readRegularFile(yamlPath, kMaxYamlBytes);
  if (!yaml.bytes) {
    throw RecordingError(yamlPath + ": " + yaml.why + " (it holds the camera's intrinsics)");
  }
  camera_ = parseCameraYaml(*yaml.bytes, yamlPath, problems_);
  for (FrameEntry& f : parseCameraCsv(*csv.bytes, csvPath, problems_)) {
    std::error_code ec;
    if (fs::is_regular_file(f.file, ec)) {
      frames_.push_back(std::move(f));
    } else {
      problems_.push_back(at(csvPath, f.line) + ": image " + excerpt(f.file, 300) +
                          " is missing or not a file; line skipped");
    }
  }
  if (frames_.empty()) problems_.push_back(csvPath + ": no frames to replay");
  if (camera_.origin_ns && !frames_.empty() &&
      !(near(*camera_.origin_ns, frames_.front().t_ns) &&
        near(*camera_.origin_ns, frames_.back().t_ns))) {
    // INT64_MAX once left every gyro reading "before the origin": a still camera, silently.
    problems_.push_back(at(yamlPath, camera_.originLine) + ": microsnap_origin_ns " +
                        std::to_string(*camera_.origin_ns) +
                        " is more than a day from the recording's frames; ignored (the replay "
                        "starts at the identity with the first frame)");
    camera_.origin_ns.reset();
    camera_.start = {1, 0, 0, 0};
  }
}

void Recording::readImu(const std::string& imu0) {
  const std::string csvPath = imu0 + "/data.csv";
  const std::string yamlPath = imu0 + "/sensor.yaml";
  std::error_code ec;
  if (!fs::exists(csvPath, ec)) {
    notes_.push_back(csvPath + ": absent; the recording has no gyro");
    return;
  }
  const net::FileRead csv = net::readRegularFile(csvPath, kMaxCsvBytes);
  if (!csv.bytes) {
    problems_.push_back(csvPath + ": " + csv.why + "; no gyro");
    return;
  }
  ImuInfo imu;
  if (const net::FileRead yaml = net::readRegularFile(yamlPath, kMaxYamlBytes); yaml.bytes) {
    imu = parseImuYaml(*yaml.bytes, yamlPath, problems_);
  } else if (yaml.refusal == net::FileRefusal::Missing) {
    notes_.push_back(yamlPath + ": missing; IMU assumed aligned with the body (identity T_BS)");
  } else {
    problems_.push_back(yamlPath + ": " + yaml.why +
                        "; IMU assumed aligned with the body (identity T_BS)");
  }
  try {
    gyro_ = parseImuCsv(*csv.bytes, csvPath, problems_);
  } catch (const RecordingError& e) {
    problems_.push_back(std::string(e.what()) + "; no gyro");  // the frames remain replayable
    return;
  }
  const cv::Matx33d R = imuToCamera(camera_.R_BS, imu.R_BS);
  if (R != cv::Matx33d::eye()) {  // skipped for the identity: keeps even -0.0 bit-exact
    Eigen::Matrix3d R_CI;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_CI(r, c) = R(r, c);
    }
    for (GyroEntry& g : gyro_) g.rate_rad_s = R_CI * g.rate_rad_s;
  }
  gyroRate_hz_ = imu.rate_hz;
  if (gyroRate_hz_ == 0 && gyro_.size() > 1) {
    const double mean_hz = 1e9 * static_cast<double>(gyro_.size() - 1) /
                           static_cast<double>(gyro_.back().t_ns - gyro_.front().t_ns);
    if (net::rateProblem(mean_hz, net::kMaxGyroRate_hz).empty()) {
      gyroRate_hz_ = mean_hz;
    } else {
      problems_.push_back(csvPath + ": readings come at " + seconds(mean_hz) +
                          " Hz on average, which no gyroscope streams; no gyro");
      gyro_.clear();
    }
  }
}

std::optional<std::vector<std::uint8_t>> Recording::readFrame(std::size_t i,
                                                              std::string* error) const {
  if (i >= frames_.size()) {
    if (error) {
      *error = root_ + ": frame " + std::to_string(i) + " out of range (" +
               std::to_string(frames_.size()) + " frames)";
    }
    return std::nullopt;
  }
  const net::FileRead image = net::readRegularFile(frames_[i].file, kMaxImageBytes);
  if (!image.bytes) {
    if (error) *error = frames_[i].file + ": " + image.why;
    return std::nullopt;
  }
  return std::vector<std::uint8_t>(image.bytes->begin(), image.bytes->end());
}

// ---------------------------------------------------------------- RecordingWriter

void RecordingWriter::FileCloser::operator()(std::FILE* f) const {
  std::fclose(f);
}

RecordingWriter::RecordingWriter(const std::string& dir, const CameraInfo& camera,
                                 double gyroRate_hz) {
  checkCamera(camera);
  if (!(gyroRate_hz >= 0) || !std::isfinite(gyroRate_hz)) {
    throw std::invalid_argument("RecordingWriter: gyro rate must be a number >= 0");
  }
  const fs::path root(dir);
  for (const fs::path& existing :
       {root / "cam0" / "data.csv", root / "mav0" / "cam0" / "data.csv"}) {
    std::error_code ec;
    if (fs::exists(existing, ec) || ec) {
      throw RecordingError(existing.string() + ": a recording is already here; not overwriting it");
    }
  }
  hasGyro_ = gyroRate_hz > 0;
  cam0_ = (root / "cam0").string();
  camCsvPath_ = cam0_ + "/data.csv";
  std::error_code ec;
  fs::create_directories(root / "cam0" / "data", ec);
  if (hasGyro_) fs::create_directories(root / "imu0", ec);
  if (ec) throw RecordingError(dir + ": cannot create folders: " + ec.message());
  writeTextAtomically(root / "cam0" / "sensor.yaml", cameraYaml(camera));
  if (hasGyro_) {
    writeTextAtomically(root / "imu0" / "sensor.yaml", imuYaml(gyroRate_hz, camera.R_BS));
  }
  camCsv_ = createCsv(camCsvPath_, kCameraHeader);
  if (hasGyro_) {
    imuCsvPath_ = (root / "imu0" / "data.csv").string();
    imuCsv_ = createCsv(imuCsvPath_, kImuHeader);
  }
}

RecordingWriter::~RecordingWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // A destructor must not throw; whoever needs to know calls close() first.
  }
}

RecordingWriter::File RecordingWriter::createCsv(const std::string& path, const char* header) {
  // "x": exclusive, so a recording that appeared since the check is not truncated either.
  File file(std::fopen(path.c_str(), "wx"));
  if (!file) throw RecordingError(systemError(path, "cannot create"));
  appendRow(file, path, (std::string(header) + "\n").c_str());
  return file;
}

void RecordingWriter::appendRow(const File& file, const std::string& path, const char* row) {
  if (std::fputs(row, file.get()) < 0 || std::fflush(file.get()) != 0) {
    throw RecordingError(systemError(path, "cannot write"));
  }
}

void RecordingWriter::addFrame(std::int64_t t_ns, std::span<const std::uint8_t> bytes,
                               std::string_view extension) {
  if (closed_) throw std::logic_error("RecordingWriter::addFrame after close()");
  checkTimestamp("frame", t_ns, lastFrame_ns_);
  if (!plainExtension(extension)) {
    throw std::invalid_argument("RecordingWriter: extension " + excerpt(extension) +
                                " is not 1..8 letters or digits");
  }
  const std::string name = std::to_string(t_ns) + "." + std::string(extension);
  // The image first: a row is only ever written for an image that is complete on disk.
  writeFileAtomically(fs::path(cam0_) / "data" / name, bytes);
  appendRow(camCsv_, camCsvPath_, (std::to_string(t_ns) + "," + name + "\n").c_str());
  lastFrame_ns_ = t_ns;
  ++framesWritten_;
}

void RecordingWriter::addGyro(std::int64_t t_ns, const Eigen::Vector3d& rate_rad_s) {
  if (closed_) throw std::logic_error("RecordingWriter::addGyro after close()");
  if (!hasGyro_) throw std::logic_error("RecordingWriter::addGyro: opened with no gyro (rate 0)");
  checkTimestamp("gyro", t_ns, lastGyro_ns_);
  if (!rate_rad_s.allFinite()) {
    throw std::invalid_argument("RecordingWriter: gyro rate at " + std::to_string(t_ns) +
                                " is not finite");
  }
  const std::string row = std::to_string(t_ns) + "," + fullPrecision(rate_rad_s.x()) + "," +
                          fullPrecision(rate_rad_s.y()) + "," + fullPrecision(rate_rad_s.z()) +
                          ",0,0,0\n";
  appendRow(imuCsv_, imuCsvPath_, row.c_str());
  lastGyro_ns_ = t_ns;
  ++gyroWritten_;
}

void RecordingWriter::close() {
  if (closed_) return;
  closed_ = true;
  std::string failure;
  const auto finish = [&](File& file, const std::string& path) {
    if (!file) return;
    const bool synced = std::fflush(file.get()) == 0 && ::fsync(::fileno(file.get())) == 0;
    const bool closed = std::fclose(file.release()) == 0;
    if ((!synced || !closed) && failure.empty()) failure = systemError(path, "cannot sync");
  };
  finish(camCsv_, camCsvPath_);
  finish(imuCsv_, imuCsvPath_);
  // The renamed images' directory entries, so their rows never point at nothing after a crash.
  if (!fsyncPath(fs::path(cam0_) / "data") && failure.empty()) {
    failure = systemError(cam0_ + "/data", "cannot sync");
  }
  if (!failure.empty()) throw RecordingError(failure);
}

}  // namespace microsnap::app
