#pragma once
// The top level of a run config, and loading one: compose, load plugins, decode strictly, validate.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "athletes/config/codec.hpp"
#include "athletes/spec.hpp"

namespace athletes {

struct RunConfig {
  std::uint64_t seed = 0;
  std::string device = "cpu";  // any torch device string: cpu, cuda, cuda:1, ...
  config::Bounded<int, 1, 1024> threads = 1;  // torch and BLAS threads; one is fastest for small nets here
  std::vector<std::string> plugins;           // shared libraries that register components
  Spec<Environment> env;
  Spec<Agent> agent;
  Spec<Runner> runner = "OnPolicy";
};

struct LoadedRun {
  RunConfig config;
  config::Node resolved;             // every key with its value, defaults included: saved with the run
  std::filesystem::path primary;     // the config file
  std::vector<std::string> plugins;  // resolved plugin paths, in load order
};

/// Composes `config` with `overrides`, loads the plugins it names (and `extra_plugins`), decodes
/// and validates everything. Throws config::ConfigError (or PluginError) and runs nothing.
LoadedRun load_run(const std::string& config, const std::vector<std::string>& overrides,
                   const std::vector<std::string>& extra_plugins = {});

/// The project's default config (the README's main job).
std::string default_config_name();

/// Applies `threads` to torch and OpenBLAS (torch's setting does not reach OpenBLAS's pool).
void apply_thread_count(int threads);

}  // namespace athletes
