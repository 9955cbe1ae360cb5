// athletes: train, inspect and check components from the command line.
#include <c10/util/Exception.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "athletes/config/error.hpp"
#include "athletes/log.hpp"
#include "athletes/plugin.hpp"
#include "athletes/registry.hpp"
#include "commands.hpp"

using namespace athletes;

namespace {

int run(int argc, char** argv) {
  if (!registration_errors().empty()) {
    for (const auto& e : registration_errors()) std::cerr << "athletes: " << e << "\n";
    return cli::kFailure;
  }
  CLI::App app{"Athletes: physics-informed model-based reinforcement learning (LBPO, Dyna, PPO)", "athletes"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every subcommand");
  cli::GlobalOptions global;
  app.add_option("--log-level", global.log_level, "trace, debug, info, warn, error, off")->capture_default_str();
  app.add_option("--plugin", global.plugins, "Load a shared library that registers components (repeatable)");

  std::vector<cli::Command> commands = {cli::add_train(app, global), cli::add_config(app, global),
                                        cli::add_list(app, global), cli::add_check_env(app, global),
                                        cli::add_eval(app, global),  cli::add_plot(app, global),
                                        cli::add_export(app, global), cli::add_render(app, global),
                                        cli::add_world(app, global), cli::add_experiment(app, global)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? cli::kOk : cli::kBadInput;
  }
  try {
    set_log_level(global.log_level);
  } catch (const std::exception& e) {
    std::cerr << "athletes: " << e.what() << "\n";
    return cli::kBadInput;
  }
  try {
    cli::load_global_plugins(global);
    for (auto& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const config::ConfigErrors& all) {
    for (const auto& e : all.errors()) std::cerr << "athletes: bad config: " << e.what() << "\n";
    std::cerr << "athletes: " << all.errors().size() << " mistakes in the config; nothing was run\n";
    return cli::kBadInput;
  } catch (const config::ConfigError& e) {
    std::cerr << "athletes: bad config: " << e.what() << "\n";
    return cli::kBadInput;
  } catch (const UnknownComponent& e) {
    std::cerr << "athletes: " << e.what() << "\n";
    return cli::kBadInput;
  } catch (const PluginError& e) {
    std::cerr << "athletes: " << e.what() << "\n";
    return cli::kBadInput;
  } catch (const CLI::Error& e) {  // option combinations checked after parsing (e.g. --resume with a config)
    std::cerr << "athletes: " << e.what() << "\n";
    return cli::kBadInput;
  } catch (const c10::Error& e) {
    std::cerr << "athletes: error: " << e.what_without_backtrace() << "\n";
    return cli::kFailure;
  } catch (const std::exception& e) {
    std::cerr << "athletes: error: " << e.what() << "\n";
    return cli::kFailure;
  }
  return cli::kOk;
}

// Whether the process may end without its exit handlers: not where a sanitizer's leak check or
// report runs from them.
constexpr bool kQuickExit =
#if defined(__SANITIZE_ADDRESS__)
    false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
    false;
#else
    true;
#endif
#else
    true;
#endif

}  // namespace

// Every object run() made is gone when it returns and its files are closed; what is left are
// static objects (our registries, the loggers) and the ~300 shared libraries Debian's libtorch
// loads (OpenCV, FFmpeg, protobuf, …), whose static destructors ran for ~45 ms and faulted ~10 MB
// of their code into memory (perf: 260 faults in __run_exit_handlers after the run's last file;
// /proc's VmHWM 248 → 257 MB at the end of a 12,288-step default run: its peak). The logs and
// standard streams are flushed, then the process ends at once.
int main(int argc, char** argv) {
  const int code = run(argc, argv);
  if (!kQuickExit) return code;
  spdlog::shutdown();
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  std::_Exit(code);
}
