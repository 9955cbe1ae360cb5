// athletes world show RUN_DIR: the learned world model of a model-based run as equations (a
// SINDy model's sparse terms with the coordinates' names), from the run's latest checkpoint.
#include <iostream>

#include "athletes/agent.hpp"
#include "athletes/training.hpp"
#include "athletes/world_model.hpp"
#include "commands.hpp"

namespace athletes::cli {

Command add_world(CLI::App& app, GlobalOptions& global) {
  auto* sub = app.add_subcommand("world", "Inspect a run's learned world model");
  sub->require_subcommand(1);
  auto* show = sub->add_subcommand("show", "Print the learned dynamics as equations (models that have them: SINDy)");
  auto run_dir = std::make_shared<std::string>();
  show->add_option("run_dir", *run_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  auto* g = &global;
  return {sub, [run_dir, g] {
            const TrainedRun trained = load_trained_run(*run_dir, g->plugins);
            const WorldModel* world = trained.session->agent().world_model();
            if (!world) throw std::invalid_argument("the run's agent learns no world model (it is model-free)");
            const std::string text = world->equations();
            if (text.empty())
              throw std::invalid_argument("the run's world model has no equations to show (a network; SINDy models have)");
            std::cout << text << "(" << trained.checkpoint.filename().string() << ")\n";
            return int(kOk);
          }};
}

}  // namespace athletes::cli
