#include "worlds/ground_truth/ground_truth.hpp"

#include <ATen/ATen.h>

#include <stdexcept>

#include "athletes/physics.hpp"
#include "athletes/registry.hpp"

namespace athletes {

GroundTruth::GroundTruth(const Config&, BuildContext& ctx) : GroundTruth(ctx.physics) {}

GroundTruth::GroundTruth(std::shared_ptr<const Physics> physics) : physics_(std::move(physics)) {
  if (!physics_) throw std::invalid_argument("GroundTruth needs an environment with differentiable physics");
}

at::Tensor GroundTruth::dynamics(const at::Tensor& x, const at::Tensor& u, const Actor*) const {
  return physics_->step(x, u.to(x.scalar_type()));
}

at::Tensor GroundTruth::reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const {
  return physics_->reward(x, u.to(x.scalar_type()), x_next);
}

at::Tensor GroundTruth::continues(const at::Tensor& x_next) const {
  return 1.0 - physics_->terminated(x_next).to(x_next.scalar_type());
}

ATHLETES_REGISTER(WorldModel, GroundTruth, "GroundTruth");

}  // namespace athletes
