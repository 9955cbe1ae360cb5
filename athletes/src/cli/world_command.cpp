// athletes world show RUN_DIR: the learned world model of a model-based run as equations (a
// SINDy model's sparse terms with the coordinates' names), from the run's latest checkpoint.
// athletes world eval RUN_DIR: the model's imagined episodes against the simulator's from the
// same start states (tools/imagined_episodes.hpp), as a table and optionally a CSV of every step.
#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>

#include "athletes/agent.hpp"
#include "athletes/environment.hpp"
#include "athletes/run_config.hpp"
#include "athletes/tools/imagined_episodes.hpp"
#include "athletes/training.hpp"
#include "athletes/world_model.hpp"
#include "commands.hpp"

namespace athletes::cli {

namespace {

const WorldModel& world_model_of(const TrainedRun& trained) {
  const WorldModel* world = trained.session->agent().world_model();
  if (!world) throw std::invalid_argument("the run's agent learns no world model (it is model-free)");
  return *world;
}

struct PolicyStates {
  at::Tensor starts;   // [K, 2N]
  at::Tensor visited;  // [R, 2N]: every state of the K episodes
};

// One state from each of K episodes of the agent's deterministic policy in the real environment
// (its registered time limit), at a step drawn uniformly from the episode: states of the
// distribution a Dyna agent's replay data holds, where its planning starts.
PolicyStates policy_start_states(TrainedRun& acting, const std::filesystem::path& dir, std::int64_t K, std::uint64_t seed,
                                 const std::vector<std::string>& plugins) {
  at::NoGradGuard no_grad;
  Session& session = *acting.session;
  LoadedRun run = load_run((dir / "config.yaml").string(), {"env.max_episode_steps=null", "env.num_envs=" + std::to_string(K)}, plugins);
  BuildContext ctx = session.context().child("world_eval");
  auto env = run.config.env.build(ctx);
  StepResult r = env->reset(seed);
  if (!r.state.defined()) throw std::invalid_argument(env->spec().id + " gives no generalised states: nothing to imagine from");
  std::vector<at::Tensor> states, running_rows;
  at::Tensor length = at::zeros({K}, at::kLong), running = at::ones({K}, at::kBool);
  while (running.any().item<bool>()) {
    states.push_back(r.state.clone());
    running_rows.push_back(running.clone());
    set_acting_policy(*env, session.agent().actor());
    r = env->step(session.agent().act_deterministic(r.observation));
    length += running.to(at::kLong);
    running = running.logical_and(r.terminated.logical_or(r.truncated).logical_not());
  }
  const at::Tensor visited = at::stack(states);  // [T, K, 2N]
  at::Generator g = at::make_generator<at::CPUGeneratorImpl>(seed);
  const at::Tensor at_step = (at::rand({K}, g, at::kDouble) * length.to(at::kDouble)).floor().to(at::kLong).clamp_max(length - 1);
  return {visited.permute({1, 0, 2}).index({at::arange(K), at_step}).contiguous(), visited.index({at::stack(running_rows)})};
}

void print_table(const std::vector<ImaginedEpisodeStep>& steps) {
  std::printf("%6s %6s %6s %8s %6s %10s %11s %8s %6s %9s %10s %10s %10s %10s %8s %8s %7s %7s %7s\n", "step", "real", "model", "diverged", "left",
              "open-loop", "closed-loop", "median", "lost", "disagree-", "const-vel", "real", "model", "|return", "reward", "continue",
              "fallen", "unphys", "unphys");
  std::printf("%6s %6s %6s %8s %6s %10s %11s %8s %6s %9s %10s %10s %10s %10s %8s %8s %7s %7s %7s\n", "", "alive", "alive", "", "range", "error", "error", "",
              "", "ment", "error", "return", "return", "error|", "error", "error", "running", "model", "real");
  const std::int64_t H = static_cast<std::int64_t>(steps.size());
  std::vector<std::int64_t> shown;
  for (std::int64_t t : {1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000})
    if (t < H) shown.push_back(t);
  shown.push_back(H);
  for (std::int64_t t : shown) {
    const ImaginedEpisodeStep& s = steps[static_cast<std::size_t>(t - 1)];
    std::printf("%6lld %6.3f %6.3f %8.3f %6.3f %10.4g %11.4g %8.4g %6.3f %9.3g %10.4g %10.5g %10.5g %10.5g %8.3g %8.3f %7.3f %7.3f %7.3f\n",
                static_cast<long long>(t), s.real_alive, s.model_alive, s.diverged, s.left_range, s.open_loop_error, s.closed_loop_error,
                s.closed_loop_median, s.closed_loop_lost, s.disagreement, s.constant_velocity_error, s.real_return, s.model_return, s.return_error,
                s.reward_error, s.continue_error, s.fallen_running, s.unphysical, s.unphysical_real);
  }
}

// The state's entries by name: q's coordinates, then their velocities.
std::vector<std::string> state_entry_names(const Coordinates& coordinates) {
  std::vector<std::string> names = coordinates.names;
  for (const std::string& q : coordinates.names) names.push_back(q + "_dot");
  return names;
}

// Which entries (and sides) the imagined episodes left the range through by the last step, most first.
void print_exits(const std::vector<ImaginedEpisodeStep>& steps, const Coordinates& coordinates) {
  if (steps.empty() || steps.back().left_below.empty()) return;
  const std::vector<std::string> names = state_entry_names(coordinates);
  const ImaginedEpisodeStep& last = steps.back();
  std::vector<std::pair<double, std::string>> exits;
  for (std::size_t e = 0; e < names.size() && e < last.left_below.size(); ++e) {
    if (last.left_below[e] > 0) exits.emplace_back(last.left_below[e], names[e] + " below");
    if (last.left_above[e] > 0) exits.emplace_back(last.left_above[e], names[e] + " above");
  }
  std::sort(exits.begin(), exits.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::printf("left the range while running, first through (share of the imagined episodes by step %zu):", steps.size());
  if (exits.empty()) std::printf(" none");
  for (const auto& [share, name] : exits) std::printf(" %s %.3f", name.c_str(), share);
  std::printf("\n");
}

void write_csv(const std::vector<ImaginedEpisodeStep>& steps, const Coordinates& coordinates, const std::string& file) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file);
  out.precision(9);
  out << "step,real_alive,model_alive,diverged,left_range,open_loop_error,closed_loop_error,closed_loop_median,closed_loop_lost,"
         "disagreement,constant_velocity_error,real_return,model_return,return_error,reward_error,continue_error,fallen_running,"
         "unphysical,unphysical_real";
  const bool exits = !steps.empty() && !steps.front().left_below.empty();
  if (exits)
    for (const char* side : {"below", "above"})
      for (const std::string& name : state_entry_names(coordinates)) out << ",left_" << side << "." << name;
  out << "\n";
  std::int64_t t = 0;
  for (const ImaginedEpisodeStep& s : steps) {
    out << ++t << "," << s.real_alive << "," << s.model_alive << "," << s.diverged << "," << s.left_range << ","
        << s.open_loop_error << "," << s.closed_loop_error << "," << s.closed_loop_median << "," << s.closed_loop_lost << ","
        << s.disagreement << "," << s.constant_velocity_error << "," << s.real_return << "," << s.model_return << ","
        << s.return_error << "," << s.reward_error << "," << s.continue_error << "," << s.fallen_running << "," << s.unphysical << ","
        << s.unphysical_real;
    for (double share : s.left_below) out << "," << share;
    for (double share : s.left_above) out << "," << share;
    out << "\n";
  }
  if (!out) throw std::runtime_error("could not write " + file);
}

// Returns what runs once `world eval` is parsed.
std::function<int()> add_world_eval(CLI::App& world, GlobalOptions& global) {
  auto* eval = world.add_subcommand(
      "eval", "Compare the run's world model's imagined episodes with the simulator's from the same start states");
  struct Options {
    std::string run_dir, policy_from, csv;
    std::string checkpoint = "last", policy_checkpoint = "last";
    std::int64_t starts = 64, horizon = 100;
    double range_margin = 0.5;
    std::uint64_t seed = 12345;
  };
  auto o = std::make_shared<Options>();
  eval->add_option("run_dir", o->run_dir, "Run directory of a model-based run")->required()->check(CLI::ExistingDirectory);
  add_checkpoint_option(*eval, o->checkpoint);
  eval->add_option("--starts", o->starts, "Start states: one from each of this many episodes of the policy")
      ->capture_default_str()->check(CLI::PositiveNumber);
  eval->add_option("--horizon", o->horizon, "Steps of each imagined episode")->capture_default_str()->check(CLI::PositiveNumber);
  eval->add_option("--range-margin", o->range_margin,
                   "Count imagined episodes leaving the policy's states' range widened by this multiple of its extent "
                   "(Dyna's data_bounds_margin)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  eval->add_option("--seed", o->seed, "Seed of the episodes the start states come from")->capture_default_str();
  eval->add_option("--policy-from", o->policy_from,
                   "Act with this run's policy instead (the same environment): two models compared along one policy")
      ->check(CLI::ExistingDirectory);
  eval->add_option("--policy-checkpoint", o->policy_checkpoint, "best, last or a file of --policy-from's run")->capture_default_str();
  eval->add_option("--csv", o->csv, "Write every step's figures to this CSV");
  auto* g = &global;
  return [o, g] {
    TrainedRun modelled = load_trained_run(o->run_dir, g->plugins, o->checkpoint);
    const WorldModel& world = world_model_of(modelled);
    const std::filesystem::path acting_dir = o->policy_from.empty() ? std::filesystem::path(o->run_dir) : std::filesystem::path(o->policy_from);
    std::optional<TrainedRun> other;
    if (!o->policy_from.empty()) other.emplace(load_trained_run(acting_dir, g->plugins, o->policy_checkpoint));
    TrainedRun& acting = other ? *other : modelled;
    const EnvironmentSpec& spec = modelled.session->env().spec();
    if (acting.session->env().spec().id != spec.id)
      throw std::invalid_argument("--policy-from's run acts in " + acting.session->env().spec().id + ", the model's in " + spec.id);
    const auto physics = physics_of(modelled.session->env());
    if (!physics) throw std::invalid_argument(spec.id + " has no differentiable physics to compare the model with");
    const PolicyStates states = policy_start_states(acting, acting_dir, o->starts, o->seed, g->plugins);
    const auto steps = compare_imagined_episodes(world, *physics, spec, acting.session->agent(), states.starts, o->horizon,
                                                 widened_range(states.visited, o->range_margin));
    std::cout << "imagined episodes of " << spec.id << " against the simulator: " << o->starts << " start states from the policy of "
              << acting_dir.string() << " (" << acting.checkpoint.filename().string() << "), the world model of " << o->run_dir << " ("
              << modelled.checkpoint.filename().string() << ")\n";
    print_table(steps);
    print_exits(steps, spec.coordinates);
    const ActionJacobianAgreement jacobians = compare_action_jacobians(world, *physics, spec, acting.session->agent(), states.starts);
    std::printf("the next state's response to the action, dx'/du, at the %lld start states (%lld usable): the model's a median "
                "%.3g off the simulator's (relative), cosine %.3f\n",
                static_cast<long long>(o->starts), static_cast<long long>(jacobians.states), jacobians.relative_error, jacobians.cosine);
    if (!o->csv.empty()) write_csv(steps, spec.coordinates, o->csv);
    return int(kOk);
  };
}

}  // namespace

Command add_world(CLI::App& app, GlobalOptions& global) {
  auto* sub = app.add_subcommand("world", "Inspect a run's learned world model");
  sub->require_subcommand(1);
  auto* show = sub->add_subcommand("show", "Print the learned dynamics as equations (models that have them: SINDy)");
  auto run_dir = std::make_shared<std::string>();
  show->add_option("run_dir", *run_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  const std::function<int()> eval = add_world_eval(*sub, global);
  auto* g = &global;
  return {sub, [run_dir, g, show, eval] {
            if (!show->parsed()) return eval();
            const TrainedRun trained = load_trained_run(*run_dir, g->plugins);
            const std::string text = world_model_of(trained).equations();
            if (text.empty())
              throw std::invalid_argument("the run's world model has no equations to show (a network; SINDy models have)");
            std::cout << text << "(" << trained.checkpoint.filename().string() << ")\n";
            return int(kOk);
          }};
}

}  // namespace athletes::cli
