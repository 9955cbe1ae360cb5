// athletes config CONFIG [overrides...]: prints the fully resolved config, defaults included.
#include <iostream>

#include "athletes/config/yaml.hpp"
#include "athletes/run_config.hpp"
#include "commands.hpp"

namespace athletes::cli {

Command add_config(CLI::App& app, GlobalOptions&) {
  auto* sub = app.add_subcommand("config", "Print the resolved config (composition, overrides and defaults applied)");
  auto args = std::make_shared<std::vector<std::string>>();
  sub->add_option("args", *args, "CONFIG [key=value | +key=value | ~key | group=option ...]");
  return {sub, [args] {
            std::string config;
            std::vector<std::string> overrides;
            split_config_and_overrides(*args, config, overrides);
            if (config.empty()) config = default_config_name();
            auto run = load_run(config, overrides, {});
            std::cout << "# resolved from " << run.primary.string() << "\n" << config::emit_yaml(run.resolved);
            return int(kOk);
          }};
}

}  // namespace athletes::cli
