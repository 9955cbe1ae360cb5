#include "athletes/run_config.hpp"

#include <ATen/Context.h>
#include <ATen/Parallel.h>
#include <c10/core/Device.h>
#include <dlfcn.h>

#include "athletes/config/compose.hpp"
#include "athletes/config/error.hpp"
#include "athletes/plugin.hpp"

namespace athletes {

std::string default_config_name() { return "lbpo/pendulum"; }

void apply_thread_count(int threads) {
  at::set_num_threads(threads);
  // OpenBLAS keeps its own pool; look the setter up so that any BLAS works.
  using Setter = void (*)(int);
  if (auto set = reinterpret_cast<Setter>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(threads);
}

namespace {

std::filesystem::path resolve_plugin_path(const std::string& p, const std::filesystem::path& config_file) {
  std::filesystem::path path(p);
  std::error_code ec;
  if (path.is_absolute() || std::filesystem::exists(path, ec)) return path;
  // Relative paths in a config file may also be relative to that file.
  auto beside = config_file.parent_path() / path;
  if (std::filesystem::exists(beside, ec)) return beside;
  return path;
}

}  // namespace

LoadedRun load_run(const std::string& config_name, const std::vector<std::string>& overrides,
                   const std::vector<std::string>& extra_plugins) {
  auto composed = config::compose(config_name, overrides);
  LoadedRun run;
  run.primary = composed.primary;
  config::Node& tree = composed.tree;
  if (!tree.is_map())
    throw config::ConfigError(tree.mark(), "", "expected a mapping at the top of the config");

  // Plugins first: their components may be named anywhere below.
  for (const auto& p : extra_plugins) {
    run.plugins.push_back(p);
    load_plugin(p);
  }
  if (const config::Node* plugins = tree.find("plugins")) {
    std::vector<std::string> paths;
    config::decode(*plugins, paths, "plugins");
    for (std::size_t i = 0; i < paths.size(); ++i) {
      auto path = resolve_plugin_path(paths[i], run.primary);
      try {
        load_plugin(path);
      } catch (const PluginError& e) {
        throw config::ConfigError(plugins->items()[i].mark(), config::index_path("plugins", i), e.what());
      }
      run.plugins.push_back(path.string());
    }
  }

  config::decode(tree, run.config, "", "the run config");
  const config::Node* device_node = tree.find("device");
  const config::Mark device_mark = device_node ? device_node->mark() : tree.mark();
  try {
    c10::Device device(run.config.device);
    if (device.is_cuda() && !at::hasCUDA())
      throw config::ConfigError(device_mark, "device",
                                "device '" + run.config.device + "' needs a CUDA build of libtorch; this one has no CUDA");
  } catch (const c10::Error&) {
    throw config::ConfigError(device_mark, "device",
                              "'" + run.config.device + "' is not a torch device (expected cpu, cuda, cuda:N, ...)");
  }
  if (run.config.env.empty()) throw config::ConfigError(tree.mark(), "env", "missing required key 'env'");
  if (run.config.agent.empty()) throw config::ConfigError(tree.mark(), "agent", "missing required key 'agent'");
  run.config.plugins = run.plugins;
  run.resolved = config::encode(run.config);
  return run;
}

}  // namespace athletes
