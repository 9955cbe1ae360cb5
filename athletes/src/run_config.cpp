#include "athletes/run_config.hpp"

#include "athletes/numerics/blas.hpp"

#include <ATen/Context.h>
#include <ATen/Parallel.h>
#include <c10/core/Device.h>
#include <dlfcn.h>

#include "athletes/config/compose.hpp"
#include "athletes/config/error.hpp"
#include "athletes/plugin.hpp"

namespace athletes {

// The main job: LBPO on Pendulum-v1 (configs/lbpo/pendulum.yaml).
std::string default_config_name() { return "lbpo/pendulum"; }

void apply_thread_count(int threads) {
  select_blas_kernels();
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

// `full` holds every default (decoded, then encoded); `written` what the files said, with marks.
// The written values and their marks win; list items merge one by one, so the defaults of a
// component inside a list (`updaters: [{type: Proximal}]`) are filled in too.
void overlay_written(config::Node& full, const config::Node& written) {
  if (full.is_map() && written.is_map()) {
    for (const auto& e : written.entries()) {
      bool found = false;
      for (auto& f : full.entries())
        if (f.key == e.key) {
          overlay_written(f.value, e.value);
          f.key_mark = e.key_mark;
          found = true;
        }
      if (!found) full.set(e.key, e.value, e.key_mark);
    }
    full.set_mark(written.mark());
    return;
  }
  if (full.is_sequence() && written.is_sequence() && full.items().size() == written.items().size()) {
    for (std::size_t i = 0; i < full.items().size(); ++i) overlay_written(full.items()[i], written.items()[i]);
    full.set_mark(written.mark());
    return;
  }
  full = written;
}

// Loads the plugins a config names: their components may be named anywhere in it.
void load_config_plugins(const config::Node& tree, LoadedRun& run) {
  const config::Node* plugins = tree.find("plugins");
  if (!plugins) return;
  std::vector<std::string> paths;
  config::decode(*plugins, paths, "plugins");
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const auto& mark = plugins->items()[i].mark();
    auto path = resolve_plugin_path(paths[i], mark.source ? std::filesystem::path(*mark.source) : std::filesystem::path());
    try {
      load_plugin(path);
    } catch (const PluginError& e) {
      throw config::ConfigError(mark, config::index_path("plugins", i), e.what());
    }
    if (std::find(run.plugins.begin(), run.plugins.end(), path.string()) == run.plugins.end())
      run.plugins.push_back(path.string());
  }
}

}  // namespace

LoadedRun load_run(const std::string& config_name, const std::vector<std::string>& overrides,
                   const std::vector<std::string>& extra_plugins) {
  LoadedRun run;
  for (const auto& p : extra_plugins) {
    run.plugins.push_back(p);
    load_plugin(p);
  }
  // Before the value overrides, every default of the schema joins the tree (under the values the
  // files give, which keep their marks), so `agent.gamma=0.9` works where no file names gamma.
  auto complete = [&](config::Node& tree) {
    load_config_plugins(tree, run);
    RunConfig defaults_filled;
    config::ErrorCollector errors;  // every mistake of the files at once
    config::decode(tree, defaults_filled, "", "the run config");
    errors.throw_if_any();
    config::Node full = config::encode(defaults_filled);
    overlay_written(full, tree);
    tree = std::move(full);
  };
  auto composed = config::compose(config_name, overrides, complete);
  run.primary = composed.primary;
  config::Node& tree = composed.tree;
  load_config_plugins(tree, run);
  if (!tree.is_map()) throw config::ConfigError(tree.mark(), "", "expected a mapping at the top of the config");

  {
    config::ErrorCollector errors;  // every mistake, the overrides' included, at once
    config::decode(tree, run.config, "", "the run config");
    errors.throw_if_any();
  }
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
