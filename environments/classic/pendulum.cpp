#include "environments/classic/pendulum.hpp"

#include <ATen/ATen.h>

#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "environments/classic/tensor_columns.hpp"

namespace athletes::classic::pendulum {

at::Tensor angle_normalize(const at::Tensor& x) { return at::remainder(x + M_PI, 2 * M_PI) - M_PI; }

namespace {

// (cos θ, sin θ, θ̇) in the ops shared by tensors and jets.
template <class V>
V observation(const V& x) {
  const V th = ops::columns(x, {0});
  return ops::cat({ops::cos(th), ops::sin(th), ops::columns(x, {1})});
}

// x = (θ, θ̇), u = torque [B, 1] (clipped to ±2 inside, as the environment does).
class PendulumPhysics final : public Physics {
 public:
  const Coordinates& coordinates() const override { return coords_; }
  double dt() const override { return kDt; }
  Integrator integrator() const override { return Integrator::semi_implicit_euler; }
  at::Tensor physical_input(const at::Tensor& action) const override { return athletes::physical_input(spec_, action); }
  at::Tensor step(const at::Tensor& x, const at::Tensor& u) const override {
    at::Tensor th = column(x, 0), thdot = column(x, 1);
    pendulum::step(th, thdot, clip(u.select(1, 0), -kMaxTorque, kMaxTorque));
    return stack_columns({th, thdot});
  }
  at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u) const override {
    return pendulum::acceleration(column(x, 0), clip(u.select(1, 0), -kMaxTorque, kMaxTorque)).unsqueeze(1);
  }
  at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor&) const override {
    return -cost(column(x, 0), column(x, 1), clip(u.select(1, 0), -kMaxTorque, kMaxTorque));
  }
  at::Tensor terminated(const at::Tensor& x) const override {
    return at::zeros({x.size(0)}, x.options().dtype(at::kBool));
  }
  at::Tensor observe(const at::Tensor& x) const override { return observation(x); }
  Jet observe_jet(const Jet& x) const override { return observation(x); }
  bool observe_host_jet(const HostJet& x, HostJet& out) const override {
    out = observation(x);
    return true;
  }
  bool has_energy() const override { return true; }
  // A uniform rod about one end; θ = 0 upright.
  at::Tensor kinetic_energy(const at::Tensor& x) const override {
    auto w = column(x, 1);
    return (1.0 / 6.0) * kM * kL * kL * w * w;
  }
  at::Tensor potential_energy(const at::Tensor& x) const override { return 0.5 * kM * kG * kL * at::cos(column(x, 0)); }
  at::Tensor actuator_work(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const override {
    auto uc = clip(u.select(1, 0), -kMaxTorque, kMaxTorque);
    return uc * kDt * 0.5 * (column(x, 1) + column(x_next, 1));
  }

 private:
  EnvironmentSpec spec_ = Model::spec(ObservationLayout::gymnasium);
  Coordinates coords_{{"theta"}, {true}};
};

}  // namespace

std::shared_ptr<const Physics> Model::physics() {
  static const auto p = std::make_shared<const PendulumPhysics>();
  return p;
}

EnvironmentSpec Model::spec(ObservationLayout layout) {
  EnvironmentSpec s;
  s.id = "Pendulum-v1";
  s.dt = kDt;
  s.observation_space = Space::box({-1, -1, -kMaxSpeed}, {1, 1, kMaxSpeed});
  s.observation_names = {"cos_th", "sin_th", "thdot"};
  s.action_space = Space::box({-kMaxTorque}, {kMaxTorque});
  s.coordinates = {{"theta"}, {true}};
  s.state_names = {"th", "thdot"};
  s = with_layout(s, layout, {-HUGE_VAL, -kMaxSpeed}, {HUGE_VAL, kMaxSpeed});
  s.state_clipped = {false, true};  // θ̇ is clipped to ±8 every step
  return s;
}

ATHLETES_REGISTER(Environment, Pendulum, "Pendulum-v1");

}  // namespace athletes::classic::pendulum
