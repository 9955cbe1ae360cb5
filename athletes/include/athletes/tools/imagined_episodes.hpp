#pragma once
// How far a world model's imagined episodes stray from the simulator's, from the same start
// states: what a Dyna agent plans in, measured against what would really happen (mbrl-lib's model
// evaluation along a policy; the thesis's Fig. 4.5/4.6 open-loop rollouts, here closed-loop too).
// One-step errors on replayed data say little about an imagined episode of hundreds of steps in
// which the policy acts on the model's own states and the model's heads decide the rewards and
// the end.
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

#include "athletes/state_range.hpp"

namespace athletes {

class Agent;
class Physics;
class WorldModel;
struct EnvironmentSpec;

/// Per step t = 1..H of episodes started from the same states, the agent acting
/// deterministically. Errors are RMS over rows and state entries of x̂ − x (angles wrapped), as
/// Dyna's one-step error, over the rows whose episodes are still running in both.
struct ImaginedEpisodeStep {
  double real_alive = 0;    // share of the real episodes not terminated (the task's rule) by t
  double model_alive = 0;   // share of the imagined (closed-loop) ones not ended by t: continue head < 0.5 or a non-finite state
  double diverged = 0;      // share of imagined episodes whose state became non-finite by t
  double left_range = 0;    // share of imagined episodes (running or not) that have left `range` by t
  // Per state entry (q then q̇): the share of imagined episodes that first left `range` through it
  // by t, below its low end or above its high one, while still running (the entry furthest
  // outside, relative to its range's extent; a non-finite state or an episode the continue head
  // ended counts for none): which entry and side end planning's episodes as bounds exits — a
  // model straying, one merely travelling on, or a fall its continue head missed.
  std::vector<double> left_below, left_above;
  double open_loop_error = 0;          // the model fed the real episode's inputs
  double closed_loop_error = 0;        // the policy acting on the model's own states, as in planning
  // The same rows' median error (an RMS is one exploding row's), and the share of them whose
  // error is above what constant velocity would have guessed for that row.
  double closed_loop_median = 0, closed_loop_lost = 0;
  // An ensemble's disagreement on the closed loop's step (WorldModel::predict), the median over
  // the imagined episodes still running: what `guards.max_disagreement` reads. NaN for one model.
  double disagreement = 0;
  // The model's own physics (WorldModel::physical_margin <= 0, e.g. a Lagrangian model's mass
  // matrix not positive definite) broken at the state it steps from: the share of the imagined
  // episodes still running, and of the real episodes' states still running. NaN for a model with
  // no such notion.
  double unphysical = 0, unphysical_real = 0;
  // The task's own rule on the imagined states: the share of the imagined episodes that still run
  // after step t in a state the real environment would have ended them in — falls the continue
  // head missed.
  double fallen_running = 0;
  double constant_velocity_error = 0;  // q₀ + t·dt·q̇₀, q̇₀: a model above it knows less than that
  double real_return = 0, model_return = 0;  // mean reward summed to t, each until its episode ended
  double return_error = 0;                   // mean |model's − real| of those sums, per start
  // The heads on the real episode's own transitions (teacher forced): the reward head's RMS error
  // and the share of steps whose continue-head verdict (< 0.5) differs from the real rule.
  double reward_error = 0, continue_error = 0;
};

/// `starts` [K, 2N] float64 states of the environment `physics` steps; `model` is stepped with the
/// agent's actor (a full-mode model's dynamics contain it). Imagined episodes are not ended on
/// leaving `range` (undefined: no range), only counted. Runs without gradients.
std::vector<ImaginedEpisodeStep> compare_imagined_episodes(const WorldModel& model, const Physics& physics,
                                                           const EnvironmentSpec& spec, Agent& agent,
                                                           const at::Tensor& starts, std::int64_t horizon,
                                                           const StateRange& range = {});

/// How the model's next state responds to the action, against the simulator's, at K states: the
/// Jacobians ∂x'/∂u [2N, U] by central differences of both (steps of 1 % of the action box's
/// half-width, or 0.01 without finite bounds, at the agent's deterministic action moved that far
/// inside the box). What a dreaming update climbs along is the model's; these figures say whether
/// it points where the simulator's does.
struct ActionJacobianAgreement {
  double relative_error = 0;  // median over the states of ‖J_model − J_sim‖_F / ‖J_sim‖_F
  double cosine = 0;          // median over the states of the flattened Jacobians' cosine
  std::int64_t states = 0;    // states with a finite, non-zero simulator Jacobian
};

ActionJacobianAgreement compare_action_jacobians(const WorldModel& model, const Physics& physics, const EnvironmentSpec& spec,
                                                 Agent& agent, const at::Tensor& states);

}  // namespace athletes
