#include "athletes/physics.hpp"

#include <stdexcept>

#include "athletes/numerics/derivatives.hpp"

namespace athletes {

Jet Physics::observe_jet(const Jet& x) const {
  return jet_by_autograd([this](const at::Tensor& s) { return observe(s); }, x);
}

at::Tensor Physics::kinetic_energy(const at::Tensor&) const { throw std::logic_error("this system defines no energy"); }
at::Tensor Physics::potential_energy(const at::Tensor&) const { throw std::logic_error("this system defines no energy"); }
at::Tensor Physics::actuator_work(const at::Tensor&, const at::Tensor&, const at::Tensor&) const {
  throw std::logic_error("this system defines no energy");
}

}  // namespace athletes
