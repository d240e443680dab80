// A sensor.yaml's YAML through yaml-cpp: the text bounded first, then parsed, then its keys.
#include "app/recording/yaml_reader.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cstring>
#include <optional>
#include <sstream>

#include "app/recording/internal.h"
#include "app/recording/recording.h"

namespace microsnap::app::recording_detail {
namespace {

// yaml-cpp 0.7.0 parses what it is given, but not at any cost, so the text is looked over first
// (guardYaml): a flow collection that could be a key keeps every token it scans until its end
// (1 MB of '[' took 236 MB), and each value of its tree costs some 200 bytes. Nesting is bounded
// by yaml-cpp itself: its DepthGuard throws at 500 levels, which the stack holds (tested under
// ASan with as many levels as the token bound lets through).
constexpr int kMaxYamlTokens = 10'000;  // counted as guardYaml does, EuRoC's cam0 file has 67

// A control byte: YAML allows none but tab and the line ends, and yaml-cpp misreads some (0x04 is
// its end-of-input mark).
bool controlByte(unsigned char c) {
  return (c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f;
}

// Refuses text that is too large, holds a control byte or more than kMaxYamlTokens tokens. The
// tokens are counted from above: every line with content and every indicator outside a comment
// (an indicator in a quoted or block scalar counts too, which only errs on the safe side).
void guardYaml(std::string_view text, const std::string& path) {
  if (text.size() > kMaxYamlBytes) {
    throw RecordingError(path + ": " + std::to_string(text.size()) + " bytes, more than the " +
                         std::to_string(kMaxYamlBytes) + " a sensor.yaml may have");
  }
  int line = 1;
  int tokens = 0;
  bool content = false;  // on this line, so far
  bool comment = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      tokens += content;
      ++line;
      content = comment = false;
    } else if (controlByte(c)) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", c);
      throw RecordingError(at(path, line) + ": byte " + hex + " is not text; not read");
    } else if (comment) {
      continue;
    } else if (c == '#' &&
               (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t' || text[i - 1] == '\n')) {
      comment = true;
    } else if (c != ' ' && c != '\t' && c != '\r') {
      content = true;
      tokens += std::strchr(",[]{}:?-*&!|>'\"", c) != nullptr;
    }
    if (tokens > kMaxYamlTokens) {
      throw RecordingError(at(path, line) + ": more than " + std::to_string(kMaxYamlTokens) +
                           " YAML tokens by this line, where a sensor file has a hundred or so; "
                           "not read");
    }
  }
}

// A line without its comment ('#' at the start or after a blank, outside quoted scalars) and its
// '[' less its ']' outside them. A quote opens a scalar only where a value starts, so "cam0's"
// in plain text is just a letter.
struct LineScan {
  std::string_view content;
  int brackets = 0;
};

LineScan scanLine(std::string_view line) {
  LineScan scan{line, 0};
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
      scan.content = line.substr(0, i);
      return scan;
    } else {
      scan.brackets += (c == '[') - (c == ']');
    }
  }
  return scan;
}

// The text with its unclosed '[' sequences blanked out, each named by a problem, so that such a
// slip costs its own key, as it did with the flat reader this replaced, and not the whole file
// (yaml-cpp, which cannot tell where the sequence should have ended, refuses it all). A sequence is
// unclosed when a line at the left margin names a key before its ']' (or the text ends); its lines
// are blanked, so the keys after it keep their line numbers.
std::string closeOpenSequences(std::string_view text, const std::string& path,
                               std::vector<std::string>& problems) {
  struct Open {
    std::size_t from;  // where its line starts
    int line;
    std::string key;  // "parent.key" for a nested key, as in messages
    int depth;
  };
  std::optional<Open> open;
  std::vector<std::pair<std::size_t, std::size_t>> blanked;  // [from, to) of the text
  const auto giveUp = [&](std::size_t to, const std::string& where) {
    problems.push_back(at(path, open->line) + ": '[' is not closed" + where + "; " +
                       excerpt(open->key) + " ignored");
    blanked.emplace_back(open->from, to);
    open.reset();
  };
  std::string parent;  // the top-level key whose nested keys follow, if any
  int number = 0;
  for (std::size_t from = 0; from < text.size();) {
    const std::size_t eol = std::min(text.find('\n', from), text.size());
    const LineScan line = scanLine(text.substr(from, eol - from));
    ++number;
    const std::string_view content = trim(line.content);
    const std::size_t indent = line.content.find_first_not_of(" \t");
    if (open && indent == 0 && content.find(':') != std::string_view::npos) {
      giveUp(from, " before line " + std::to_string(number));
    }
    if (open) {
      open->depth += line.brackets;
      if (open->depth <= 0) open.reset();
    } else if (std::size_t colon = content.find(": ");
               colon != 0 && (colon != std::string_view::npos || content.ends_with(':'))) {
      if (colon == std::string_view::npos) colon = content.size() - 1;
      const std::string_view key = trim(content.substr(0, colon));
      const std::string_view value = trim(content.substr(colon + 1));
      if (indent == 0) {
        const bool tagOnly = value.starts_with('!') && value.find(' ') == std::string_view::npos;
        parent = value.empty() || tagOnly ? std::string(key) : std::string();
      }
      const int depth = value.starts_with('[') ? scanLine(value).brackets : 0;
      if (depth > 0) {
        const std::string prefix = indent != 0 && !parent.empty() ? parent + "." : "";
        open = Open{from, number, prefix + std::string(key), depth};
      }
    }
    from = eol + 1;
  }
  if (open) giveUp(text.size(), "");
  std::string out(text);
  for (const auto& [from, to] : blanked) {
    for (std::size_t i = from; i < to; ++i) {
      if (out[i] != '\n') out[i] = ' ';
    }
  }
  return out;
}

// The first line with content that is not a directive, a document marker or a comment; 0 if none.
int firstContentLine(std::string_view text) {
  int number = 0;
  for (std::size_t from = 0; from < text.size();) {
    const std::size_t eol = std::min(text.find('\n', from), text.size());
    const std::string_view content = trim(scanLine(text.substr(from, eol - from)).content);
    ++number;
    if (!content.empty() && !content.starts_with('%') && content != "---" && content != "...") {
      return number;
    }
    from = eol + 1;
  }
  return 0;
}

std::string lineOf(const std::string& path, const YAML::Mark& mark) {
  return mark.line >= 0 ? at(path, mark.line + 1) : path;  // yaml-cpp counts lines from 0
}

// How many documents yaml-cpp finds, up to two, and where the second starts.
struct DocumentCounter : YAML::EventHandler {
  int documents = 0;
  YAML::Mark second = YAML::Mark::null_mark();

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents == 2) second = mark;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// The one document of the text, its top level a map (nullopt for an empty one), or RecordingError
// naming the file and, where yaml-cpp gives one, the line.
std::optional<YAML::Node> loadDocument(const std::string& text, const std::string& path) {
  YAML::Node top;
  DocumentCounter counter;
  try {
    top = YAML::Load(text);
    // Counted up to two, not loaded with YAML::LoadAll: on a line opening with ',' yaml-cpp 0.7.0
    // returns empty documents without end, and LoadAll collects them until memory runs out.
    std::istringstream in(text);
    YAML::Parser parser(in);
    while (counter.documents < 2 && parser.HandleNextDocument(counter)) {
    }
  } catch (const YAML::DeepRecursion& e) {
    throw RecordingError(lineOf(path, e.mark) + ": nested deeper than yaml-cpp reads (" +
                         std::to_string(e.depth()) + " levels); not read");
  } catch (const YAML::ParserException& e) {
    throw RecordingError(lineOf(path, e.mark) + ": not YAML: " + e.msg + " (column " +
                         std::to_string(e.mark.column + 1) + ")");
  } catch (const std::exception& e) {  // YAML::Exception, or an internal error of yaml-cpp's
    throw RecordingError(path + ": not read by yaml-cpp: " + e.what());
  }
  if (top.IsNull()) {
    // Also what yaml-cpp returns, without an exception, for some text it cannot parse.
    const int content = firstContentLine(text);
    if (!content) return std::nullopt;  // no text, only comments and directives: no keys
    throw RecordingError(at(path, content) +
                         ": no keys read (a null document, or text yaml-cpp could not parse)");
  }
  if (counter.documents > 1) {
    throw RecordingError(lineOf(path, counter.second) +
                         ": a second YAML document, where a sensor file holds one; not read");
  }
  if (top.IsMap()) return top;
  throw RecordingError(lineOf(path, top.Mark()) + ": " +
                       (top.IsSequence() ? "a list" : "a single value") +
                       " at the top, where a sensor file has keys; not read");
}

// A value for a message: a scalar's text, or a list or map written out in flow style, cut short
// (an alias can make a node its own child, so the length bounds the walk too).
void render(const YAML::Node& node, std::string& out, std::size_t limit) {
  if (out.size() > limit) return;
  if (node.IsScalar()) {
    out.append(node.Scalar(), 0, limit);
  } else if (node.IsSequence() || node.IsMap()) {
    out += node.IsMap() ? '{' : '[';
    bool first = true;
    for (const auto& item : node) {
      if (out.size() > limit) return;
      if (!first) out += ", ";
      first = false;
      if (node.IsMap()) {
        render(item.first, out, limit);
        out += ": ";
        render(item.second, out, limit);
      } else {
        render(item, out, limit);
      }
    }
    out += node.IsMap() ? '}' : ']';
  }
}

// A map's entries by key; of a repeated key the later is used, as the flat reader had it.
YamlMap entries(const YAML::Node& map, const std::string& prefix, const std::string& path,
                std::vector<std::string>& problems) {
  YamlMap out;
  for (const auto& entry : map) {
    const int line = entry.first.Mark().line + 1;
    if (!entry.first.IsScalar()) {
      problems.push_back(at(path, line) + ": key " + excerpt(valueText(entry.first)) +
                         " is not a name; ignored");
      continue;
    }
    const std::string key = prefix + entry.first.Scalar();
    if (out.count(key)) {
      problems.push_back(at(path, line) + ": " + excerpt(key) +
                         " repeated; the later value is used");
    }
    out[key] = YamlValue{entry.second, line};
  }
  return out;
}

}  // namespace

// The value as text: a scalar whole, anything else rendered for messages.
std::string valueText(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  std::string out;
  render(node, out, 64);
  return out;
}

YamlMap readYaml(std::string_view text, const std::string& path,
                 std::vector<std::string>& problems) {
  guardYaml(text, path);
  const std::optional<YAML::Node> top =
      loadDocument(closeOpenSequences(text, path, problems), path);
  if (!top) return {};
  YamlMap map = entries(*top, "", path, problems);
  YamlMap nested;
  for (const auto& [key, value] : map) {
    if (value.node.IsMap()) nested.merge(entries(value.node, key + ".", path, problems));
  }
  map.merge(nested);
  return map;
}

}  // namespace microsnap::app::recording_detail
