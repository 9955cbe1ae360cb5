#include "athletes/numerics/jet.hpp"
#include "athletes/environment.hpp"
#include "athletes/render.hpp"

#include <ATen/ATen.h>

#include <stdexcept>

namespace athletes {

PhysicalEnvironment* as_physical(Environment& env) { return dynamic_cast<PhysicalEnvironment*>(&env); }
const PhysicalEnvironment* as_physical(const Environment& env) { return dynamic_cast<const PhysicalEnvironment*>(&env); }

PhysicalEnvironment& physical(Environment& env) {
  if (auto* p = as_physical(env)) return *p;
  throw std::invalid_argument(env.spec().id + " is not a physical environment (it has no generalised state)");
}
const PhysicalEnvironment& physical(const Environment& env) { return physical(const_cast<Environment&>(env)); }

RenderableEnvironment& renderable(Environment& env) {
  if (auto* r = dynamic_cast<RenderableEnvironment*>(&env)) return *r;
  throw std::invalid_argument(env.spec().id + " cannot be drawn (it has no renderer)");
}

void set_acting_policy(Environment& env, const Actor* actor) {
  if (auto* conditioned = dynamic_cast<PolicyConditionedEnvironment*>(&env)) conditioned->set_acting_policy(actor);
}

std::shared_ptr<const Physics> physics_of(const Environment& env) {
  const auto* p = as_physical(env);
  return p ? p->physics() : nullptr;
}

at::Tensor physical_input(const EnvironmentSpec& spec, const at::Tensor& action) {
  if (!spec.action_space.is_discrete()) {
    at::Tensor a = at::isFloatingType(action.scalar_type()) ? action : action.to(at::kDouble);
    return a.dim() == 1 ? a.unsqueeze(1) : a;
  }
  if (spec.action_forces.empty()) throw std::invalid_argument(spec.id + " declares no physical input for its discrete actions");
  auto forces = at::tensor(spec.action_forces, at::TensorOptions().dtype(at::kDouble).device(action.device()));
  if (!at::isFloatingType(action.scalar_type())) return forces.index_select(0, action.reshape({-1}).to(at::kLong)).unsqueeze(1);
  const auto n = static_cast<std::int64_t>(spec.action_forces.size());
  if (action.dim() != 2 || action.size(1) != n)
    throw std::invalid_argument(spec.id + ": a relaxed discrete action must be [B, " + std::to_string(n) + "]");
  return action.matmul(forces.to(action.scalar_type())).unsqueeze(1);
}

at::Tensor wrap_angles(const at::Tensor& d, const Coordinates& coordinates) {
  at::Tensor out = d.clone();
  for (std::size_t i = 0; i < coordinates.size(); ++i)
    if (coordinates.is_angle[i]) {
      const auto column = static_cast<std::int64_t>(i);
      out.select(1, column).copy_(ops::wrap_angle(d.select(1, column)));
    }
  return out;
}

}  // namespace athletes
