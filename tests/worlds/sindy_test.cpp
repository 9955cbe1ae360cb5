// SINDy: the pendulum's equation recovered from noiseless transitions, an ensemble's median
// stable to a refit with another seed, the equations printed with the coordinates' names, and
// `athletes world show` on a Dyna-SINDy run.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"
#include "support/environments.hpp"
#include "support/world_models.hpp"
#include "support/helpers.hpp"
#include "worlds/sindy/sindy_library.hpp"
#include "worlds/sindy/stlsq.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

// Transitions of the pendulum's own equations from states and torques drawn uniformly, kept where
// the step stays inside the velocity clip (|θ̇'| < 8), where the update is exactly
// θ̇' = θ̇ + δt (3g/2l sin θ + 3/(ml²) u), θ' = θ + δt θ̇'.
Transitions pendulum_transitions(const Physics& physics, std::int64_t n, std::uint64_t seed, double noise = 0) {
  at::Generator g = at::make_generator<at::CPUGeneratorImpl>(seed);
  const auto f64 = at::TensorOptions().dtype(at::kDouble);
  const at::Tensor theta = at::rand({n}, g, f64) * 2 * M_PI - M_PI, theta_dot = at::rand({n}, g, f64) * 12 - 6;
  const at::Tensor x = at::stack({theta, theta_dot}, 1), u = at::rand({n, 1}, g, f64) * 4 - 2;
  at::Tensor x_next = physics.step(x, u);
  const at::Tensor inside = x_next.select(1, 1).abs() < 8;
  const at::Tensor keep = inside.nonzero().squeeze(1);
  Transitions t{x.index_select(0, keep), u.index_select(0, keep), x_next.index_select(0, keep), {}, {}};
  if (noise > 0) t.x_next = t.x_next + noise * at::randn(t.x_next.sizes(), g, f64);
  t.reward = at::zeros({t.size()}, f64);
  t.continues = at::ones({t.size()}, f64);
  return t;
}

at::Tensor coefficients(const WorldModel& model) {
  TensorMap saved;
  model.save(saved, "w.");
  for (const auto& [key, value] : saved)
    if (key.size() >= 2 && key.substr(key.size() - 2) == "xi") return value.to(at::kDouble);
  FAIL("no coefficients saved");
  return {};
}

std::int64_t column(const SindyLibrary& library, const std::string& name) {
  const auto& names = library.names();
  const auto it = std::find(names.begin(), names.end(), name);
  REQUIRE(it != names.end());
  return it - names.begin();
}

const char* kModel = "{type: SINDy, degree: 2, threshold: 7.0e-3, ridge: 5.0e-5, ensemble: 20, training: {num_sgd_iters: 0}}";

}  // namespace

TEST_CASE("SINDy recovers the pendulum's equation of motion from noiseless transitions", "[worlds][sindy]") {
  auto env = make_env("{type: Pendulum-v1}");
  const auto physics = physics_of(*env);
  TransitionBuffer data;
  data.append(pendulum_transitions(*physics, 4000, 1));
  auto model = make_model(kModel, *env, 0);
  const Metrics m = model->update(data, nullptr);
  CHECK(m.at("terms") > 0);
  const at::Tensor xi = coefficients(*model);
  const SindyLibrary library(env->spec().coordinates, 1, 2, true);
  REQUIRE(xi.size(0) == library.size());
  // θ̇' − θ̇ = δt·(3g/2l·sin θ + 3/(ml²)·u) = 0.75 sin θ + 0.15 u (g = 10, l = m = 1, δt = 0.05).
  const at::Tensor velocity = xi.select(1, 1);
  const double sin_term = velocity[column(library, "sin(theta)")].item<double>();
  const double input_term = velocity[column(library, "u0")].item<double>();
  CHECK(sin_term == Approx(0.75).epsilon(0.01));
  CHECK(input_term == Approx(0.15).epsilon(0.01));
  for (std::int64_t f = 0; f < library.size(); ++f) {
    if (f == column(library, "sin(theta)") || f == column(library, "u0")) continue;
    INFO(library.names()[f] << " = " << velocity[f].item<double>());
    CHECK(std::abs(velocity[f].item<double>()) < 7e-3);  // no other term survives the threshold
  }
  // θ' − θ = δt θ̇' = 0.05 θ̇ + 0.0375 sin θ + 0.0075 u.
  const at::Tensor angle = xi.select(1, 0);
  CHECK(angle[column(library, "theta_dot")].item<double>() == Approx(0.05).epsilon(0.01));
  CHECK(angle[column(library, "sin(theta)")].item<double>() == Approx(0.0375).epsilon(0.01));
  // The model predicts held-out steps of the real equations.
  const Transitions test = pendulum_transitions(*physics, 500, 2);
  const at::Tensor predicted = model->dynamics(test.x, test.u, nullptr).to(at::kDouble);
  CHECK((predicted - test.x_next).abs().max().item<double>() < 1e-3);
  // Printed with the coordinates' names.
  const std::string text = model->equations();
  CHECK_THAT(text, Catch::Matchers::Contains("theta_dot' = theta_dot + 0.7"));
  CHECK_THAT(text, Catch::Matchers::Contains("sin(theta)"));
  CHECK_THAT(text, Catch::Matchers::Contains("u0"));
}

TEST_CASE("a SINDy ensemble's median is stable to a refit with another seed", "[worlds][sindy]") {
  auto env = make_env("{type: Pendulum-v1}");
  TransitionBuffer data;
  data.append(pendulum_transitions(*physics_of(*env), 3000, 3, 2e-3));  // noisy next states
  auto a = make_model(kModel, *env, 1), b = make_model(kModel, *env, 2);
  a->update(data, nullptr);
  b->update(data, nullptr);
  const at::Tensor xa = coefficients(*a), xb = coefficients(*b);
  CHECK((xa != 0).equal(xb != 0));  // the same terms
  const double scale = xa.abs().max().item<double>();
  CHECK((xa - xb).abs().max().item<double>() <= 0.02 * scale);
  // And one bootstrap fit alone is not the same as the median (the resamples do differ).
  auto single = make_model("{type: SINDy, ensemble: 1, training: {num_sgd_iters: 0}}", *env, 1);
  single->update(data, nullptr);
  CHECK_FALSE(coefficients(*single).equal(xa));
}

TEST_CASE("STLSQ drops a term below the threshold and refits the rest exactly", "[worlds][sindy]") {
  // y = 2 a + 0.001 b, a and b independent: with λ = 0.01 only a survives, refitted alone.
  at::Generator g = at::make_generator<at::CPUGeneratorImpl>(5);
  const at::Tensor theta = at::randn({200, 2}, g, at::kDouble);
  const at::Tensor y = (2 * theta.select(1, 0) + 0.001 * theta.select(1, 1)).unsqueeze(1);
  const at::Tensor xi = stlsq(theta.t().matmul(theta), theta.t().matmul(y), {0.01, 0.0, 20});
  CHECK(xi[1][0].item<double>() == 0.0);
  const at::Tensor a = theta.select(1, 0);
  const double alone = (a.dot(y.squeeze(1)) / a.dot(a)).item<double>();
  CHECK(xi[0][0].item<double>() == Approx(alone).epsilon(1e-12));
}

TEST_CASE("athletes world show prints a Dyna-SINDy run's equations and refuses a model-free run", "[worlds][sindy][cli]") {
  const std::string source = ATHLETES_SOURCE_DIR;
  const auto dir = scratch_dir("world-show");
  auto train = run_command(cli() + " train " + source + "/configs/dyna/sindy_pendulum.yaml runner.total_steps=4096 " +
                           "runner.report_every=4096 runner.eval_episodes=0 --run-dir " + (dir / "sindy").string());
  INFO(train.output);
  REQUIRE(train.exit_code == 0);
  auto shown = run_command(cli() + " world show " + (dir / "sindy").string());
  INFO(shown.output);
  REQUIRE(shown.exit_code == 0);
  CHECK_THAT(shown.output, Catch::Matchers::Contains("SINDy world model of Pendulum-v1"));
  CHECK_THAT(shown.output, Catch::Matchers::Contains("theta_dot' = theta_dot"));
  CHECK_THAT(shown.output, Catch::Matchers::Contains("sin(theta)"));

  auto ppo = run_command(cli() + " train " + source + "/configs/ppo/pendulum.yaml runner.total_steps=2048 " +
                         "runner.report_every=2048 runner.eval_episodes=0 --run-dir " + (dir / "ppo").string());
  REQUIRE(ppo.exit_code == 0);
  auto refused = run_command(cli() + " world show " + (dir / "ppo").string());
  CHECK(refused.exit_code != 0);
  CHECK_THAT(refused.output, Catch::Matchers::Contains("no world model"));
}
