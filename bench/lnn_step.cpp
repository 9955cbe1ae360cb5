// One LNN training step — forward, q̈ from the Euler–Lagrange equation, MSE, backward — for a
// 2-layer softplus Lagrangian L(q, q̇) at the three sizes: closed form in the N + 1
// directions the equation needs (what LNNc runs), closed form in all 2N input directions, and
// batched autograd (double backward); plus the default LNNc world model's fitting step.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/derivatives.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"
#include "worlds/common/networks.hpp"
#include "worlds/common/random_transitions.hpp"
#include "worlds/lnn/euler_lagrange.hpp"
#include "worlds/lnn/mlp_lagrangian.hpp"

using namespace athletes;

namespace {

template <class F>
double median_ms(int runs, F&& f) {
  f();  // warm-up
  std::vector<double> t;
  for (int r = 0; r < runs; ++r) {
    auto s = std::chrono::steady_clock::now();
    f();
    t.push_back(1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - s).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main() {
  apply_thread_count(1);
  struct Size {
    const char* name;
    std::int64_t N, width, B;
    const char* python;
    const char* target;
  };
  const Size sizes[] = {{"Pendulum", 1, 64, 256, "2.2-2.4 ms", "0.6 ms"},
                        {"CartPole", 2, 256, 4096, "211 ms", "140 ms"},
                        {"Hopper", 6, 256, 4096, "493 ms", "300 ms"}};
  std::printf("LNN training step (2-layer softplus Lagrangian, forward + q̈ + MSE + backward), float32, one thread\n");
  std::printf("%-9s %3s %6s %5s %14s %14s %14s %14s %10s\n", "size", "N", "width", "B", "N+1 dirs", "2N dirs", "autograd",
              "Python here", "target");
  for (const auto& s : sizes) {
    ParameterTree owner("test");
    auto gen = at::make_generator<at::CPUGeneratorImpl>(0);
    Mlp net(owner, "L", 2 * s.N, {s.width, s.width}, 1, Activation::softplus, gen);
    auto x = torch::randn({s.B, 2 * s.N});
    auto target = torch::randn({s.B, s.N});
    enum class Path { directional, closed, autograd };
    auto step = [&](Path path) {
      for (auto& p : owner.parameters()) p.mutable_grad().reset();
      const Dense& out = net.layers.back();
      // Closed form in the N + 1 directions the equation needs (what LNNc runs), in all 2N, or autograd.
      LagrangianTerms t =
          path == Path::directional
              ? lagrangian_terms_directional(mlp_scalar_directional(net, out, Jet::variable(x), euler_lagrange_directions(x)), s.N)
          : path == Path::closed
              ? lagrangian_terms(mlp_scalar_derivatives(net, out, Jet::variable(x)), s.N)
              : lagrangian_terms(hessian_autograd([&](const at::Tensor& z) { return net(z).squeeze(1); }, x, true), s.N);
      auto qdd = euler_lagrange_accelerations(t, x.narrow(1, s.N, s.N), {}, 1e-3);
      torch::mse_loss(qdd, target).backward();
    };
    const int runs = s.B > 1000 ? 5 : 50;
    const double directional = median_ms(runs, [&] { step(Path::directional); });
    const double closed = median_ms(runs, [&] { step(Path::closed); });
    const double autograd = median_ms(runs, [&] { step(Path::autograd); });
    std::printf("%-9s %3lld %6lld %5lld %11.3f ms %11.3f ms %11.3f ms %14s %10s\n", s.name, static_cast<long long>(s.N),
                static_cast<long long>(s.width), static_cast<long long>(s.B), directional, closed, autograd, s.python, s.target);
  }
  // The registered LNNc's fitting step at Pendulum size (B = 256), reward and continue heads included.
  BuildContext ctx;
  ctx.logger = logger();
  auto env = Spec<Environment>::from_node(config::parse_yaml("{type: Pendulum-v1, num_envs: 32}", "<bench>"), "env").build(ctx);
  TransitionBuffer buffer;
  buffer.append(random_transitions(*env, 64, 1));
  ctx.env = std::make_shared<EnvironmentSpec>(env->spec());
  ctx.physics = physics_of(*env);
  std::printf("\nLNNc world model, Pendulum, B = 256, one SGD step of dynamics + reward + continue heads\n");
  for (const char* yaml : {"{type: LNNc, mode: full, training: {num_sgd_iters: 20}}",
                           "{type: LNNc, mode: full, architecture: mlp, training: {num_sgd_iters: 20}}"}) {
    auto model = Spec<WorldModel>::from_node(config::parse_yaml(yaml, "<bench>"), "world_model").build(ctx);
    const double ms = median_ms(3, [&] { model->update(buffer, nullptr); }) / 20.0;
    std::printf("  %-70s %8.2f ms\n", yaml, ms);
  }
  return 0;
}
