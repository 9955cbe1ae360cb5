// One LNN training step — forward, q̈ from the Euler–Lagrange equation, MSE, backward — for a
// 2-layer softplus Lagrangian L(q, q̇) at the three sizes: closed form in the N + 1
// directions the equation needs (what LNNc runs), closed form in all 2N input directions, and
// batched autograd (double backward), and the host kernels LNNc fits with on CPU float32
// (host_lagrangian_fit.hpp: their loss is the state error after one semi-implicit Euler step
// instead of q̈'s, the same products); plus the default LNNc world model's fitting step.
// Beside each timing: the step's matrix-product FLOPs (counted below for the N + 1-direction
// path), the time they take at host_gemm's rate measured in this run on the step's dominant
// product shape (the FLOP bound; at::mm's rate, OpenBLAS's, printed beside), and PyTorch 1.13's
// batched double-backward measured on this machine (bench/python/lnn_step_torch.py re-measures it).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "athletes/agent.hpp"
#include "peer_figures.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/numerics/derivatives.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/numerics/host_gemm.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"
#include "worlds/common/networks.hpp"
#include "worlds/common/random_transitions.hpp"
#include "worlds/lnn/euler_lagrange.hpp"
#include "worlds/lnn/host_lagrangian_fit.hpp"
#include "worlds/lnn/mlp_lagrangian.hpp"
#include "gemm_rate.hpp"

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

// Multiply-adds of the matrix products in one N + 1-direction step of a 2-layer Lagrangian
// (mlp_lagrangian.cpp's `contract`, then the backward pass). Forward: each hidden layer maps the
// value and the K = N + 1 directions stacked, B(1 + K) rows; the two J diag Jᵀ Hessian terms
// (B·K²·W each); the adjoint sweep back through both weights. Backward: a product whose operands
// both need gradients costs two more of its size; the first layer's input needs none (one).
// The N × N solve and the elementwise passes are not counted (they are O(B·W), not O(B·W²)).
double step_multiply_adds(double N, double W, double B) {
  const double K = N + 1, D = 2 * N;
  const double layer1 = B * (1 + K) * D * W, layer2 = B * (1 + K) * W * W;
  const double hessian = 2 * B * K * K * W, sweep = B * W * W + B * W * D, gradient = B * D * D;
  const double forward = layer1 + layer2 + hessian + sweep + gradient;
  const double backward = layer1 + 2 * (layer2 + hessian + sweep + gradient);
  return forward + backward;
}

// GFLOP/s of at::mm on [rows, inner] × [inner, cols], float32, one thread: the rate the FLOP
// bound divides by (measured here, so the bound moves with the machine's load like the timings).
double sgemm_gflops(std::int64_t rows, std::int64_t inner, std::int64_t cols) {
  auto a = torch::randn({rows, inner}), b = torch::randn({inner, cols});
  at::Tensor c = at::mm(a, b);
  const int reps = std::max<int>(3, static_cast<int>(2e9 / (2.0 * rows * inner * cols)));
  const double ms = median_ms(5, [&] {
    for (int r = 0; r < reps; ++r) at::mm_out(c, a, b);
  });
  return 2.0 * rows * inner * cols * reps / (ms * 1e-3) / 1e9;
}

}  // namespace

namespace {
std::string fmt_ms(double ms) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f ms", ms);
  return b;
}
}  // namespace

int main() {
  apply_thread_count(1);
  struct Size {
    const char* name;
    std::int64_t N, width, B;
    double python_ms;  // recorded: see below
    const char* target;
  };
  // "PyTorch": PyTorch 1.13 (Debian's python3-torch), the same step by batched double backward
  // (bench/python/lnn_step_torch.py), run now where python3-torch is installed; else the figures
  // recorded on this machine on 2026-12-22 (issue #38), labelled so.
  // Targets (#16): ≤ 0.6 ms at Pendulum size, ≤ 1.5× the FLOP bound at CartPole and Hopper sizes.
  const Size sizes[] = {{"Pendulum", 1, 64, 256, 1.58, "0.6 ms"},
                        {"CartPole", 2, 256, 4096, 167, "1.5x bound"},
                        {"Hopper", 6, 256, 4096, 434, "1.5x bound"}};
  std::optional<std::string> torch_out;
  if (bench::python_has("torch")) torch_out = bench::run_script(bench::python() + " " ATHLETES_BENCH_SOURCE "/bench/python/lnn_step_torch.py");
  std::printf("PyTorch's step: %s\n", torch_out ? "measured now (bench/python/lnn_step_torch.py)"
                                                : "not installed here: the figures recorded on 2026-12-22 (issue #38, this machine), marked 'rec'");
  std::printf("LNN training step (2-layer softplus Lagrangian, forward + q̈ + MSE + backward), float32, one thread\n");
  std::printf("%-9s %3s %6s %5s %14s %14s %14s %14s %14s %10s %8s %9s %9s %11s %8s %8s\n", "size", "N", "width", "B", "N+1 dirs",
              "2N dirs", "autograd", "host", "PyTorch", "target", "GFLOP", "mm GF/s", "host GF/s", "FLOP bound", "x bound", "host x");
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
    // The host kernels on the same network: the input is x itself (∂z/∂x = I, no curvature).
    const std::int64_t D = 2 * s.N;
    const at::Tensor tangents = euler_lagrange_directions(x).transpose(1, 2).contiguous();
    const at::Tensor jacobian_q = at::eye(D, s.N, x.options()).expand({s.B, D, s.N}).contiguous();
    const at::Tensor x_next = torch::randn({s.B, D}), scale = at::ones({D});
    const at::Tensor angles = at::zeros({D}, at::kBool);
    std::vector<at::Tensor> grad_buffers;
    std::vector<HostLagrangianLayer<float>> hidden;
    for (std::size_t l = 0; l + 1 < net.layers.size(); ++l) {
      const Dense& d = net.layers[l];
      grad_buffers.push_back(at::zeros_like(d.W));
      grad_buffers.push_back(at::zeros_like(d.b));
      hidden.push_back({d.W.data_ptr<float>(), d.b.data_ptr<float>(), d.W.size(0), d.W.size(1),
                        grad_buffers[grad_buffers.size() - 2].data_ptr<float>(), grad_buffers.back().data_ptr<float>()});
    }
    const at::Tensor head = net.layers.back().W.sum(0).detach().contiguous(), grad_head = at::zeros_like(head);
    HostLagrangianProblem problem;
    problem.rows = s.B;
    problem.features = D;
    problem.coordinates = s.N;
    problem.dt = 0.05;
    problem.mass_regularizer = 1e-3;
    const HostLagrangianInputs<float> inputs{x.data_ptr<float>(), tangents.data_ptr<float>(), nullptr, jacobian_q.data_ptr<float>(),
                                             x.data_ptr<float>(), x_next.data_ptr<float>(), scale.data_ptr<float>(), angles.data_ptr<bool>()};
    const int runs = s.B > 1000 ? 5 : 50;
    const double host = median_ms(runs, [&] {
      for (auto& g : grad_buffers) g.zero_();
      host_lagrangian_fit<float>(problem, inputs, hidden, head.data_ptr<float>(), grad_head.data_ptr<float>());
    });
    const double directional = median_ms(runs, [&] { step(Path::directional); });
    const double closed = median_ms(runs, [&] { step(Path::closed); });
    const double autograd = median_ms(runs, [&] { step(Path::autograd); });
    const double gflop = 2 * step_multiply_adds(s.N, s.width, s.B) / 1e9;
    // The second layer's stacked product, on host_gemm (what the host path runs; at::mm's beside).
    const double rate = bench::host_gemm_gflops(host_gemm_kernel(), s.B * (s.N + 2), s.width, s.width);
    const double mm_rate = sgemm_gflops(s.B * (s.N + 2), s.width, s.width);
    const double bound = gflop / rate * 1e3;
    const std::optional<double> now = torch_out ? bench::number_after(*torch_out, s.name, ": ") : std::nullopt;
    const std::string python = now ? fmt_ms(*now) : fmt_ms(s.python_ms) + " rec";
    std::printf("%-9s %3lld %6lld %5lld %11.3f ms %11.3f ms %11.3f ms %11.3f ms %14s %10s %8.3f %9.1f %9.1f %8.3f ms %7.2fx %7.2fx\n", s.name,
                static_cast<long long>(s.N), static_cast<long long>(s.width), static_cast<long long>(s.B), directional, closed,
                autograd, host, python.c_str(), s.target, gflop, mm_rate, rate, bound, directional / bound, host / bound);
  }
  // The registered LNNc's fitting step at Pendulum size (B = 256), reward and continue heads included.
  BuildContext ctx;
  ctx.logger = logger();
  auto env = Spec<Environment>::from_node(config::parse_yaml("{type: Pendulum-v1, num_envs: 32}", "<bench>"), "env").build(ctx);
  TransitionBuffer buffer;
  buffer.append(random_transitions(*env, 64, 1));
  ctx.env = std::make_shared<EnvironmentSpec>(env->spec());
  ctx.physics = physics_of(*env);
  // Full mode differentiates through the acting policy: a PPO agent's (untrained) actor.
  auto agent = Spec<Agent>::from_node(config::parse_yaml("{type: PPO}", "<bench>"), "agent").build(ctx);
  std::printf("\nLNNc world model, Pendulum, B = 256, one SGD step of dynamics + reward + continue heads (PPO actor inside L)\n");
  for (const char* yaml : {"{type: LNNc, mode: full, training: {num_sgd_iters: 20}}",
                           "{type: LNNc, mode: full, architecture: mlp, training: {num_sgd_iters: 20}}"}) {
    auto model = Spec<WorldModel>::from_node(config::parse_yaml(yaml, "<bench>"), "world_model").build(ctx);
    const double ms = median_ms(3, [&] { model->update(buffer, agent->actor()); }) / 20.0;
    std::printf("  %-70s %8.2f ms\n", yaml, ms);
  }
  return 0;
}
