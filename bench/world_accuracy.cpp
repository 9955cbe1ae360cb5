// World-model accuracy in the thesis's Fig. 4.5/4.6 setup: imagined trajectories of a trained
// agent. Per environment and seed, PPO (its recipe, configs/ppo/<env>.yaml) is trained, the
// trained agent collects the models' training data (its stochastic policy in the real
// environment), and 64 test trajectories of 100 steps are recorded with its deterministic policy
// in the simulator (no termination, no reset). Each model (2 × 128 hidden units) is fitted to the
// data and rolled out open-loop from the trajectories' first states with the recorded inputs; a
// full-mode LNNc gets the agent's actor, whose derivatives are part of its dynamics. Reported:
// the mean over trajectories of the wrapped state error ‖x̂_t − x_t‖ per step, and the energy
// error Σ_t |ΔE − W| with the true energy functions (steps where the simulator clipped a
// velocity are left out: clipping injects energy), beside the simulator's own; medians over seeds.
// The partial LNNc uses the base features (polynomial_degree 1, as configs/agent/world_model/
// lnnc_partial.yaml): with their degree-2 products (ẋ², x·θ̇, …) CartPole's fitted partial LNNc
// left the data open-loop on seeds 1, 2 and 4 of 0–4 (state error after 100 steps 6e6, 274, 35),
// with the base features on none. The full LNNc keeps LBPO's degree 2 (configs/agent/world_model/
// lnnc.yaml): with the base features its Pendulum error doubled (7.4 against 3.6 after 100 steps)
// and CartPole's full-mode divergence stayed. Measured on 2026-12-17 (docs/results/README.md).
//   world_accuracy [--env ID]... [--model LABEL=YAML]... [--seeds 0,1,2] [--iters N]
//                  [--train-steps N] [--out DIR]        (DIR defaults to runs/world_accuracy)
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/collector.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/physics.hpp"
#include "athletes/tools/plot.hpp"
#include "athletes/rollout.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"
#include "athletes/training.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"

using namespace athletes;

namespace {

const std::map<std::string, std::string> kRecipe = {
    {"Pendulum-v1", "ppo/pendulum"}, {"CartPole-v1", "ppo/cartpole"}, {"Acrobot-v1", "ppo/acrobot"}};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? NAN : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

// Trains the agent of `session` with the runner's rollout length for `steps` real steps.
void train(Session& s, std::int64_t rollout_steps, std::int64_t steps, std::uint64_t seed) {
  UpdateContext context;
  Collector collector(s.env(), rollout_steps, s.context().device);
  collector.start(s.env().reset(seed), s.agent());
  for (std::int64_t done = 0; done < steps; done += s.env().spec().num_envs) {
    if (collector.rollout().full()) {
      s.agent().update(collector.rollout(), context);
      collector.rollout().clear();
    }
    collector.step(s.agent());
  }
}

// `steps` batched steps of the agent's stochastic policy in its real environment: x --u--> x'.
Transitions collect(Session& s, std::int64_t steps, std::uint64_t seed) {
  Collector collector(s.env(), steps, s.context().device);
  collector.start(s.env().reset(seed), s.agent());
  while (!collector.rollout().full()) collector.step(s.agent());
  const Rollout& r = collector.rollout();
  const auto& spec = s.env().spec();
  const std::int64_t T = r.size(), B = r.envs(), rows = T * B;
  const at::Tensor applied = r.applied_actions.reshape(spec.action_space.is_discrete() ? std::vector<std::int64_t>{rows} : std::vector<std::int64_t>{rows, -1});
  return {r.states.reshape({rows, -1}).clone(), physical_input(spec, applied).to(at::kDouble).reshape({rows, -1}),
          r.next_states.reshape({rows, -1}).clone(), r.rewards.reshape({rows}).to(at::kDouble),
          1.0 - r.terminated.reshape({rows}).to(at::kDouble)};
}

struct Trajectories {
  at::Tensor states;  // [H + 1, K, 2N] simulator states
  at::Tensor inputs;  // [H, K, U] physical inputs of the agent's deterministic actions
  at::Tensor clipped; // [H, K] bool: the simulator clipped a velocity on this step
};

Trajectories record(Agent& agent, const Physics& physics, const EnvironmentSpec& spec, const at::Tensor& starts, std::int64_t H) {
  torch::NoGradGuard no_grad;
  const std::int64_t N = static_cast<std::int64_t>(spec.coordinates.size());
  std::vector<at::Tensor> xs{starts}, us, clipped;
  at::Tensor x = starts;
  for (std::int64_t t = 0; t < H; ++t) {
    const at::Tensor obs = spec.layout == ObservationLayout::gymnasium ? physics.observe(x).to(at::kFloat) : x.to(at::kFloat);
    const at::Tensor u = physical_input(spec, agent.act_deterministic(obs)).to(at::kDouble).reshape({x.size(0), -1});
    const at::Tensor next = physics.step(x, u);
    at::Tensor at_bound = at::zeros({x.size(0)}, at::kBool);
    for (std::int64_t d = N; d < 2 * N && !spec.state_high.empty(); ++d) {
      const double hi = spec.state_high[d], lo = spec.state_low[d];
      if (std::isfinite(hi)) at_bound = at_bound.logical_or(next.select(1, d).ge(hi * (1 - 1e-12)));
      if (std::isfinite(lo)) at_bound = at_bound.logical_or(next.select(1, d).le(lo * (1 - 1e-12)));
    }
    xs.push_back(next);
    us.push_back(u);
    clipped.push_back(at_bound);
    x = next;
  }
  return {at::stack(xs), at::stack(us), at::stack(clipped)};
}

struct Curves {
  std::vector<double> state_error;   // per step, mean over trajectories
  std::vector<double> energy_error;  // per step, mean over trajectories of Σ_{s≤t} |ΔE − W|
  double diverged = 0;               // fraction of trajectories with a non-finite state
};

using StepFn = std::function<at::Tensor(const at::Tensor&, const at::Tensor&)>;

Curves open_loop(const StepFn& step, const Physics& physics, const Coordinates& coords, const Trajectories& tr) {
  torch::NoGradGuard no_grad;
  Curves c;
  const std::int64_t H = tr.inputs.size(0);
  at::Tensor x = tr.states[0].clone();
  at::Tensor energy = at::zeros({x.size(0)}, at::kDouble);
  at::Tensor finite = at::ones({x.size(0)}, at::kBool);
  auto E = [&](const at::Tensor& s) { return physics.kinetic_energy(s) + physics.potential_energy(s); };
  for (std::int64_t t = 0; t < H; ++t) {
    const at::Tensor u = tr.inputs[t];
    const at::Tensor next = step(x, u).to(at::kDouble);
    finite = finite.logical_and(next.isfinite().all(1));
    if (physics.has_energy()) {
      at::Tensor balance = (E(next) - E(x) - physics.actuator_work(x, u, next)).abs();
      balance = at::where(balance.isfinite(), balance, at::full_like(balance, INFINITY));
      energy += at::where(tr.clipped[t], at::zeros_like(balance), balance);
    }
    x = next;
    const at::Tensor err = wrap_angles(x - tr.states[t + 1], coords).pow(2).sum(1).sqrt();
    c.state_error.push_back(at::where(err.isfinite(), err, at::full_like(err, INFINITY)).mean().item<double>());
    c.energy_error.push_back(energy.mean().item<double>());
  }
  c.diverged = 1.0 - finite.to(at::kDouble).mean().item<double>();
  return c;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, sep);) out.push_back(part);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  apply_thread_count(1);
  std::vector<std::string> envs;
  std::vector<std::pair<std::string, std::string>> models;
  std::vector<std::uint64_t> seeds{0, 1, 2};
  std::int64_t iters = 3000, train_steps = 100000, horizon = 100, trajectories = 64;
  std::string out_dir = "runs/world_accuracy";  // runs/ is ignored by git
  const char* usage =
      "usage: world_accuracy [--env ID]... [--model LABEL=YAML]... [--seeds 0,1,2] [--iters N] [--train-steps N] [--out DIR]\n";
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("%s", usage);
      return 0;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "world_accuracy: %s needs a value\n%s", a.c_str(), usage);
      return 2;
    }
    const std::string v = argv[i + 1];
    try {
      if (a == "--env") envs.push_back(v);
      else if (a == "--model" && v.find('=') != std::string::npos) models.emplace_back(v.substr(0, v.find('=')), v.substr(v.find('=') + 1));
      else if (a == "--iters") iters = std::stoll(v);
      else if (a == "--train-steps") train_steps = std::stoll(v);
      else if (a == "--out") out_dir = v;
      else if (a == "--seeds") {
        seeds.clear();
        for (const auto& s : split(v, ',')) seeds.push_back(std::stoull(s));
      } else {
        std::fprintf(stderr, "world_accuracy: unknown option or bad value: %s %s\n%s", a.c_str(), v.c_str(), usage);
        return 2;
      }
    } catch (const std::logic_error&) {  // std::stoll's invalid_argument / out_of_range
      std::fprintf(stderr, "world_accuracy: %s expects a number, not '%s'\n%s", a.c_str(), v.c_str(), usage);
      return 2;
    }
  }
  if (envs.empty()) envs = {"Pendulum-v1", "CartPole-v1", "Acrobot-v1"};
  if (models.empty())
    models = {{"MLP", "{type: MLP, hidden: [128, 128], activation: relu, predicts: next_state}"},
              {"BlockNet", "{type: BlockNet, hidden: [128, 128], dropout: 0.1}"},
              {"LNNc-partial", "{type: LNNc, mode: partial, architecture: mlp, hidden: [128, 128], polynomial_degree: 1, mass_penalty: 10.0, training: {huber_delta: 1.0}}"},
              {"LNNc-full", "{type: LNNc, mode: full, architecture: mlp, hidden: [128, 128], polynomial_degree: 2, mass_penalty: 10.0, training: {huber_delta: 1.0}}"}};
  std::filesystem::create_directories(out_dir);
  for (const auto& id : envs) {
    // state_error[model][seed][t], energy_error[model][seed][t]
    std::vector<std::vector<std::vector<double>>> state(models.size() + 1), energy(models.size() + 1);
    std::vector<std::vector<double>> fit_seconds(models.size()), diverged(models.size());
    bool has_energy = false;
    for (const auto seed : seeds) {
      LoadedRun run = load_run(kRecipe.at(id), {"seed=" + std::to_string(seed), "env.num_envs=32"});
      Session session(run);
      const std::int64_t T = std::stoll(run.config.runner.to_node().find("rollout_steps")->text());
      train(session, T, train_steps, seed);
      const auto& spec = session.env().spec();
      const auto physics = physics_of(session.env());
      has_energy = physics->has_energy();
      TransitionBuffer data;
      data.append(collect(session, 625, seed + 100));  // 20,000 transitions of the trained agent
      auto starts_env = Spec<Environment>::from_node(
          config::parse_yaml("{type: " + id + ", num_envs: " + std::to_string(trajectories) + "}", "<bench>"), "env");
      BuildContext sctx = session.context().child("test_starts");
      auto starts = starts_env.build(sctx);
      starts->reset(seed + 200);
      const Trajectories tr = record(session.agent(), *physics, spec, physical(*starts).state(), horizon);
      const Curves sim = open_loop([&](const at::Tensor& x, const at::Tensor& u) { return physics->step(x, u); }, *physics,
                                   spec.coordinates, tr);
      energy.back().push_back(sim.energy_error);
      std::printf("%s seed %llu: PPO trained %lld steps; %lld transitions of its policy; %lld SGD steps per model; "
                  "simulator Σ|ΔE − W| %.4g; clipped steps %lld\n",
                  id.c_str(), static_cast<unsigned long long>(seed), static_cast<long long>(train_steps),
                  static_cast<long long>(data.size()), static_cast<long long>(iters), sim.energy_error.back(),
                  static_cast<long long>(tr.clipped.sum().item<std::int64_t>()));
      for (std::size_t m = 0; m < models.size(); ++m) {
        BuildContext mctx = session.context().child("world_model");
        mctx.seed = seed;
        mctx.env = std::make_shared<EnvironmentSpec>(spec);
        mctx.physics = physics;
        config::Node node = config::parse_yaml(models[m].second, "<model>");
        if (!node.find("training")) node.set("training", config::parse_yaml("{}", "<model>"));
        node.find("training")->set("num_sgd_iters", config::Node::scalar(std::to_string(iters)));
        auto model = Spec<WorldModel>::from_node(node, "world_model").build(mctx);
        const Actor* actor = session.agent().actor();
        const auto t0 = std::chrono::steady_clock::now();
        const Metrics fit = model->update(data, actor);
        fit_seconds[m].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        const Curves c = open_loop([&](const at::Tensor& x, const at::Tensor& u) { return model->dynamics(x, u, actor); },
                                   *physics, spec.coordinates, tr);
        state[m].push_back(c.state_error);
        energy[m].push_back(c.energy_error);
        diverged[m].push_back(c.diverged);
        std::printf("  %-14s fit %6.1f s  state error @10 %9.3g @100 %9.3g  Σ|ΔE − W| %9.3g  diverged %.2f  non-finite rows %g\n",
                    models[m].first.c_str(), fit_seconds[m].back(), c.state_error[9], c.state_error.back(),
                    c.energy_error.back(), c.diverged, fit.count("non_finite_rows") ? fit.at("non_finite_rows") : 0.0);
        std::fflush(stdout);
      }
    }
    // Medians over seeds, per step, into CSVs and plots.
    const std::string state_csv = out_dir + "/" + id + "_rollout_error.csv", energy_csv = out_dir + "/" + id + "_energy_error.csv";
    std::ofstream sc(state_csv), ec(energy_csv);
    sc << "step";
    ec << "step,simulator";
    for (const auto& m : models) {
      sc << "," << m.first;
      ec << "," << m.first;
    }
    sc << "\n";
    ec << "\n";
    auto at_step = [](const std::vector<std::vector<double>>& runs, std::size_t t) {
      std::vector<double> v;
      for (const auto& r : runs) v.push_back(r[t]);
      return median(v);
    };
    for (std::size_t t = 0; t < static_cast<std::size_t>(horizon); ++t) {
      sc << t + 1;
      ec << t + 1 << "," << at_step(energy.back(), t);
      for (std::size_t m = 0; m < models.size(); ++m) {
        sc << "," << at_step(state[m], t);
        ec << "," << at_step(energy[m], t);
      }
      sc << "\n";
      ec << "\n";
    }
    sc.close();
    ec.close();
    std::printf("\n%s, medians over %zu seeds:\n| model | state error @10 | state error @100 | Σ|ΔE − W| over 100 steps | diverged | fit s |\n|---|---|---|---|---|---|\n",
                id.c_str(), seeds.size());
    const std::size_t last = static_cast<std::size_t>(horizon - 1);
    for (std::size_t m = 0; m < models.size(); ++m)
      std::printf("| %s | %.3g | %.3g | %.3g | %.2f | %.0f |\n", models[m].first.c_str(), at_step(state[m], 9), at_step(state[m], last),
                  at_step(energy[m], last), median(diverged[m]), median(fit_seconds[m]));
    std::printf("| simulator | 0 | 0 | %.3g | 0 | - |\n", at_step(energy.back(), last));
    try {
      plot_csv_columns(state_csv, out_dir + "/" + id + "_rollout_error.png",
                       id + ": open-loop state error, trained agent (64 trajectories, median of seeds)", "step",
                       "mean |model state − simulator state|", true);
      if (has_energy)
        plot_csv_columns(energy_csv, out_dir + "/" + id + "_energy_error.png",
                         id + ": energy error, trained agent (64 trajectories, median of seeds)", "step",
                         "mean cumulative |dE - W|", true);
      std::printf("curves: %s/%s_{rollout,energy}_error.{csv,png}\n", out_dir.c_str(), id.c_str());
    } catch (const std::exception& e) {
      std::printf("no curves drawn: %s\n", e.what());
    }
  }
  return 0;
}
