#pragma once
// Transitions of an environment under uniformly random actions: the data world models are
// measured on (the accuracy table) and tested with.
#include <cstdint>

#include "athletes/transition_buffer.hpp"

namespace athletes {

class Environment;

/// `steps` batched steps of `env` (num_envs each) from a reset with `seed`; x' is the state the
/// step reached before any auto-reset.
Transitions random_transitions(Environment& env, std::int64_t steps, std::uint64_t seed);

}  // namespace athletes
