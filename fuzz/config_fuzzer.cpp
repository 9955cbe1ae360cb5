// libFuzzer target for the config loader and composer (the config layer, no torch). The input is
// a config file, optionally followed by a line `%%` and command-line overrides, one per line.
// Per input:
//   1. parse it; a parsed tree must emit as YAML that parses back to the same tree (emit twice,
//      compare);
//   2. compose it as a run config file — `defaults:` lists resolved against the project's
//      configs/ groups, the overrides applied — and check the same round trip on the result;
//   3. decode the composed tree's mappings into a schema with every kind of field the codec
//      reads (scalars, enums, ranges, optionals, lists, nested and required structs), once
//      stopping at the first mistake and once collecting all of them.
// A bad config must end in ConfigError; anything else (another exception, a crash, a sanitizer
// report, a broken round trip) is a finding.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <unistd.h>
#include <vector>

#include "athletes/config/codec.hpp"
#include "athletes/config/compose.hpp"
#include "athletes/config/error.hpp"
#include "athletes/config/yaml.hpp"

namespace fuzz_schema {

using namespace athletes::config;

ATHLETES_ENUM(Mode, partial, full, generalized)

struct Layer {
  std::int64_t width = 64;
  std::vector<std::int64_t> hidden{64, 64};
  Mode mode = Mode::partial;
};

struct Component {
  std::string type;
  bool flag = false;
  std::int32_t count = 3;
  std::uint64_t steps = 1000;
  double rate = 0.25;
  float small = 1.5f;
  double gamma = 0.99;  // (Bounded<double, ...> needs floating-point template arguments: not in clang 14)
  Bounded<std::int32_t, -5, 5> offset = 0;
  Bounded<std::int64_t, 1, 1000000> rollout_steps = 50;
  std::optional<std::int64_t> limit;
  std::optional<double> threshold;
  std::vector<double> weights{1.0, 2.0};
  std::vector<std::string> names;
  Layer layer;
  std::vector<Layer> layers;
};

struct WithRequired {
  Required<std::string> path;
  std::optional<Component> nested;
};

}  // namespace fuzz_schema

namespace {

using athletes::config::ConfigError;
using athletes::config::Node;

[[noreturn]] void finding(const char* what) {
  std::fprintf(stderr, "config_fuzzer: %s\n", what);
  std::abort();
}

// emit → parse → emit reproduces the text: the emitter writes what the parser reads back.
void check_round_trip(const Node& tree) {
  const std::string once = athletes::config::emit_yaml(tree);
  Node again;
  try {
    again = athletes::config::parse_yaml(once, "<emitted>");
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s\n--- emitted ---\n%s\n", e.what(), once.c_str());
    finding("the emitted YAML of a parsed tree does not parse");
  }
  if (athletes::config::emit_yaml(again) != once) finding("emit(parse(emit(tree))) differs from emit(tree)");
}

void decode_everything(const Node& tree) {
  if (!tree.is_map()) return;
  for (const auto& e : tree.entries()) {
    try {
      fuzz_schema::Component c;
      athletes::config::decode(e.value, c, e.key, "fuzzed component");
    } catch (const ConfigError&) {
    }
    try {
      athletes::config::ErrorCollector all;
      fuzz_schema::WithRequired r;
      athletes::config::decode(e.value, r, e.key, "fuzzed struct");
      all.throw_if_any();
    } catch (const ConfigError&) {
    }
  }
}

std::filesystem::path scratch() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("athletes-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  ::setenv("ATHLETES_CONFIG_PATH", ATHLETES_FUZZ_CONFIGS, 1);  // the groups `defaults:` names
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  if (const auto cut = text.find("\n%%\n"); cut != std::string::npos) {
    const std::string rest = text.substr(cut + 4);
    text.resize(cut);
    for (std::size_t start = 0; start < rest.size();) {
      const std::size_t end = std::min(rest.find('\n', start), rest.size());
      if (end > start) overrides.push_back(rest.substr(start, end - start));
      start = end + 1;
    }
  }
  try {
    check_round_trip(athletes::config::parse_yaml(text, "<fuzzed>"));
  } catch (const ConfigError&) {
  }
  const auto file = scratch() / "fuzzed.yaml";
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << text;
  }
  try {
    const auto composed = athletes::config::compose(file.string(), overrides);
    check_round_trip(composed.tree);
    decode_everything(composed.tree);
  } catch (const ConfigError&) {
  }
  return 0;
}
