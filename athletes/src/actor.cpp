#include <ATen/ATen.h>

#include "athletes/numerics/derivatives.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

Jet Actor::physical_input_jet(const Jet& x) const {
  return jet_by_autograd([this](const at::Tensor& xs) { return physical_input(xs); }, x);
}

Jet ActorWithConstantDerivatives::physical_input_jet(const Jet& x) const {
  const Jet j = actor_.physical_input_jet(x);
  return {j.value, j.jacobian.detach(), j.hessian.defined() ? j.hessian.detach() : j.hessian};
}

}  // namespace athletes
