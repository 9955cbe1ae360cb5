#include "environments/classic/cartpole.hpp"

#include <ATen/ATen.h>

#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "environments/classic/tensor_columns.hpp"

namespace athletes::classic::cartpole {
namespace {

// x = (x, θ, ẋ, θ̇), u = force [B, 1].
class CartPolePhysics final : public Physics {
 public:
  const Coordinates& coordinates() const override { return coords_; }
  double dt() const override { return kTau; }
  Integrator integrator() const override { return Integrator::euler; }
  at::Tensor physical_input(const at::Tensor& action) const override { return athletes::physical_input(spec_, action); }
  at::Tensor step(const at::Tensor& x, const at::Tensor& u) const override {
    at::Tensor p = column(x, 0), th = column(x, 1), v = column(x, 2), w = column(x, 3), f = u.select(1, 0);
    cartpole::step(p, v, th, w, f);
    return stack_columns({p, th, v, w});
  }
  at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u) const override {
    at::Tensor xacc, thetaacc;
    cartpole::accelerations(column(x, 1), column(x, 3), u.select(1, 0), xacc, thetaacc);
    return stack_columns({xacc, thetaacc});
  }
  at::Tensor reward(const at::Tensor& x, const at::Tensor&, const at::Tensor&) const override {
    return at::ones({x.size(0)}, x.options());
  }
  at::Tensor terminated(const at::Tensor& x) const override {
    return out_of_bounds(column(x, 0), column(x, 1));
  }
  // Gymnasium's order (x, ẋ, θ, θ̇).
  at::Tensor observe(const at::Tensor& x) const override { return ops::columns(x, {0, 2, 1, 3}); }
  Jet observe_jet(const Jet& x) const override { return ops::columns(x, {0, 2, 1, 3}); }
  bool observe_host_jet(const HostJet& x, HostJet& out) const override {
    out = ops::columns(x, {0, 2, 1, 3});
    return true;
  }
  bool has_energy() const override { return true; }
  // A uniform pole of half-length l (inertia ⅓ m l² about its centre) on a cart; θ = 0 upright.
  at::Tensor kinetic_energy(const at::Tensor& x) const override {
    auto th = column(x, 1), v = column(x, 2), w = column(x, 3);
    return 0.5 * kTotalMass * v * v + kMassPole * kLength * v * w * at::cos(th) +
           (2.0 / 3.0) * kMassPole * kLength * kLength * w * w;
  }
  at::Tensor potential_energy(const at::Tensor& x) const override {
    return kMassPole * kGravity * kLength * at::cos(column(x, 1));
  }
  at::Tensor actuator_work(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const override {
    return u.select(1, 0) * dt() * 0.5 * (column(x, 2) + column(x_next, 2));
  }

 private:
  EnvironmentSpec spec_ = Model::spec(ObservationLayout::gymnasium);
  Coordinates coords_{{"x", "theta"}, {false, true}};
};

}  // namespace

std::shared_ptr<const Physics> Model::physics() {
  static const auto p = std::make_shared<const CartPolePhysics>();
  return p;
}

EnvironmentSpec Model::spec(ObservationLayout layout) {
  EnvironmentSpec s;
  s.id = "CartPole-v1";
  s.dt = kTau;
  const double inf = HUGE_VAL;
  s.observation_space = Space::box({-2 * kXThreshold, -inf, -2 * kThetaThreshold, -inf},
                                   {2 * kXThreshold, inf, 2 * kThetaThreshold, inf});
  s.observation_names = {"x", "x_dot", "theta", "theta_dot"};
  s.action_space = Space::discrete(2);
  s.action_forces = {-kForceMag, kForceMag};
  s.coordinates = {{"x", "theta"}, {false, true}};
  s.reward_threshold = 475.0;
  s.state_names = {"x", "theta", "x_dot", "theta_dot"};
  return with_layout(s, layout, {-2 * kXThreshold, -2 * kThetaThreshold, -inf, -inf},
                     {2 * kXThreshold, 2 * kThetaThreshold, inf, inf});
}

ATHLETES_REGISTER(Environment, CartPole, "CartPole-v1");

}  // namespace athletes::classic::cartpole
