#pragma once
// A batched ("tensorised") environment: one object steps `num_envs` copies at once, with
// Gymnasium's semantics (terminated vs truncated, time limits, same-step auto-reset).
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "athletes/config/types.hpp"
#include "athletes/space.hpp"
#include "athletes/tensor_map.hpp"

namespace athletes {

class Physics;

ATHLETES_ENUM(ObservationLayout, gymnasium, generalized)

/// Generalised coordinates q of a physical system; the state is (q, q̇).
struct Coordinates {
  std::vector<std::string> names;  // of q
  std::vector<bool> is_angle;      // networks see sin/cos of angles; angle losses wrap
  // Coordinates the task is invariant to shifting (empty: none): neither the dynamics nor the
  // termination depend on their values, the reward only through their change (Hopper's rootx, a
  // free slide over an infinite flat floor). Models may leave them out of their features.
  std::vector<bool> is_invariant;
  bool invariant(std::size_t i) const { return i < is_invariant.size() && is_invariant[i]; }
  std::size_t size() const { return names.size(); }
};

struct EnvironmentSpec {
  std::string id;  // registered name, e.g. "CartPole-v1"
  std::int64_t num_envs = 1;
  std::int64_t max_episode_steps = 0;  // 0: no time limit
  double dt = 0;                       // physical time per step
  Space observation_space;
  Space action_space;
  std::vector<std::string> observation_names;
  ObservationLayout layout = ObservationLayout::gymnasium;
  Coordinates coordinates;               // empty for a non-physical environment
  std::vector<std::string> state_names;  // the entries of state() as the original simulator names them
  std::vector<double> state_low, state_high;  // bounds of state() (may be ±inf)
  // Entries the simulator clips to [state_low, state_high] each step (Pendulum's θ̇), where the
  // others' bounds are ends of an episode or of the valid range; empty: none clipped.
  std::vector<bool> state_clipped;
  std::vector<double> action_forces;     // Discrete: the physical input of each action value
  std::optional<double> reward_threshold;  // "solved" (Gymnasium's registration)
  // How closely this port reproduces its reference simulator, as an absolute error per float64
  // value (check-env's default). 0: bit for bit up to the relative tolerance (classic control);
  // MuJoCo ports are held to 1e-9 (contact solvers differ in the last bits across builds).
  double reference_abs_tolerance = 0;
};

/// The environment's reply to an action. Tensors are on the CPU and are reused: a result stays
/// valid until the second-next call of step/reset (copy what must live longer).
struct StepResult {
  at::Tensor observation;        // [B, obs] float32 (after auto-reset for finished sub-envs)
  at::Tensor reward;             // [B] float64
  at::Tensor terminated;         // [B] bool
  at::Tensor truncated;          // [B] bool
  at::Tensor final_observation;  // [B, obs]: rows of finished sub-envs hold the last observation
  at::Tensor episode_return;     // [B] float64: the finished episode's return (rows of finished envs)
  at::Tensor episode_length;     // [B] int64: its length
  // Physical environments also give the generalised state (undefined otherwise): what model-based
  // agents record transitions of, exactly rather than recovered from float32 observations.
  at::Tensor state;              // [B, 2N] float64, after auto-reset (as `observation`)
  at::Tensor final_state;        // [B, 2N] float64: rows of finished sub-envs hold the last state
};

/// How far each sub-environment is into its episode.
struct EpisodeProgress {
  at::Tensor elapsed_steps;   // [B] int64
  at::Tensor episode_return;  // [B] float64
};

/// What every environment has: its spec, resets, steps and its saved state.
class Environment {
 public:
  virtual ~Environment() = default;
  virtual const EnvironmentSpec& spec() const = 0;

  /// Resets every sub-environment. Sub-environment i is seeded with seed + i (as Gymnasium's
  /// vector environments do); without a seed their random streams continue.
  virtual StepResult reset(std::optional<std::uint64_t> seed = std::nullopt) = 0;
  /// Discrete: int64 [B]; Box: [B, *shape] (any float dtype). Finished sub-environments reset
  /// in the same step; their last observation is in `final_observation`.
  virtual StepResult step(const at::Tensor& action) = 0;

  /// Resets only the sub-environments where `mask` ([B] bool) is true, continuing their random
  /// streams; the others keep their state. Returns the observation of all of them.
  virtual StepResult reset_where(const at::Tensor& mask) = 0;

  /// Everything needed to continue exactly: states, RNGs, counters.
  virtual void save(TensorMap& out, const std::string& prefix) const = 0;
  virtual void load(const TensorMap& in, const std::string& prefix) = 0;
};

/// The facet a physical environment adds: its generalised state, which can be read and set, its
/// episodes' progress (so another environment can continue them), and the differentiable
/// definition of its dynamics.
class PhysicalEnvironment {
 public:
  virtual ~PhysicalEnvironment() = default;
  /// The generalised state (q, q̇), [B, 2N] float64.
  virtual at::Tensor state() const = 0;
  /// Continues every sub-environment from `state` ([B, 2N]); the observation it implies is
  /// returned (as after a reset, without finishing any episode).
  virtual StepResult set_state(const at::Tensor& state) = 0;
  virtual EpisodeProgress progress() const = 0;
  virtual void set_progress(const EpisodeProgress& progress) = 0;
  /// The differentiable definition of the dynamics, shared with the real step (null if none).
  virtual std::shared_ptr<const Physics> physics() const = 0;
};

class Actor;

/// The facet of an environment whose dynamics depend on the acting policy: a surrogate of a
/// full-mode LNNc evaluates the actor inside its Lagrangian (L̃(q, q̇) = L(q, q̇, π(q, q̇))), so
/// whoever steps it with an agent hands it that agent's actor first (the Collector, evaluation).
class PolicyConditionedEnvironment {
 public:
  virtual ~PolicyConditionedEnvironment() = default;
  /// The policy acting from the next step on (null: none; a model that needs one then refuses).
  virtual void set_acting_policy(const Actor* actor) = 0;
};

/// Hands `actor` to `env` when its dynamics depend on the acting policy; otherwise nothing.
void set_acting_policy(Environment& env, const Actor* actor);

class RenderableEnvironment;
/// The drawable facet of `env` (render.hpp); throws, naming the environment, when it has none.
RenderableEnvironment& renderable(Environment& env);

/// The physical facet of `env`, or null.
PhysicalEnvironment* as_physical(Environment& env);
const PhysicalEnvironment* as_physical(const Environment& env);
/// The physical facet of `env`; throws, naming the environment, when it has none.
PhysicalEnvironment& physical(Environment& env);
const PhysicalEnvironment& physical(const Environment& env);
/// The dynamics of a physical environment, or null.
std::shared_ptr<const Physics> physics_of(const Environment& env);

/// The physical input (force, torque) [B, U] of actions: Discrete int64 [B] -> action_forces[a];
/// one-hot or relaxed [B, n] -> a · action_forces (differentiable); Box [B, U] -> itself.
at::Tensor physical_input(const EnvironmentSpec& spec, const at::Tensor& action);

/// A difference of generalised states [B, 2N] with its angular coordinates wrapped into [−π, π)
/// (the error of a prediction across the ±π seam is small, not 2π).
at::Tensor wrap_angles(const at::Tensor& state_difference, const Coordinates& coordinates);


}  // namespace athletes
