#pragma once
// The acting policy's jet (its physical input with the derivatives in the state, as full-mode
// LNNc needs them) at many states, one row per state. A world-model fit keeps the actor fixed, so
// its jet at every stored state is computed once per update and each SGD step gathers its batch's
// rows, instead of evaluating the actor at every step's batch again.
#include <ATen/core/Tensor.h>

#include <cstdint>

#include "athletes/world_model.hpp"
#include "athletes/numerics/jet.hpp"

namespace athletes {

/// The actor's jet at x [B, 2N], without a graph (only its numbers).
Jet actor_jet(const Actor& actor, const at::Tensor& x);

/// Rows [B, U + U·2N (+ U·2N·2N)]: the value, the Jacobian and, where the actor has one, the
/// Hessian, evaluated in chunks of `chunk` states so that the passes stay cache-sized.
at::Tensor actor_jet_table(const Actor& actor, const at::Tensor& x, std::int64_t chunk = 4096);

/// The jet of actor_jet_table()'s rows (views of them), for `actions` physical inputs and
/// `coordinates` N.
Jet unpack_actor_jet(const at::Tensor& rows, std::int64_t actions, std::int64_t coordinates);

}  // namespace athletes
