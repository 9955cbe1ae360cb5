// The Euler–Lagrange machinery: q̈ of the analytic Lagrangians of Pendulum, CartPole and Acrobot
// matches the simulators' equations of motion (closed-form jets and autograd alike), C's
// orientation matters, full mode matches autograd of L̃(q, q̇) = L(q, q̇, π(q, q̇)), and the
// integrators behave as measured on the true pendulum.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "athletes/numerics/derivatives.hpp"
#include "athletes/physics.hpp"
#include "athletes/world_model.hpp"
#include "support/environments.hpp"
#include "worlds/common/integrate.hpp"
#include "worlds/lnn/euler_lagrange.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

template <class V>
V col(const V& x, std::int64_t i) {
  return ops::columns(x, {i});
}

// Pendulum-v1 (m = l = 1, g = 10): a uniform rod about one end, θ = 0 upright.
template <class V>
V pendulum_lagrangian(const V& x) {
  return ops::sub(ops::scale(ops::square(col(x, 1)), 1.0 / 6.0), ops::scale(ops::cos(col(x, 0)), 5.0));
}

// CartPole-v1: pole of half-length l = 0.5 (COM at l, inertia ⅓ m_p l²) on a cart.
template <class V>
V cartpole_lagrangian(const V& x) {
  const double mc = 1.0, mp = 0.1, l = 0.5, g = 9.8;
  V xd = col(x, 2), td = col(x, 3), c = ops::cos(col(x, 1));
  V ke = ops::add(ops::add(ops::scale(ops::square(xd), 0.5 * (mc + mp)), ops::scale(ops::mul(ops::mul(xd, td), c), mp * l)),
                  ops::scale(ops::square(td), 2.0 / 3.0 * mp * l * l));
  return ops::sub(ke, ops::scale(c, mp * g * l));
}

// Acrobot-v1, book dynamics (θ1 = 0 hanging down).
template <class V>
V acrobot_lagrangian(const V& x) {
  const double m1 = 1, m2 = 1, l1 = 1, lc1 = 0.5, lc2 = 0.5, I1 = 1, I2 = 1, g = 9.8;
  V t1 = col(x, 0), t2 = col(x, 1), w1 = col(x, 2), w2 = col(x, 3), c2 = ops::cos(t2);
  V d1 = ops::add_constant(ops::scale(c2, 2 * m2 * l1 * lc2), m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2) + I1 + I2);
  V d2 = ops::add_constant(ops::scale(c2, m2 * l1 * lc2), m2 * lc2 * lc2 + I2);
  V ke = ops::scale(ops::add(ops::add(ops::mul(d1, ops::square(w1)), ops::scale(ops::mul(d2, ops::mul(w1, w2)), 2.0)),
                             ops::scale(ops::square(w2), m2 * lc2 * lc2 + I2)),
                    0.5);
  V pe = ops::sub(ops::scale(ops::cos(t1), -(m1 * lc1 + m2 * l1) * g), ops::scale(ops::cos(ops::add(t1, t2)), m2 * lc2 * g));
  return ops::sub(ke, pe);
}

struct Case {
  std::string env;
  std::function<Jet(const Jet&)> jet;
  std::function<at::Tensor(const at::Tensor&)> tensor;
  std::function<at::Tensor(const at::Tensor&)> force;  // generalised force of u [B, U] -> [B, N]
};

std::vector<Case> cases() {
  auto zeros_then = [](const at::Tensor& u) { return at::cat({at::zeros_like(u), u}, 1); };
  auto then_zeros = [](const at::Tensor& u) { return at::cat({u, at::zeros_like(u)}, 1); };
  return {{"Pendulum-v1", [](const Jet& x) { return pendulum_lagrangian(x); },
           [](const at::Tensor& x) { return pendulum_lagrangian(x).squeeze(1); }, [](const at::Tensor& u) { return u; }},
          {"CartPole-v1", [](const Jet& x) { return cartpole_lagrangian(x); },
           [](const at::Tensor& x) { return cartpole_lagrangian(x).squeeze(1); }, then_zeros},
          {"Acrobot-v1", [](const Jet& x) { return acrobot_lagrangian(x); },
           [](const at::Tensor& x) { return acrobot_lagrangian(x).squeeze(1); }, zeros_then}};
}

double max_rel(const at::Tensor& a, const at::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max().clamp_min(1e-12)).item<double>();
}

}  // namespace

TEST_CASE("q̈ of the analytic Lagrangians matches the equations of motion", "[lagrangian][physics]") {
  for (const auto& c : cases()) {
    SECTION(c.env) {
      auto env = make_env("{type: " + c.env + ", num_envs: 1}");
      auto physics = physics_of(*env);
      const std::int64_t N = static_cast<std::int64_t>(physics->coordinates().size());
      auto x = at::randn({32, 2 * N}, at::kDouble);
      auto u = at::rand({32, 1}, at::kDouble) * 2 - 1;  // inside every input bound (Pendulum clips at ±2)
      const at::Tensor truth = physics->accelerations(x, u);
      const at::Tensor F = c.force(u);
      const at::Tensor closed = euler_lagrange_accelerations(lagrangian_terms(c.jet(Jet::variable(x)), N), x.narrow(1, N, N), F, 0);
      const at::Tensor autograd =
          euler_lagrange_accelerations(lagrangian_terms(hessian_autograd(c.tensor, x), N), x.narrow(1, N, N), F, 0);
      CHECK(max_rel(closed, truth) <= 1e-10);
      CHECK(max_rel(autograd, truth) <= 1e-10);
    }
  }
}

TEST_CASE("C's orientation: the transpose passes the pendulum but fails the cartpole", "[lagrangian][physics]") {
  auto x = at::tensor({0.3, 0.7, -0.4, 1.3}, at::kDouble).reshape({1, 4});
  auto F = at::tensor({3.0, 0.0}, at::kDouble).reshape({1, 2});
  auto terms = lagrangian_terms(cartpole_lagrangian(Jet::variable(x)), 2);
  auto right = euler_lagrange_accelerations(terms, x.narrow(1, 2, 2), F, 0);
  CHECK_THAT(right[0][0].item<double>(), Catch::Matchers::WithinAbs(2.5492, 1e-4));
  CHECK_THAT(right[0][1].item<double>(), Catch::Matchers::WithinAbs(6.5454, 1e-4));
  terms.coupling = terms.coupling.transpose(1, 2);
  auto wrong = euler_lagrange_accelerations(terms, x.narrow(1, 2, 2), F, 0);
  CHECK_THAT(wrong[0][1].item<double>(), Catch::Matchers::WithinAbs(6.081, 1e-3));
}

namespace {
// A Tanh actor u = 2 tanh(w·x + b) with autograd-derived jets (the default Actor::physical_input_jet).
struct TanhActor final : Actor {
  at::Tensor w = at::tensor({0.7, -1.3}, at::kDouble), b = at::tensor({0.2}, at::kDouble);
  at::Tensor physical_input(const at::Tensor& x) const override { return 2 * at::tanh(at::matmul(x, w).unsqueeze(1) + b); }
};

// The pendulum's Lagrangian plus a coupling of the action to both coordinates.
template <class V>
V controlled(const V& x, const V& a) {
  return ops::add(pendulum_lagrangian(x), ops::mul(a, ops::add(ops::sin(col(x, 0)), ops::scale(ops::mul(col(x, 1), col(x, 0)), 0.5))));
}
}  // namespace

TEST_CASE("full mode: q̈ of L(q, q̇, π(q, q̇)) by jets through the actor equals autograd of L̃", "[lagrangian][full]") {
  TanhActor actor;
  auto x = at::randn({16, 2}, at::kDouble);
  const Jet X = Jet::variable(x);
  const Jet A = actor.physical_input_jet(X);
  auto closed = euler_lagrange_accelerations(lagrangian_terms(controlled(X, A), 1), x.narrow(1, 1, 1), {}, 0);
  auto Ltilde = [&](const at::Tensor& z) { return controlled(z, actor.physical_input(z)).squeeze(1); };
  auto autograd = euler_lagrange_accelerations(lagrangian_terms(hessian_autograd(Ltilde, x), 1), x.narrow(1, 1, 1), {}, 0);
  CHECK(max_rel(closed, autograd) <= 1e-11);
  // And it differs from partial mode (the actor's derivatives matter).
  auto partial = euler_lagrange_accelerations(lagrangian_terms(controlled(X, Jet::constant(A.value, 2)), 1), x.narrow(1, 1, 1), {}, 0);
  CHECK(max_rel(partial, autograd) > 1e-3);
}

TEST_CASE("integrators on the true pendulum: energy drift explicit Euler >> semi-implicit >> RK4", "[lagrangian][integrator]") {
  auto env = make_env("{type: Pendulum-v1, num_envs: 1}");
  auto physics = physics_of(*env);
  auto x0 = at::tensor({2.0, 0.0}, at::kDouble).reshape({1, 2});
  auto u = at::zeros({1, 1}, at::kDouble);
  auto energy = [&](const at::Tensor& x) { return (physics->kinetic_energy(x) + physics->potential_energy(x)).item<double>(); };
  const double max_pe = 5.0;  // ½ m g l
  std::map<Integrator, double> drift;
  for (auto scheme : {Integrator::euler, Integrator::semi_implicit_euler, Integrator::rk4}) {
    at::Tensor x = x0;
    for (int t = 0; t < 1000; ++t) x = integrate(x, 0.02, scheme, [&](const at::Tensor& s) { return physics->accelerations(s, u); });
    drift[scheme] = std::abs(energy(x) - energy(x0)) / max_pe;
  }
  INFO("euler " << drift[Integrator::euler] << " semi-implicit " << drift[Integrator::semi_implicit_euler] << " rk4 " << drift[Integrator::rk4]);
  CHECK(drift[Integrator::euler] > 0.5);
  CHECK(drift[Integrator::semi_implicit_euler] < 0.05);
  CHECK(drift[Integrator::semi_implicit_euler] * 10 < drift[Integrator::euler]);
  CHECK(drift[Integrator::rk4] * 100 < drift[Integrator::semi_implicit_euler]);
  CHECK(drift[Integrator::rk4] < 1e-5);
}
