#include "athletes/agent.hpp"

#include <stdexcept>

namespace athletes {

DensePolicy Agent::dense_policy() const {
  throw std::invalid_argument(
      "this agent's policy cannot be exported: `athletes export` writes feed-forward policies "
      "(PPO's, also inside Dyna), and this agent does not describe one");
}

}  // namespace athletes
