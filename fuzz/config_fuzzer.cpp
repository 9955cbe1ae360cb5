// libFuzzer target for the config loader and composer: the input is a run config file (YAML,
// with `defaults:` lists resolved against the project's configs/ groups), optionally followed by
// a line `%%` and command-line overrides, one per line. Everything is composed and decoded into
// the run config with every registered component, as `athletes train` would. A bad config must
// end in ConfigError or UnknownComponent; anything else (another exception, a crash, a sanitizer
// report, a hang) is a finding.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "athletes/config/error.hpp"
#include "athletes/log.hpp"
#include "athletes/registry.hpp"
#include "athletes/run_config.hpp"

namespace {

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
  athletes::set_log_level("off");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  // Plugins are shared libraries the user names: loading arbitrary paths is not the loader's
  // parsing, and would run foreign code.
  if (text.find("plugin") != std::string::npos) return 0;
  std::vector<std::string> overrides;
  if (const auto cut = text.find("\n%%\n"); cut != std::string::npos) {
    std::string rest = text.substr(cut + 4);
    text.resize(cut);
    std::size_t start = 0;
    while (start <= rest.size()) {
      const std::size_t end = std::min(rest.find('\n', start), rest.size());
      if (end > start) overrides.push_back(rest.substr(start, end - start));
      start = end + 1;
    }
  }
  const auto file = scratch() / "fuzzed.yaml";
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << text;
  }
  try {
    athletes::load_run(file.string(), overrides);
  } catch (const athletes::config::ConfigError&) {
  } catch (const athletes::UnknownComponent&) {
  }
  return 0;
}
