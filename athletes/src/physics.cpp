#include "athletes/physics.hpp"

#include <stdexcept>

namespace athletes {

at::Tensor Physics::kinetic_energy(const at::Tensor&) const { throw std::logic_error("this system defines no energy"); }
at::Tensor Physics::potential_energy(const at::Tensor&) const { throw std::logic_error("this system defines no energy"); }
at::Tensor Physics::actuator_work(const at::Tensor&, const at::Tensor&, const at::Tensor&) const {
  throw std::logic_error("this system defines no energy");
}

}  // namespace athletes
