// LNNc's fit where the fused host kernels do not serve it — RK4, or generalised forces (B·u, the
// force network) with any integrator — on the host stages (host_lagrangian_stage: q̈ as an
// autograd function, also of the parameters and the force; the actor's and the input's jets
// differentiable in the stage state) against the ATen reference: the same loss, gradient and
// mass diagnostics for every mode, activation and loss on N = 1 and N = 2, with the mass penalty
// active on some rows; rows whose prediction is not finite are left out alike.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <limits>

#include "athletes/transition_buffer.hpp"
#include "support/host_lagrangian_cases.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

std::string staged_model(const std::string& mode, const std::string& activation, const std::string& precision, const std::string& loss,
                         bool host, const std::string& integrator = "rk4", const std::string& forces = "") {
  return "{type: LNNc, mode: " + mode + ", architecture: mlp, hidden: [32, 24], activation: " + activation + ", integrator: " + integrator +
         forces + ", mass_penalty: 10.0, velocity_regularizer: 0.05, training: {precision: " + precision + ", " + loss +
         ", host_kernels: " + (host ? "true" : "false") + "}}";
}

// The integrators and generalised forces the stages serve: RK4 plain and forced, a one-stage
// integrator forced (plain, it is the fused kernels').
const std::vector<std::pair<std::string, std::string>> staged_cases{
    {"rk4", ""}, {"rk4", ", action_input: both, generalized: true"}, {"semi_implicit_euler", ", action_input: both, generalized: true"},
    {"euler", ", generalized: true"}, {"semi_implicit_euler", ", action_input: both"}};

}  // namespace

TEST_CASE("LNNc's fit on the host stages (RK4, generalised forces) gives the reference's loss and gradient", "[worlds][lnnc][host]") {
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1"}) {
    auto env = make_env("{type: " + id + ", num_envs: 16}");
    const Transitions batch = random_transitions(*env, 4, 21);  // 64 rows
    const auto nets32 = steep_policy(*env, 8, at::kFloat), nets64 = steep_policy(*env, 8, at::kDouble);
    const PolicyActor actor32(*nets32), actor64(*nets64);
    for (const auto& [integrator, forces] : staged_cases) {
      // Pendulum's random partial models under RK4 with a force blow up on this batch (losses of
      // 1e6 and 1e15; float64 paths then agree to 2e-10 and 4e-10, float32 ones not at all):
      // measured, too ill-conditioned for any float32 comparison. RK4 with forces on CartPole and
      // Acrobot (whose simulator integrates with RK4), the one-stage ones on all three.
      if (id == "Pendulum-v1" && integrator == "rk4" && !forces.empty()) continue;
      for (const std::string mode : {"partial", "full"})
        for (const std::string activation : {"softplus", "tanh"})
          for (const std::string loss : {"huber_delta: 0.5", "normalize: true"}) {
            INFO(id << ": " << staged_model(mode, activation, "float64", loss, true, integrator, forces));
            auto gradient = [&](const std::string& precision, bool host) {
              auto model = make_model(staged_model(mode, activation, precision, loss, host, integrator, forces), *env, 3);
              const auto g = dynamic_cast<LearnedWorld&>(*model).dynamics_gradient(batch, precision == "float64" ? &actor64 : &actor32, false);
              REQUIRE(g);
              return std::make_pair(g->first, g->second.to(at::kDouble));
            };
            const auto [host_loss, host] = gradient("float64", true);
            const auto [reference_loss, reference] = gradient("float64", false);
            INFO("loss " << host_loss << " / " << reference_loss << " (relative " << std::abs(host_loss - reference_loss) / std::abs(reference_loss) << ")" << ", gradient " << relative(host, reference) << " of "
                         << reference.norm().item<double>());
            CHECK(reference.norm().item<double>() > 0);
            CHECK(std::abs(host_loss - reference_loss) <= 1e-10 * std::abs(reference_loss));
            CHECK(relative(host, reference) <= 1e-8);
            CHECK(relative(host, reference) > 0);  // another path's rounding: the host stages did compute it
            // float32 against the float64 truth, for gross errors only (see host_lagrangian_fit_test:
            // third derivatives in float32 on these steep cases, which RK4's stages amplify), beside
            // the float32 reference's own distance. Measured: the host path's gradient within
            // 3e-5–4.3e-2 (the reference's 3e-5–2.4e-2), its loss within 3e-7–1.7e-2 (2e-7–8.6e-3).
            // Which path comes out closer is rounding luck on these ill-conditioned cases: with
            // host_gemm's AVX-512 kernel, per product as accurate as OpenBLAS's (rms 1.4e-7 of the
            // product both), the host path's distance was up to 5.5x the reference's (3.6x on
            // OpenBLAS) on Acrobot, below it on others. A missing or wrong term is O(1).
            const auto [host32_loss, host32] = gradient("float32", true);
            const auto [reference32_loss, reference32] = gradient("float32", false);
            const double host_error = relative(host32, reference), reference_error = relative(reference32, reference);
            const double host_loss_error = std::abs(host32_loss - reference_loss) / std::abs(reference_loss);
            const double reference_loss_error = std::abs(reference32_loss - reference_loss) / std::abs(reference_loss);
            INFO("float32: loss " << host_loss_error << " (reference " << reference_loss_error << "), gradient " << host_error
                                  << " (reference " << reference_error << ")");
            CHECK(host_loss_error <= 10 * reference_loss_error + 1e-3);
            CHECK(host_error <= 10 * reference_error + 1e-3);
          }
    }
  }
}

TEST_CASE("LNNc's RK4 host stages leave out the rows the reference leaves out and report its mass diagnostics", "[worlds][lnnc][host]") {
  auto env = make_env("{type: Acrobot-v1, num_envs: 16}");
  Transitions batch = random_transitions(*env, 4, 22);
  const auto nets = steep_policy(*env, 9, at::kDouble);
  const PolicyActor actor(*nets);
  // A row whose state is not finite gives a NaN prediction on both paths: it is counted and left out.
  batch.x[5][1] = std::numeric_limits<double>::quiet_NaN();
  auto host = make_model(staged_model("full", "softplus", "float64", "huber_delta: 0.5", true), *env, 3);
  auto reference = make_model(staged_model("full", "softplus", "float64", "huber_delta: 0.5", false), *env, 3);
  TransitionBuffer data;
  data.append(batch);
  // update()'s first step: the normalisation, one SGD step on the whole batch, its metrics.
  for (auto* m : {&host, &reference}) {
    auto& world = dynamic_cast<LearnedWorld&>(**m);
    REQUIRE(world.dynamics_gradient(batch.rows(at::arange(6, 64)), &actor, false));  // normalised without the bad row
  }
  const auto h = dynamic_cast<LearnedWorld&>(*host).dynamics_gradient(batch, &actor, false);
  const auto r = dynamic_cast<LearnedWorld&>(*reference).dynamics_gradient(batch, &actor, false);
  REQUIRE(h);
  REQUIRE(r);
  CHECK(h->second.isfinite().all().item<bool>());
  CHECK(r->second.isfinite().all().item<bool>());
  CHECK(std::abs(h->first - r->first) <= 1e-10 * std::abs(r->first));
  CHECK(relative(h->second.to(at::kDouble), r->second.to(at::kDouble)) <= 1e-8);
  // The fit's metrics: the loss, the mass matrix's indefinite fraction and the penalty.
  TransitionBuffer finite_data;
  finite_data.append(batch.rows(at::arange(6, 64)));
  const Metrics mh = make_model(staged_model("full", "tanh", "float64", "num_sgd_iters: 3, batch_size: 32", true), *env, 3)->update(finite_data, &actor);
  const Metrics mr = make_model(staged_model("full", "tanh", "float64", "num_sgd_iters: 3, batch_size: 32", false), *env, 3)->update(finite_data, &actor);
  for (const std::string key : {"dynamics_loss", "mass_not_pd_fraction", "mass_penalty"}) {
    INFO(key);
    REQUIRE(mh.count(key));
    REQUIRE(mr.count(key));
    CHECK(mh.at(key) == Approx(mr.at(key)).epsilon(1e-9).margin(1e-12));
  }
}
