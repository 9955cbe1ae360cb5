// Reflected configs: field names, strict decoding with clear messages, and round trips.
#include <catch2/catch.hpp>

#include <optional>

#include "athletes/config/codec.hpp"
#include "athletes/config/error.hpp"
#include "athletes/config/yaml.hpp"

using namespace athletes::config;

namespace codec_test {

ATHLETES_ENUM(Color, red, green, light_blue)

struct Inner {
  int width = 64;
  std::vector<int> hidden{64, 64};
};

struct Sample {
  bool flag = false;
  int count = 3;
  std::uint64_t steps = 1000;
  double rate = 0.25;
  float small = 1.5f;
  std::string name = "default";
  Color color = Color::green;
  std::vector<double> weights{1.0, 2.0};
  std::optional<int> limit;
  Bounded<double, 0.0, 1.0> gamma = 0.99;
  Bounded<int, 1, 100> envs = 8;
  Inner inner;
  std::vector<Inner> layers;
};

struct WithRequired {
  Required<std::string> path;
  int other = 1;
};

Sample decode_text(const std::string& text) {
  Sample s;
  decode(parse_yaml(text, "sample.yaml"), s, "", "Sample config");
  return s;
}

std::string error_of(const std::string& text) {
  try {
    decode_text(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace codec_test

using namespace codec_test;
using Catch::Matchers::Contains;

TEST_CASE("field names are reflected in declaration order", "[config]") {
  constexpr auto& names = athletes::reflect::field_names<Sample>;
  STATIC_REQUIRE(names.size() == 13);
  CHECK(names[0] == "flag");
  CHECK(names[5] == "name");
  CHECK(names[9] == "gamma");
  CHECK(names[12] == "layers");
  STATIC_REQUIRE(athletes::reflect::field_names<Inner>[1] == "hidden");
}

TEST_CASE("every field type decodes", "[config]") {
  auto s = decode_text(R"(
flag: true
count: -7
steps: 1e6
rate: 3.5e-4
small: 2
name: "1.0"
color: light_blue
weights: [0.5, -1]
limit: 12
gamma: 0.5
envs: 32
inner: {width: 128, hidden: [8]}
layers:
  - width: 1
  - {hidden: []}
)");
  CHECK(s.flag);
  CHECK(s.count == -7);
  CHECK(s.steps == 1000000);
  CHECK(s.rate == 3.5e-4);
  CHECK(s.small == 2.0f);
  CHECK(s.name == "1.0");
  CHECK(s.color == Color::light_blue);
  CHECK(s.weights == std::vector<double>{0.5, -1});
  REQUIRE(s.limit);
  CHECK(*s.limit == 12);
  CHECK(double(s.gamma) == 0.5);
  CHECK(int(s.envs) == 32);
  CHECK(s.inner.width == 128);
  CHECK(s.inner.hidden == std::vector<int>{8});
  REQUIRE(s.layers.size() == 2);
  CHECK(s.layers[0].width == 1);
  CHECK(s.layers[0].hidden == std::vector<int>{64, 64});
  CHECK(s.layers[1].hidden.empty());
}

TEST_CASE("defaults stay when keys are absent, and null clears an optional", "[config]") {
  auto s = decode_text("count: 4\nlimit: null\n");
  CHECK(s.count == 4);
  CHECK(s.rate == 0.25);
  CHECK(!s.limit);
  CHECK(s.inner.hidden == std::vector<int>{64, 64});
}

TEST_CASE("decode -> encode -> decode is the identity", "[config]") {
  auto a = decode_text("rate: 0.1\nname: 'true'\ncolor: red\nlimit: 5\nweights: [0.2, 1e-300, 123456789.125]\nlayers: [{width: 2}]\n");
  Node encoded = encode(a);
  std::string text = emit_yaml(encoded);
  Sample b;
  decode(parse_yaml(text, "roundtrip.yaml"), b, "");
  CHECK(b.rate == a.rate);
  CHECK(b.name == "true");
  CHECK(b.color == Color::red);
  CHECK(b.weights == a.weights);
  CHECK(b.limit == a.limit);
  REQUIRE(b.layers.size() == 1);
  CHECK(b.layers[0].width == 2);
  CHECK(emit_yaml(encode(b)) == text);
  CHECK_THAT(text, Contains("rate: 0.1\n"));  // shortest round-trip form, not 0.10000000000000001
}

TEST_CASE("an unknown key names file, line, column, path and a suggestion", "[config][errors]") {
  auto msg = error_of("count: 1\ninner:\n  widht: 3\n");
  CHECK_THAT(msg, Contains("sample.yaml:3:3"));
  CHECK_THAT(msg, Contains("inner.widht"));
  CHECK_THAT(msg, Contains("unknown key 'widht'"));
  CHECK_THAT(msg, Contains("did you mean 'width'?"));
}

TEST_CASE("wrong types are reported with what was expected", "[config][errors]") {
  CHECK_THAT(error_of("count: abc\n"), Contains("sample.yaml:1:8: count: expected an integer (int32), got 'abc'"));
  CHECK_THAT(error_of("flag: yes\n"), Contains("flag: expected true or false, got 'yes'"));
  CHECK_THAT(error_of("rate: [1]\n"), Contains("rate: expected a number (float64), got a list"));
  CHECK_THAT(error_of("weights: 3\n"), Contains("weights: expected a list of float64"));
  CHECK_THAT(error_of("inner: 5\n"), Contains("inner: expected a mapping"));
  CHECK_THAT(error_of("count: '5'\n"), Contains("got the string '5'"));
  CHECK_THAT(error_of("layers: [{width: x}]\n"), Contains("layers.0.width: expected an integer"));
  CHECK_THAT(error_of("color: blue\n"), Contains("expected one of {red, green, light_blue}, got 'blue'"));
  CHECK_THAT(error_of("color: gren\n"), Contains("did you mean 'green'?"));
  CHECK_THAT(error_of("count: 1.5\n"), Contains("expected an integer"));
  CHECK_THAT(error_of("rate: .nan\n"), Contains("NaN is not a valid value"));
}

TEST_CASE("numbers out of range fail", "[config][errors]") {
  CHECK_THAT(error_of("count: 99999999999\n"), Contains("out of range for int32"));
  CHECK_THAT(error_of("count: 123456789012345678901234567890\n"), Contains("out of range"));
  CHECK_THAT(error_of("steps: -1\n"), Contains("expected a non-negative integer"));
  CHECK_THAT(error_of("small: 1e39\n"), Contains("out of range for float32"));
  CHECK_THAT(error_of("rate: 1e999\n"), Contains("out of range for float64"));
  CHECK_THAT(error_of("gamma: 1.5\n"), Contains("gamma: value 1.5 is out of range: expected a value in [0.0, 1.0]"));
  CHECK_THAT(error_of("envs: 0\n"), Contains("envs: value 0 is out of range: expected a value in [1, 100]"));
}

TEST_CASE("a missing required key fails", "[config][errors]") {
  WithRequired w;
  try {
    decode(parse_yaml("other: 2\n", "req.yaml"), w, "model");
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Contains("model.path: missing required key 'path'"));
  }
  decode(parse_yaml("path: x\n", "req.yaml"), w, "");
  CHECK(*w.path == "x");
}

TEST_CASE("describe lists fields with types and defaults", "[config]") {
  auto fields = describe<Sample>();
  // A nested struct's fields are listed under dotted names, not as one opaque mapping.
  REQUIRE(fields.size() == 14);
  CHECK(fields[11].name == "inner.width");
  CHECK(fields[11].default_value == "64");
  CHECK(fields[12].name == "inner.hidden");
  CHECK(fields[12].type == "list of int32");
  CHECK(fields[3].name == "rate");
  CHECK(fields[3].type == "float64");
  CHECK(fields[3].default_value == "0.25");
  CHECK(fields[6].type == "one of {red, green, light_blue}");
  CHECK(fields[9].type == "float64 in [0.0, 1.0]");
  CHECK(fields[7].default_value == "[1.0, 2.0]");
}
