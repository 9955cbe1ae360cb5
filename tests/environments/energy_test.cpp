// Kinetic and potential energy fit the equations of motion: with a fine integrator the energy
// change equals the actuator's work, and the residual |ΔE − W| vanishes as the time step shrinks.
#include <catch2/catch.hpp>

#include <ATen/ATen.h>

#include "athletes/physics.hpp"
#include "support/environments.hpp"
#include "support/tensors.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

// Classical RK4 on (q, q̇) with the physics' continuous-time accelerations, input held constant.
at::Tensor rk4(const Physics& p, const at::Tensor& x, const at::Tensor& u, double h) {
  const auto n = x.size(1) / 2;
  auto f = [&](const at::Tensor& y) { return at::cat({y.narrow(1, n, n), p.accelerations(y, u)}, 1); };
  auto k1 = f(x), k2 = f(x + h / 2 * k1), k3 = f(x + h / 2 * k2), k4 = f(x + h * k3);
  return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
}

// Σ |ΔE − W| over one simulated second with inputs changing every 0.1 s.
double energy_residual(const Physics& p, at::Tensor x, const std::vector<double>& inputs, double h) {
  double residual = 0;
  const int steps = static_cast<int>(std::lround(1.0 / h));
  for (int s = 0; s < steps; ++s) {
    const double t = s * h;
    auto u = at::full({x.size(0), 1}, inputs[static_cast<std::size_t>(t / 0.1)], at::kDouble);
    auto next = rk4(p, x, u, h);
    auto dE = p.kinetic_energy(next) + p.potential_energy(next) - p.kinetic_energy(x) - p.potential_energy(x);
    // actuator_work uses the environment's dt; scale it to this step.
    auto W = p.actuator_work(x, u, next) * (h / p.dt());
    residual += (dE - W).abs().sum().item<double>();
    x = next;
  }
  return residual;
}

}  // namespace

TEST_CASE("energy drift net of actuator work vanishes as the time step shrinks", "[env][energy]") {
  const std::vector<double> inputs = {1.0, -0.5, 0.3, -1.0, 0.8, 0.0, -0.2, 0.6, -0.9, 0.4, 0.1};
  struct Case {
    std::string id;
    at::Tensor x;
    double scale;
  };
  std::vector<Case> cases = {{"Pendulum-v1", matrix({{2.0, -1.0}, {0.3, 0.5}}), 1.0},
                             {"CartPole-v1", matrix({{0.1, 0.4, 0.5, -1.0}}), 10.0},
                             {"Acrobot-v1", matrix({{0.5, -0.8, 1.0, 2.0}}), 1.0}};
  for (const auto& c : cases) {
    CAPTURE(c.id);
    auto p = physics_of(*make_env(c.id));
    REQUIRE(p->has_energy());
    std::vector<double> u = inputs;
    for (auto& v : u) v *= c.scale;
    const double e1 = energy_residual(*p, c.x, u, 0.01);
    const double e2 = energy_residual(*p, c.x, u, 0.005);
    const double e3 = energy_residual(*p, c.x, u, 0.0025);
    INFO("residuals " << e1 << " " << e2 << " " << e3);
    CHECK(e2 < 0.4 * e1);  // second order in h: each halving quarters it
    CHECK(e3 < 0.4 * e2);
    CHECK(e3 < 1e-4);
  }
}

TEST_CASE("without input the true pendulum conserves energy", "[env][energy]") {
  auto p = physics_of(*make_env("Pendulum-v1"));
  auto x = matrix({{2.5, 0.0}});
  const double e0 = (p->kinetic_energy(x) + p->potential_energy(x)).item<double>();
  auto u = at::zeros({1, 1}, at::kDouble);
  for (int s = 0; s < 1000; ++s) x = rk4(*p, x, u, 0.001);
  const double e1 = (p->kinetic_energy(x) + p->potential_energy(x)).item<double>();
  CHECK(std::abs(e1 - e0) < 1e-9);
}
