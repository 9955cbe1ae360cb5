// Malformed YAML never crashes: each case gets a ConfigError naming the place.
#include <catch2/catch.hpp>

#include <filesystem>

#include "athletes/config/error.hpp"
#include "athletes/config/yaml.hpp"

using namespace athletes::config;
using Catch::Matchers::Contains;

namespace {
std::string parse_error(const std::string& text) {
  try {
    parse_yaml(text, "bad.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("malformed YAML gives a clear message with the place", "[config][errors][yaml]") {
  CHECK_THAT(parse_error("a:\n\tb: 1\n"), Contains("bad.yaml:2:1") && Contains("tab"));
  CHECK_THAT(parse_error("a: [1, 2\n"), Contains("bad.yaml:") && Contains("malformed YAML"));
  CHECK_THAT(parse_error("a: {b: 1\n"), Contains("malformed YAML"));
  CHECK_THAT(parse_error("a: \"unclosed\n"), Contains("malformed YAML"));
  CHECK_THAT(parse_error("a: 'unclosed\n"), Contains("malformed YAML"));
  CHECK_THAT(parse_error("a:\n  b: 1\n c: 2\n"), Contains("malformed YAML"));
  CHECK_THAT(parse_error(std::string("a: 1\n\x00\x01\x02", 8)), Contains("binary data"));
  CHECK_THAT(parse_error("a: \xff\xfe\n"), Contains("not valid UTF-8"));
  CHECK_THAT(parse_error(""), Contains("empty"));
  CHECK_THAT(parse_error("# only a comment\n\n"), Contains("empty"));
  CHECK_THAT(parse_error("a: 1\na: 2\n"), Contains("bad.yaml:2:1") && Contains("duplicate key 'a'"));
  CHECK_THAT(parse_error("a: *nothing\n"), Contains("malformed YAML"));
  CHECK_THAT(parse_error("--- \na: 1\n---\nb: 2\n"), Contains("one YAML document"));
  CHECK_THAT(parse_error("? [1, 2]\n: x\n"), Contains("mapping key must be a plain name"));
}

TEST_CASE("deep nesting and alias expansion are bounded", "[config][errors][yaml]") {
  std::string deep(5000, '[');
  deep += std::string(5000, ']');
  CHECK_THAT(parse_error(deep), Contains("bad.yaml") && (Contains("deeper") || Contains("malformed")));
  std::string nested = "a: " + std::string(100, '[') + std::string(100, ']') + "\n";
  CHECK_THAT(parse_error(nested), Contains("nesting deeper than"));
  // "Billion laughs": each level doubles the expansion.
  std::string laughs = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 9; ++i)
    laughs += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " [*l" + std::to_string(i - 1) + ", *l" +
              std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" +
              std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" +
              std::to_string(i - 1) + "]\n";
  CHECK_THAT(parse_error(laughs), Contains("runaway alias expansion"));
}

TEST_CASE("random bytes never crash the parser", "[config][errors][yaml]") {
  std::uint64_t x = 88172645463325252ULL;
  const std::string alphabet = "ab: -[]{}'\"\n\t#&*!|>%@`,?0123456789.\\";
  for (int round = 0; round < 300; ++round) {
    std::string text;
    for (int i = 0; i < 60; ++i) {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      text += alphabet[x % alphabet.size()];
    }
    try {
      parse_yaml(text, "fuzz.yaml");
    } catch (const ConfigError& e) {
      CHECK_THAT(e.what(), Contains("fuzz.yaml"));
    }
  }
}

TEST_CASE("marks point at the value", "[config][yaml]") {
  Node n = parse_yaml("top:\n  inner: 5\n", "m.yaml");
  const Node* v = n.find("top")->find("inner");
  REQUIRE(v);
  CHECK(v->mark().line == 2);
  CHECK(v->mark().column == 10);
  CHECK(v->mark().str() == "m.yaml:2:10");
}

TEST_CASE("every line break is YAML's, and what is emitted parses back to the same tree", "[config][yaml][fuzz]") {
  // Found by the config fuzzer: a lone carriage return stayed inside a plain scalar, and each
  // write-and-read dropped one of them.
  const Node crs = parse_yaml("rate: 0.0\r\r\r\nname: a\rcount: 3\r\n", "cr.yaml");
  CHECK(crs.find("rate")->text() == "0.0");
  CHECK(crs.find("name")->text() == "a");
  CHECK(crs.find("count")->text() == "3");
  CHECK(crs.find("count")->mark().line == 5);  // \r\r\r\n is three line breaks, a lone \r one
  // A string with control characters is written escaped and reads back as itself.
  const Node escaped = parse_yaml("s: \"x\\ry\\tz\"\n", "esc.yaml");
  REQUIRE(escaped.find("s")->text() == "x\ry\tz");
  CHECK(parse_yaml(emit_yaml(escaped), "again").find("s")->text() == "x\ry\tz");
  // The fuzzer's input and every recipe: emit(parse(emit(tree))) == emit(tree).
  // A quote inside a plain scalar is a character, not an opening quote (the second finding).
  CHECK(parse_yaml("name: agent '''x\n", "q.yaml").find("name")->text() == "agent '''x");
  CHECK_THAT(parse_error("name: 'agent\n"), Contains("never closed"));
  std::vector<std::filesystem::path> files;
  for (const auto& f : std::filesystem::directory_iterator(std::filesystem::path(ATHLETES_TEST_DATA) / "fuzz")) files.push_back(f.path());
  for (const auto& f : std::filesystem::recursive_directory_iterator(std::filesystem::path(ATHLETES_SOURCE_DIR) / "configs"))
    if (f.path().extension() == ".yaml") files.push_back(f.path());
  for (const auto& f : files) {
    INFO(f.string());
    const std::string once = emit_yaml(parse_yaml_file(f));
    CHECK(emit_yaml(parse_yaml(once, "emitted")) == once);
  }
}
