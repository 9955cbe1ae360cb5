#include <ATen/ATen.h>

#include "athletes/derivatives.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

Jet Actor::physical_input_jet(const Jet& x) const {
  return jet_by_autograd([this](const at::Tensor& xs) { return physical_input(xs); }, x);
}

}  // namespace athletes
