// athletes eval RUN_DIR [--episodes N] [--seed S] [--actions FILE.csv] [--render FILE.gif]: mean ±
// std return of the saved policy (deterministic), optionally every action it took and a GIF of
// the same episodes (athletes render's).
// athletes plot RUN_DIR... -o FILE.png|svg: learning curves, mean ± std across runs.
#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>
#include <fstream>
#include <iostream>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/environment.hpp"
#include "athletes/tools/plot.hpp"
#include "athletes/run_config.hpp"
#include "athletes/run_directory.hpp"
#include "athletes/tensor_map.hpp"
#include "athletes/training.hpp"
#include "commands.hpp"

namespace athletes::cli {

TrainedRun::TrainedRun() = default;
TrainedRun::TrainedRun(TrainedRun&&) noexcept = default;
TrainedRun::~TrainedRun() = default;

TrainedRun load_trained_run(const std::filesystem::path& dir, const std::vector<std::string>& plugins,
                            const std::string& checkpoint) {
  TrainedRun t;
  const std::filesystem::path file = RunDirectory(dir, true).checkpoint(checkpoint);  // before any building
  t.run = std::make_unique<LoadedRun>(load_run((dir / "config.yaml").string(), {}, plugins));
  t.session = std::make_unique<Session>(*t.run);
  t.checkpoint = file;
  t.session->agent().load(load_checkpoint(t.checkpoint), "agent.");
  return t;
}

void add_checkpoint_option(CLI::App& command, std::string& which) {
  command.add_option("--checkpoint", which, "best (the best evaluation's), last (the newest) or a checkpoint file")
      ->capture_default_str();
}

Command add_eval(CLI::App& app, GlobalOptions& global) {
  auto* sub = app.add_subcommand("eval", "Evaluate the saved policy of a run (deterministic actions)");
  struct Options {
    std::string run_dir;
    std::int64_t episodes = 10;
    std::uint64_t seed = 12345;
    std::string actions, render, render_size;
    std::string checkpoint = "last";
  };
  auto o = std::make_shared<Options>();
  sub->add_option("run_dir", o->run_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  sub->add_option("--episodes", o->episodes, "Number of episodes")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--seed", o->seed, "Seed of the evaluation episodes")->capture_default_str();
  sub->add_option("--actions", o->actions, "Write every step's action to this CSV (episode, step, action_0..)");
  sub->add_option("--render", o->render, "Also draw the evaluated episodes into this GIF (as athletes render)");
  sub->add_option("--render-size", o->render_size, "Picture size WIDTHxHEIGHT for --render");
  add_checkpoint_option(*sub, o->checkpoint);
  auto* g = &global;
  return {sub, [o, g] {
            const std::filesystem::path dir = o->run_dir;
            const RenderSize render_size = parse_render_size(o->render_size);
            // The registered time limit, one sub-environment per episode.
            TrainedRun trained = load_trained_run(dir, g->plugins, o->checkpoint);  // the agent exactly as trained
            Session& session = *trained.session;
            const auto& ckpt = trained.checkpoint;
            LoadedRun eval_run = load_run((dir / "config.yaml").string(),
                                          {"env.max_episode_steps=null", "env.num_envs=" + std::to_string(o->episodes)}, g->plugins);
            BuildContext ctx = session.context().child("evaluation");
            auto eval_env = eval_run.config.env.build(ctx);
            auto& env = *eval_env;
            StepResult r = env.reset(o->seed);
            const std::int64_t B = env.spec().num_envs;
            std::vector<double> returns(static_cast<std::size_t>(B), NAN);
            std::int64_t remaining = B;
            std::ofstream actions_csv;
            if (!o->actions.empty()) {
              actions_csv.open(o->actions);
              if (!actions_csv) throw std::runtime_error("cannot write " + o->actions);
              actions_csv << "episode,step";
              const auto width = env.spec().action_space.is_discrete() ? 1 : env.spec().action_space.flat_size();
              for (std::int64_t k = 0; k < width; ++k) actions_csv << ",action_" << k;
              actions_csv << "\n";
              actions_csv.precision(9);
            }
            std::int64_t t = 0;
            while (remaining > 0) {
              set_acting_policy(env, session.agent().actor());
              const at::Tensor action = session.agent().act_deterministic(r.observation);
              if (actions_csv.is_open()) {
                const at::Tensor a = action.to(at::kCPU).reshape({B, -1}).to(at::kDouble);
                for (std::int64_t i = 0; i < B; ++i) {
                  if (!std::isnan(returns[i])) continue;  // that episode has ended
                  actions_csv << i << "," << t;
                  for (std::int64_t k = 0; k < a.size(1); ++k) actions_csv << "," << a[i][k].item<double>();
                  actions_csv << "\n";
                }
              }
              ++t;
              r = env.step(action);
              for (std::int64_t i = 0; i < B; ++i)
                if ((r.terminated[i].item<bool>() || r.truncated[i].item<bool>()) && std::isnan(returns[i])) {
                  returns[i] = r.episode_return[i].item<double>();
                  --remaining;
                }
            }
            double m = 0, v = 0;
            for (double x : returns) m += x;
            m /= static_cast<double>(B);
            for (double x : returns) v += (x - m) * (x - m);
            std::cout << "return " << m << " ± " << std::sqrt(v / static_cast<double>(B)) << " over " << B
                      << " episodes (" << ckpt.filename().string() << ")\n";
            if (!o->render.empty())
              print_render_summary(
                  render_episodes(trained, dir, {o->render, o->episodes, o->seed, std::nullopt, render_size}, g->plugins),
                  o->render);
            return int(kOk);
          }};
}

namespace {

// `[LABEL=]DIR[,DIR...]`: one curve. A directory without metrics.csv that holds seed-* runs
// (what `train --seeds` writes) stands for those runs.
CurveGroup parse_curve(const std::string& arg) {
  CurveGroup g;
  std::string dirs = arg;
  if (const auto eq = arg.find('='); eq != std::string::npos) {
    g.label = arg.substr(0, eq);
    dirs = arg.substr(eq + 1);
  }
  std::stringstream list(dirs);
  for (std::string d; std::getline(list, d, ',');) {
    const std::filesystem::path dir(d);
    if (!std::filesystem::is_directory(dir)) throw CLI::ValidationError("runs", "not a directory: " + d);
    if (std::filesystem::exists(dir / "metrics.csv")) {
      g.runs.push_back(dir);
      continue;
    }
    std::vector<std::filesystem::path> seeds;
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.is_directory() && e.path().filename().string().rfind("seed-", 0) == 0 && std::filesystem::exists(e.path() / "metrics.csv"))
        seeds.push_back(e.path());
    if (seeds.empty()) throw CLI::ValidationError("runs", d + " holds neither metrics.csv nor seed-*/metrics.csv");
    std::sort(seeds.begin(), seeds.end());
    g.runs.insert(g.runs.end(), seeds.begin(), seeds.end());
  }
  if (g.runs.empty()) throw CLI::ValidationError("runs", "no run directories in '" + arg + "'");
  if (g.label.empty()) g.label = std::filesystem::path(dirs.substr(0, dirs.find(','))).lexically_normal().filename().string();
  return g;
}

}  // namespace

Command add_plot(CLI::App& app, GlobalOptions&) {
  auto* sub = app.add_subcommand("plot", "Draw learning curves (mean ± std across runs) with gnuplot");
  struct Options {
    std::vector<std::string> curves;
    std::string output;
    PlotOptions options;
  };
  auto o = std::make_shared<Options>();
  sub->add_option("curves", o->curves,
                  "One curve each: [LABEL=]RUN_DIR[,RUN_DIR...]; a `train --seeds` directory stands for its seed runs")
      ->required();
  sub->add_option("-o,--output", o->output, "Output .png or .svg")->required();
  sub->add_option("--threshold", o->options.threshold, "Draw a target return as a dashed line");
  sub->add_option("--max-steps", o->options.max_steps, "End the x axis at this many env steps");
  return {sub, [o] {
            std::vector<CurveGroup> groups;
            for (const auto& c : o->curves) groups.push_back(parse_curve(c));
            plot_learning_curves(groups, o->output, o->options);
            std::cout << "wrote " << o->output << "\n";
            return int(kOk);
          }};
}

}  // namespace athletes::cli
