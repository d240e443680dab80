#include "net/link_model.h"

#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace microsnap::net {

namespace {

constexpr std::size_t kMaxSpecBytes = 256;

[[noreturn]] void refuse(const std::string& what) {
  throw std::invalid_argument("link spec: " + what);
}

double number(std::string_view key, std::string_view text) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    refuse(std::string(key) + " expects a finite number, got '" + std::string(text) + "'");
  }
  return v;
}

// "5%" or "0.05", in [0, max].
double fraction(std::string_view key, std::string_view text, double max) {
  const bool percent = !text.empty() && text.back() == '%';
  const double v = number(key, percent ? text.substr(0, text.size() - 1) : text) /
                   (percent ? 100.0 : 1.0);
  if (v < 0 || v > max) {
    std::ostringstream m;
    m << key << " must be in 0.." << max * 100 << "%, got '" << text << "'";
    refuse(m.str());
  }
  return v;
}

// "20ms" or "20", in [0, kMaxDelay_ms].
double milliseconds(std::string_view key, std::string_view text) {
  const bool unit = text.size() >= 2 && text.substr(text.size() - 2) == "ms";
  const double v = number(key, unit ? text.substr(0, text.size() - 2) : text);
  if (v < 0 || v > LinkSpec::kMaxDelay_ms) {
    std::ostringstream m;
    m << key << " must be in 0.." << LinkSpec::kMaxDelay_ms << " ms, got '" << text << "'";
    refuse(m.str());
  }
  return v;
}

void check(const LinkSpec& s) {
  auto within = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!within(s.loss, 0, LinkSpec::kMaxLoss)) refuse("loss out of range");
  if (!within(s.burst, 1, LinkSpec::kMaxBurst)) refuse("burst must be in 1..1000 datagrams");
  if (!within(s.delay_ms, 0, LinkSpec::kMaxDelay_ms) ||
      !within(s.jitter_ms, 0, LinkSpec::kMaxDelay_ms) ||
      !within(s.reorderDelay_ms, 0, LinkSpec::kMaxDelay_ms)) {
    refuse("a delay out of range");
  }
  if (!within(s.duplicate, 0, 1) || !within(s.reorder, 0, 1)) refuse("dup or reorder out of range");
  // A mean burst b at loss p needs p(good->bad) = p / (b (1 - p)) <= 1.
  if (s.loss > 0 && s.loss / (s.burst * (1 - s.loss)) > 1) {
    std::ostringstream m;
    m << "loss " << s.loss * 100 << "% cannot come in bursts as short as " << s.burst
      << " datagrams on average";
    refuse(m.str());
  }
}

}  // namespace

LinkSpec LinkSpec::parse(std::string_view text) {
  if (text.size() > kMaxSpecBytes) refuse("longer than " + std::to_string(kMaxSpecBytes) + " bytes");
  LinkSpec s;
  if (text == "none") return s;
  if (text.empty()) refuse("empty (say 'none' for a perfect link)");
  std::set<std::string> seen;
  while (!text.empty()) {
    const std::size_t comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    text = comma == std::string_view::npos ? std::string_view() : text.substr(comma + 1);
    if (comma != std::string_view::npos && text.empty()) refuse("a trailing comma");
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      std::string what = "'";
      what.append(item).append("' is not KEY=VALUE");
      refuse(what);
    }
    const std::string key(item.substr(0, eq));
    const std::string_view value = item.substr(eq + 1);
    if (!seen.insert(key).second) refuse(key + " is given twice");
    if (key == "loss") {
      s.loss = fraction(key, value, kMaxLoss);
    } else if (key == "burst") {
      s.burst = number(key, value);
      if (s.burst < 1 || s.burst > kMaxBurst) {
        refuse("burst must be in 1..1000 datagrams, got '" + std::string(value) + "'");
      }
    } else if (key == "delay") {
      s.delay_ms = milliseconds(key, value);
    } else if (key == "jitter") {
      s.jitter_ms = milliseconds(key, value);
    } else if (key == "dup") {
      s.duplicate = fraction(key, value, 1);
    } else if (key == "reorder") {
      s.reorder = fraction(key, value, 1);
    } else if (key == "reorder-delay") {
      s.reorderDelay_ms = milliseconds(key, value);
    } else if (key == "seed") {
      std::uint32_t seed = 0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), seed);
      if (value.empty() || ec != std::errc() || end != value.data() + value.size()) {
        refuse("seed expects a whole number in 0..4294967295, got '" + std::string(value) + "'");
      }
      s.seed = seed;
    } else {
      refuse("unknown key '" + key +
             "' (expected loss, burst, delay, jitter, dup, reorder, reorder-delay or seed)");
    }
  }
  check(s);
  return s;
}

std::string LinkSpec::toString() const {
  std::ostringstream o;
  o << "loss=" << loss * 100 << "%,burst=" << burst << ",delay=" << delay_ms
    << "ms,jitter=" << jitter_ms << "ms,dup=" << duplicate * 100 << "%,reorder=" << reorder * 100
    << "%,reorder-delay=" << reorderDelay_ms << "ms,seed=" << seed;
  return o.str();
}

LinkModel::LinkModel(const LinkSpec& spec) : spec_(spec), rng_(spec.seed) {
  check(spec);
  // Stationary share of the bad state = loss; mean stay in it = burst.
  badToGood_ = 1.0 / spec.burst;
  goodToBad_ = spec.loss >= 1 ? 1.0 : spec.loss / (spec.burst * (1 - spec.loss));
}

double LinkModel::delay() {
  double d = spec_.delay_ms;
  if (spec_.jitter_ms > 0) d += std::uniform_real_distribution<double>(0, spec_.jitter_ms)(rng_);
  return d;
}

std::vector<double> LinkModel::next() {
  ++counts_.datagrams;
  std::uniform_real_distribution<double> u(0, 1);
  // Every draw is made whatever the outcome, so one setting's fates do not
  // shift another's sequence.
  const double step = u(rng_), dup = u(rng_), reorder = u(rng_);
  if (spec_.burst <= 1) {
    bad_ = step < spec_.loss;  // independent losses
  } else {
    bad_ = bad_ ? step >= badToGood_ : step < goodToBad_;
  }
  if (bad_) {
    if (!lastLost_) ++counts_.bursts;
    lastLost_ = true;
    ++counts_.lost;
    return {};
  }
  lastLost_ = false;
  std::vector<double> out{delay()};
  if (reorder < spec_.reorder) {
    out[0] += spec_.reorderDelay_ms;
    ++counts_.reordered;
  }
  if (dup < spec_.duplicate) {
    out.push_back(delay());
    ++counts_.duplicated;
  }
  return out;
}

}  // namespace microsnap::net
