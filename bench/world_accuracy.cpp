// The world-model accuracy table (issue: LNNc beside MLP and BlockNet, thesis Fig. 4.5/4.6):
// each model is fitted to 20k random-action transitions of an environment, then measured on
// held-out transitions (one-step RMSE per state dimension, beside the constant-velocity
// predictor x' = (q + δt q̇, q̇)), on 64 open-loop rollouts of 100 steps against the simulator
// (state error), and on the energy balance |ΔE − W| along the imagined trajectories.
//   world_accuracy [--env ID]... [--model YAML]... [--iters N] [--out DIR]   (DIR defaults to runs/world_accuracy)
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/plot.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/common/random_transitions.hpp"

using namespace athletes;

namespace {

struct Rollouts {
  std::vector<double> state_error;   // mean over trajectories, per step
  std::vector<double> energy_curve;  // mean over trajectories of Σ_{s≤t} |ΔE − W|, per step
  double energy_error = 0;           // mean over trajectories of Σ_t |ΔE − W|
};

Rollouts rollout(const Physics& physics, const std::function<at::Tensor(const at::Tensor&, const at::Tensor&)>& step,
                 const at::Tensor& start, const at::Tensor& inputs, const Coordinates& coords) {
  torch::NoGradGuard no_grad;
  Rollouts r;
  at::Tensor xm = start.clone(), xs = start.clone();
  at::Tensor energy = at::zeros({start.size(0)}, at::kDouble);
  for (std::int64_t t = 0; t < inputs.size(0); ++t) {
    const at::Tensor u = inputs[t];
    const at::Tensor xm_next = step(xm, u).to(at::kDouble), xs_next = physics.step(xs, u);
    if (physics.has_energy()) {
      auto E = [&](const at::Tensor& x) { return physics.kinetic_energy(x) + physics.potential_energy(x); };
      auto balance = (E(xm_next) - E(xm) - physics.actuator_work(xm, u, xm_next)).abs();
      energy += at::where(balance.isfinite(), balance, at::full_like(balance, INFINITY));
    }
    xm = xm_next;
    xs = xs_next;
    auto err = wrap_angles(xm - xs, coords).pow(2).sum(1).sqrt();
    r.state_error.push_back(err.mean().item<double>());
    r.energy_curve.push_back(energy.mean().item<double>());
  }
  r.energy_error = energy.mean().item<double>();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  apply_thread_count(1);
  std::vector<std::string> envs, models;
  std::int64_t iters = 3000;
  std::string out_dir = "runs/world_accuracy";  // runs/ is ignored by git
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--env") envs.push_back(argv[i + 1]);
    else if (a == "--model") models.push_back(argv[i + 1]);
    else if (a == "--iters") iters = std::stoll(argv[i + 1]);
    else if (a == "--out") out_dir = argv[i + 1];
  }
  if (envs.empty()) envs = {"Pendulum-v1", "CartPole-v1"};
  if (models.empty()) models = {"{type: MLP}", "{type: BlockNet}", "{type: LNNc}"};
  std::filesystem::create_directories(out_dir);
  for (const auto& id : envs) {
    BuildContext ctx;
    ctx.logger = logger();
    auto env_spec = Spec<Environment>::from_node(config::parse_yaml("{type: " + id + ", num_envs: 32}", "<bench>"), "env");
    auto env = env_spec.build(ctx);
    const auto physics = physics_of(*env);
    const Transitions train = random_transitions(*env, 625, 1);     // 20,000 transitions
    const Transitions held_out = random_transitions(*env, 125, 2);  // 4,000
    TransitionBuffer buffer;
    buffer.append(train);
    const auto& coords = env->spec().coordinates;
    const std::int64_t N = static_cast<std::int64_t>(coords.size());
    // The constant-velocity predictor.
    const double dt = env->spec().dt;
    auto cv_next = at::cat({held_out.x.narrow(1, 0, N) + dt * held_out.x.narrow(1, N, N), held_out.x.narrow(1, N, N)}, 1);
    const at::Tensor cv_mse = wrap_angles(cv_next - held_out.x_next, coords).pow(2).mean(0);
    // Rollout inputs: 64 held-out starts, random physical inputs held for 100 steps each.
    auto gen = at::make_generator<at::CPUGeneratorImpl>(3);
    const at::Tensor starts = held_out.x.index_select(0, at::randperm(held_out.size(), gen, at::kLong).narrow(0, 0, 64));
    const at::Tensor inputs = train.u.index_select(0, at::randint(train.size(), {100 * 64}, gen, at::kLong)).reshape({100, 64, -1});
    std::printf("\n%s: %lld training / %lld held-out random-action transitions, %lld SGD steps of 256\n", id.c_str(),
                static_cast<long long>(train.size()), static_cast<long long>(held_out.size()), static_cast<long long>(iters));
    std::printf("%-44s %8s", "model", "fit s");
    for (std::int64_t d = 0; d < 2 * N; ++d) std::printf(" %10s", ("rmse " + env->spec().state_names[d]).c_str());
    std::printf(" %9s %9s %11s %11s\n", "vs cv", "err@100", "mean err", "|dE-W| sum");
    std::printf("%-44s %8s", "constant velocity", "-");
    for (std::int64_t d = 0; d < 2 * N; ++d) std::printf(" %10.4g", std::sqrt(cv_mse[d].item<double>()));
    std::printf(" %9s\n", "1.000");
    const std::string state_csv = out_dir + "/" + id + "_rollout_error.csv", energy_csv = out_dir + "/" + id + "_energy_error.csv";
    std::ofstream csv(state_csv), ecsv(energy_csv);
    csv << "step";
    ecsv << "step,simulator";
    std::vector<Rollouts> curves;
    const auto simulator = rollout(*physics, [&](const at::Tensor& x, const at::Tensor& u) { return physics->step(x, u); },
                                   starts, inputs, coords);
    for (const auto& model_yaml : models) {
      BuildContext mctx = ctx.child("world_model");
      mctx.env = std::make_shared<EnvironmentSpec>(env->spec());
      mctx.physics = physics;
      config::Node node = config::parse_yaml(model_yaml, "<model>");
      if (!node.find("training")) node.set("training", config::parse_yaml("{}", "<model>"));
      node.find("training")->set("num_sgd_iters", config::Node::scalar(std::to_string(iters)));
      auto spec = Spec<WorldModel>::from_node(node, "world_model");
      auto model = spec.build(mctx);
      const auto t0 = std::chrono::steady_clock::now();
      Metrics m = model->update(buffer, nullptr);
      const double fit = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      auto* learned = dynamic_cast<LearnedWorld*>(model.get());
      const at::Tensor mse = learned->one_step_error(held_out).to(at::kDouble);
      std::printf("%-44s %8.1f", model_yaml.substr(0, 44).c_str(), fit);
      for (std::int64_t d = 0; d < 2 * N; ++d) std::printf(" %10.4g", std::sqrt(mse[d].item<double>()));
      const double ratio = std::sqrt(mse[2 * N - 1].item<double>() / cv_mse[2 * N - 1].item<double>());
      auto r = rollout(*physics, [&](const at::Tensor& x, const at::Tensor& u) { return model->dynamics(x, u, nullptr); },
                       starts, inputs, coords);
      double mean_err = 0;
      for (double e : r.state_error) mean_err += e / static_cast<double>(r.state_error.size());
      std::printf(" %9.3f %9.3g %11.3g %11.3g   (non-finite rows %g)\n", ratio, r.state_error.back(), mean_err, r.energy_error,
                  m["non_finite_rows"]);
      const std::string label = model_yaml.substr(0, model_yaml.find(',')) + (model_yaml.find(',') == std::string::npos ? "" : "}");
      csv << "," << label;
      ecsv << "," << label;
      curves.push_back(r);
      std::fflush(stdout);
    }
    std::printf("%-44s %8s %*s |dE-W| sum %.3g (the simulator's own integration error)\n", "simulator", "-",
                static_cast<int>(11 * 2 * N + 32), "", simulator.energy_error);
    csv << "\n";
    ecsv << "\n";
    for (std::size_t t = 0; t < 100; ++t) {
      csv << t + 1;
      ecsv << t + 1 << "," << simulator.energy_curve[t];
      for (const auto& c : curves) {
        csv << "," << c.state_error[t];
        ecsv << "," << c.energy_curve[t];
      }
      csv << "\n";
      ecsv << "\n";
    }
    csv.close();
    ecsv.close();
    // The thesis's Fig. 4.5/4.6: state error and energy error along the imagined trajectories.
    try {
      plot_csv_columns(state_csv, out_dir + "/" + id + "_rollout_error.png", id + ": open-loop state error (64 rollouts)",
                       "step", "mean |x_model - x_sim|", true);
      if (physics->has_energy())
        plot_csv_columns(energy_csv, out_dir + "/" + id + "_energy_error.png", id + ": energy error (64 rollouts)", "step",
                         "mean cumulative |dE - W|", true);
      std::printf("curves: %s/%s_{rollout,energy}_error.{csv,png}\n", out_dir.c_str(), id.c_str());
    } catch (const std::exception& e) {
      std::printf("no curves drawn: %s\n", e.what());
    }
  }
  return 0;
}
