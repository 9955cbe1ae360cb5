#include "athletes/config/codec.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>

#include "athletes/config/yaml.hpp"

namespace athletes::config {
namespace {

std::string shown(const Node& n) {
  if (n.is_scalar()) return "'" + n.text() + "'";
  return std::string(n.kind_name());
}

const std::string& scalar_text(const Node& n, const std::string& path, std::string_view expected) {
  if (!n.is_scalar()) throw ConfigError(n.mark(), path, "expected " + std::string(expected) + ", got " + shown(n));
  return n.text();
}

bool parse_double(std::string_view s, double& out, bool& out_of_range) {
  out_of_range = false;
  if (s == ".inf" || s == ".Inf" || s == ".INF" || s == "+.inf") {
    out = HUGE_VAL;
    return true;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-.INF") {
    out = -HUGE_VAL;
    return true;
  }
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty() || s == "inf" || s == "nan" || s.find("nan") != std::string_view::npos) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  if (ec == std::errc::result_out_of_range && p == s.data() + s.size()) {
    // strtod tells overflow (HUGE_VAL: an error) from underflow (0: fine, it is just tiny).
    out = std::strtod(std::string(s).c_str(), nullptr);
    out_of_range = std::isinf(out);
    return true;
  }
  return ec == std::errc() && p == s.data() + s.size();
}

}  // namespace

std::string join_path(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string index_path(const std::string& path, std::size_t index) { return join_path(path, std::to_string(index)); }

bool decode_bool(const Node& n, const std::string& path) {
  const auto& t = scalar_text(n, path, "true or false");
  if (!n.quoted()) {
    if (t == "true" || t == "True" || t == "TRUE") return true;
    if (t == "false" || t == "False" || t == "FALSE") return false;
  }
  throw ConfigError(n.mark(), path, "expected true or false, got " + shown(n));
}

std::int64_t decode_int(const Node& n, const std::string& path, std::int64_t lo, std::int64_t hi,
                        std::string_view what) {
  const std::string expected = "an integer (" + std::string(what) + ")";
  const auto& t = scalar_text(n, path, expected);
  if (n.quoted()) throw ConfigError(n.mark(), path, "expected " + expected + ", got the string " + shown(n));
  std::string_view s = t;
  bool negative = false;
  if (!s.empty() && (s.front() == '+' || s.front() == '-')) {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  std::uint64_t magnitude = 0;
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  }
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), magnitude, base);
  const bool whole = !s.empty() && ec == std::errc() && p == s.data() + s.size();
  if (ec == std::errc::result_out_of_range)
    throw ConfigError(n.mark(), path, shown(n) + " is out of range for " + std::string(what));
  if (!whole) {
    // 1e6 and 50000.0 are fine for an integer field as long as they are whole numbers.
    double d = 0;
    bool oor = false;
    if (parse_double(t, d, oor) && std::isfinite(d) && !oor && std::floor(d) == d) {
      if (d < static_cast<double>(lo) || d > static_cast<double>(hi))
        throw ConfigError(n.mark(), path, shown(n) + " is out of range for " + std::string(what));
      return static_cast<std::int64_t>(d);
    }
    throw ConfigError(n.mark(), path, "expected " + expected + ", got " + shown(n));
  }
  const std::uint64_t limit = negative ? static_cast<std::uint64_t>(-(lo + 1)) + 1 : static_cast<std::uint64_t>(hi);
  if (magnitude > limit) throw ConfigError(n.mark(), path, shown(n) + " is out of range for " + std::string(what));
  return negative ? static_cast<std::int64_t>(0 - magnitude) : static_cast<std::int64_t>(magnitude);
}

std::uint64_t decode_uint(const Node& n, const std::string& path, std::uint64_t hi, std::string_view what) {
  const std::string expected = "a non-negative integer (" + std::string(what) + ")";
  const auto& t = scalar_text(n, path, expected);
  if (!t.empty() && t.front() == '-') {
    throw ConfigError(n.mark(), path, "expected " + expected + ", got " + shown(n));
  }
  if (n.quoted()) throw ConfigError(n.mark(), path, "expected " + expected + ", got the string " + shown(n));
  std::string_view s = t;
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  std::uint64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range || (ec == std::errc() && p == s.data() + s.size() && v > hi))
    throw ConfigError(n.mark(), path, shown(n) + " is out of range for " + std::string(what));
  if (ec != std::errc() || p != s.data() + s.size()) {
    double d = 0;
    bool oor = false;
    if (parse_double(t, d, oor) && std::isfinite(d) && !oor && std::floor(d) == d && d >= 0) {
      if (d > static_cast<double>(hi))
        throw ConfigError(n.mark(), path, shown(n) + " is out of range for " + std::string(what));
      return static_cast<std::uint64_t>(d);
    }
    throw ConfigError(n.mark(), path, "expected " + expected + ", got " + shown(n));
  }
  return v;
}

double decode_double(const Node& n, const std::string& path, double max_magnitude, std::string_view what) {
  const std::string expected = "a number (" + std::string(what) + ")";
  const auto& t = scalar_text(n, path, expected);
  if (n.quoted()) throw ConfigError(n.mark(), path, "expected " + expected + ", got the string " + shown(n));
  double d = 0;
  bool out_of_range = false;
  if (!parse_double(t, d, out_of_range)) {
    if (t.find("nan") != std::string::npos || t.find("NaN") != std::string::npos)
      throw ConfigError(n.mark(), path, "NaN is not a valid value");
    throw ConfigError(n.mark(), path, "expected " + expected + ", got " + shown(n));
  }
  if (out_of_range || (std::isfinite(d) && std::abs(d) > max_magnitude))
    throw ConfigError(n.mark(), path, shown(n) + " is out of range for " + std::string(what));
  return d;
}

std::string decode_string(const Node& n, const std::string& path) { return scalar_text(n, path, "a string"); }

std::size_t decode_enum(const Node& n, const std::string& path, const std::vector<std::string>& names) {
  const std::string expected = "one of {" + join(names) + "}";
  const auto& t = scalar_text(n, path, expected);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == t) return i;
  std::string hint = did_you_mean(t, names);
  throw ConfigError(n.mark(), path, "expected " + expected + ", got " + shown(n) + (hint.empty() ? "" : "; " + hint));
}

void fail_range(const Node& n, const std::string& path, const std::string& value, const std::string& lo,
                const std::string& hi) {
  throw ConfigError(n.mark(), path, "value " + value + " is out of range: expected a value in [" + lo + ", " + hi + "]");
}

void expect_map(const Node& n, const std::string& path, std::string_view what) {
  if (!n.is_map()) throw ConfigError(n.mark(), path, "expected " + std::string(what) + " (a mapping of keys), got " + shown(n));
}

void fail_unknown_key(const Node::Entry& e, const std::string& path, std::string_view owner,
                      const std::vector<std::string>& known) {
  std::string msg = "unknown key '" + e.key + "'";
  if (!owner.empty()) msg += " in " + std::string(owner);
  std::string hint = did_you_mean(e.key, known);
  if (!hint.empty()) msg += "; " + hint;
  msg += " (known keys: " + (known.empty() ? std::string("none") : join(known)) + ")";
  throw ConfigError(e.key_mark.source ? e.key_mark : e.value.mark(), join_path(path, e.key), msg);
}

void fail_retired_key(const Node::Entry& e, const std::string& path, const std::string& why) {
  throw ConfigError(e.key_mark.source ? e.key_mark : e.value.mark(), join_path(path, e.key), "'" + e.key + "' is not taken here: " + why);
}

void fail_missing_key(const Node& n, const std::string& path, std::string_view key) {
  throw ConfigError(n.mark(), join_path(path, key), "missing required key '" + std::string(key) + "'");
}

std::string format_double(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, p);
  // Keep floats recognisable as floats when printed: 1 -> 1.0
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string one_line_yaml(const Node& n) {
  if (n.is_null()) return "null";
  if (n.is_scalar()) return n.quoted() ? "\"" + n.text() + "\"" : n.text();
  std::string s = emit_yaml(n);
  while (!s.empty() && s.back() == '\n') s.pop_back();
  if (s.find('\n') != std::string::npos) {
    // Nested defaults: summarise instead of printing a block.
    if (n.is_map()) {
      if (const Node* t = n.find("type")) return "{type: " + t->text() + ", ...}";
      return "{...}";
    }
    return "[...]";
  }
  return s;
}

}  // namespace athletes::config
