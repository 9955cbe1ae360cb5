#include "environments/classic/acrobot.hpp"

#include <ATen/ATen.h>

#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "environments/classic/tensor_columns.hpp"

namespace athletes::classic::acrobot {
namespace {

// (cos θ1, sin θ1, cos θ2, sin θ2, θ̇1, θ̇2) in the ops shared by tensors and jets.
template <class V>
V observation(const V& x) {
  const V t1 = ops::columns(x, {0}), t2 = ops::columns(x, {1});
  return ops::cat({ops::cos(t1), ops::sin(t1), ops::cos(t2), ops::sin(t2), ops::columns(x, {2, 3})});
}

// x = (θ1, θ2, θ̇1, θ̇2), u = torque on the second joint [B, 1].
class AcrobotPhysics final : public Physics {
 public:
  const Coordinates& coordinates() const override { return coords_; }
  double dt() const override { return kDt; }
  Integrator integrator() const override { return Integrator::rk4; }
  at::Tensor physical_input(const at::Tensor& action) const override { return athletes::physical_input(spec_, action); }
  at::Tensor step(const at::Tensor& x, const at::Tensor& u) const override {
    std::array<at::Tensor, 4> y{column(x, 0), column(x, 1), column(x, 2), column(x, 3)};
    rk4_step(y, u.select(1, 0));
    return stack_columns({wrap_angle(y[0]), wrap_angle(y[1]), clip(y[2], -kMaxVel1, kMaxVel1), clip(y[3], -kMaxVel2, kMaxVel2)});
  }
  at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u) const override {
    at::Tensor dd1, dd2;
    acrobot::accelerations(column(x, 0), column(x, 1), column(x, 2), column(x, 3), u.select(1, 0), dd1, dd2);
    return stack_columns({dd1, dd2});
  }
  at::Tensor reward(const at::Tensor& x, const at::Tensor&, const at::Tensor& x_next) const override {
    return terminated(x_next).to(x.scalar_type()) - 1.0;
  }
  at::Tensor terminated(const at::Tensor& x) const override {
    auto t1 = column(x, 0), t2 = column(x, 1);
    return -at::cos(t1) - at::cos(t2 + t1) > 1.0;
  }
  at::Tensor observe(const at::Tensor& x) const override { return observation(x); }
  Jet observe_jet(const Jet& x) const override { return observation(x); }
  bool observe_host_jet(const HostJet& x, HostJet& out) const override {
    out = observation(x);
    return true;
  }
  bool has_energy() const override { return true; }
  // θ1 = 0 hanging down; d1, d2 as in the equations of motion.
  at::Tensor kinetic_energy(const at::Tensor& x) const override {
    auto t2 = column(x, 1), w1 = column(x, 2), w2 = column(x, 3);
    auto d1 = kM1 * kLc1 * kLc1 + kM2 * (kL1 * kL1 + kLc2 * kLc2 + 2 * kL1 * kLc2 * at::cos(t2)) + kI1 + kI2;
    auto d2 = kM2 * (kLc2 * kLc2 + kL1 * kLc2 * at::cos(t2)) + kI2;
    return 0.5 * (d1 * w1 * w1 + 2 * d2 * w1 * w2 + (kM2 * kLc2 * kLc2 + kI2) * w2 * w2);
  }
  at::Tensor potential_energy(const at::Tensor& x) const override {
    auto t1 = column(x, 0), t2 = column(x, 1);
    return -(kM1 * kLc1 + kM2 * kL1) * kG * at::cos(t1) - kM2 * kLc2 * kG * at::cos(t1 + t2);
  }
  at::Tensor actuator_work(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const override {
    return u.select(1, 0) * kDt * 0.5 * (column(x, 3) + column(x_next, 3));
  }

 private:
  EnvironmentSpec spec_ = Model::spec(ObservationLayout::gymnasium);
  Coordinates coords_{{"theta1", "theta2"}, {true, true}};
};

}  // namespace

std::shared_ptr<const Physics> Model::physics() {
  static const auto p = std::make_shared<const AcrobotPhysics>();
  return p;
}

EnvironmentSpec Model::spec(ObservationLayout layout) {
  EnvironmentSpec s;
  s.id = "Acrobot-v1";
  s.dt = kDt;
  s.observation_space = Space::box({-1, -1, -1, -1, -kMaxVel1, -kMaxVel2}, {1, 1, 1, 1, kMaxVel1, kMaxVel2});
  s.observation_names = {"cos_theta1", "sin_theta1", "cos_theta2", "sin_theta2", "dtheta1", "dtheta2"};
  s.action_space = Space::discrete(3);
  s.action_forces = {kTorques[0], kTorques[1], kTorques[2]};
  s.coordinates = {{"theta1", "theta2"}, {true, true}};
  s.reward_threshold = -100.0;
  s.state_names = {"theta1", "theta2", "dtheta1", "dtheta2"};
  s = with_layout(s, layout, {-M_PI, -M_PI, -kMaxVel1, -kMaxVel2}, {M_PI, M_PI, kMaxVel1, kMaxVel2});
  s.state_clipped = {false, false, true, true};  // the velocities are clipped (the angles wrapped)
  return s;
}

ATHLETES_REGISTER(Environment, Acrobot, "Acrobot-v1");

}  // namespace athletes::classic::acrobot
