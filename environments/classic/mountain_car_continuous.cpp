#include "environments/classic/mountain_car_continuous.hpp"

#include <ATen/ATen.h>

#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "environments/classic/tensor_columns.hpp"

namespace athletes::classic::mountain_car_continuous {
namespace {

// x = (position, velocity), u = the raw action [B, 1]. Unlike the real environment this keeps
// float64 (no float32 rounding of the state), so it agrees to ~1e-7, not bit for bit.
class MountainCarPhysics final : public Physics {
 public:
  const Coordinates& coordinates() const override { return coords_; }
  double dt() const override { return 1.0; }
  Integrator integrator() const override { return Integrator::semi_implicit_euler; }
  at::Tensor physical_input(const at::Tensor& action) const override { return athletes::physical_input(spec_, action); }
  at::Tensor step(const at::Tensor& x, const at::Tensor& u) const override {
    auto position = column(x, 0), velocity = column(x, 1);
    auto force = clip(u.select(1, 0), kMinAction, kMaxAction);
    velocity = clip(velocity + acceleration(position, force), -kMaxSpeed, kMaxSpeed);
    position = clip(position + velocity, kMinPosition, kMaxPosition);
    velocity = at::where((position == kMinPosition).logical_and(velocity < 0), at::zeros_like(velocity), velocity);
    return stack_columns({position, velocity});
  }
  at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u) const override {
    return acceleration(column(x, 0), clip(u.select(1, 0), kMinAction, kMaxAction)).unsqueeze(1);
  }
  at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const override {
    auto a = u.select(1, 0);
    return 100.0 * terminated(x_next).to(x.scalar_type()) - (a * a) * 0.1;
  }
  at::Tensor terminated(const at::Tensor& x) const override {
    return (column(x, 0) >= kGoalPosition).logical_and(column(x, 1) >= kGoalVelocity);
  }
  at::Tensor observe(const at::Tensor& x) const override { return x; }
  Jet observe_jet(const Jet& x) const override { return x; }
  bool observe_host_jet(const HostJet& x, HostJet& out) const override {
    out = x;
    return true;
  }

 private:
  EnvironmentSpec spec_ = Model::spec(ObservationLayout::gymnasium);
  Coordinates coords_{{"position"}, {false}};
};

}  // namespace

std::shared_ptr<const Physics> Model::physics() {
  static const auto p = std::make_shared<const MountainCarPhysics>();
  return p;
}

EnvironmentSpec Model::spec(ObservationLayout layout) {
  EnvironmentSpec s;
  s.id = "MountainCarContinuous-v0";
  s.dt = 1.0;
  s.observation_space = Space::box({kMinPosition, -kMaxSpeed}, {kMaxPosition, kMaxSpeed});
  s.observation_names = {"position", "velocity"};
  s.action_space = Space::box({kMinAction}, {kMaxAction});
  s.coordinates = {{"position"}, {false}};
  s.reward_threshold = 90.0;
  s.state_names = {"position", "velocity"};
  s = with_layout(s, layout, {kMinPosition, -kMaxSpeed}, {kMaxPosition, kMaxSpeed});
  s.state_clipped = {true, true};  // position and velocity are clipped every step
  return s;
}

ATHLETES_REGISTER(Environment, MountainCarContinuous, "MountainCarContinuous-v0");

}  // namespace athletes::classic::mountain_car_continuous
