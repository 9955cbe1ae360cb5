#pragma once
// Any world model behind the Environment interface (§3.3, §B.3.1). It may borrow the real
// environment's reward, termination rule, time limit and reset distribution, or start from
// states sampled from recorded data. Imagined episodes are also truncated when they leave the
// state bounds and terminated when the model diverges (non-finite states).
#include <ATen/core/Generator.h>

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include "athletes/build_context.hpp"
#include "athletes/config/types.hpp"
#include "athletes/environment.hpp"
#include "athletes/precision.hpp"
#include "athletes/render.hpp"
#include "athletes/spec.hpp"

namespace athletes {



/// Which functions of the real environment a surrogate uses instead of the model's own.
// Borrowing the real reward or termination is for debugging a world model (a surrogate standing
// in for the real environment does it by default); an agent that plans with them knows the true
// reward function, a different algorithm from Alg. 6's, and its results say so in their label.
struct Borrowing {
  bool reward = true;
  bool termination = true;
  bool time_limit = true;
  bool reset = true;  // false: episodes start from states given to set_start_states()
};

/// Guards on imagined episodes against an agent exploiting the model's errors (each off by
/// default: the thesis's Alg. 6 as printed).
struct ImaginedEpisodeGuards {
  // A diverged model ends the episode as a truncation at the last finite state (the critic
  // bootstraps there) instead of a termination worth 0 — better than any Pendulum return.
  bool divergence_truncates = false;
  // The entries the real environment clips (spec.state_clipped, Pendulum's θ̇) are clipped to its
  // bounds as the simulator does, instead of ending the episode there.
  bool clip_state = false;
  // A bounds exit bootstraps from the observation of the state clipped into the bounds, where the
  // critic has seen data, not from one it never saw.
  bool clip_bootstrap = false;
  // A bounds exit ends the episode as a termination instead: nothing is bootstrapped from a state
  // the data never held (MOReL's absorbing HALT state, here worth 0). Pessimistic where rewards are
  // positive (Hopper's alive bonus: an imagined fall its continue head misses still costs the
  // rest of the episode); where they are negative (Pendulum) it rewards leaving: not for them.
  bool bounds_terminate = false;
  // Learned rewards are clamped to the range of the rewards in the data (set_data_ranges).
  bool bound_reward = false;
  // The continue head ends episodes only once the data holds a termination: where none was ever
  // seen, it was fitted to ones alone and its extrapolation is no evidence of an end.
  bool continue_needs_terminations = false;
  // With an ensemble world model (WorldModel::predict's disagreement): an episode whose step the
  // members disagree on by more than this ends there, truncated (MOReL's unknown-state detector,
  // the critic bootstrapping where it was still known) ...
  std::optional<config::Bounded<double, 0.0, 1e6>> max_disagreement;
  // ... and the imagined reward is lowered by this multiple of the disagreement (MOPO's λ).
  config::Bounded<double, 0.0, 1e6> disagreement_penalty = 0.0;
};

/// How the imagined episodes of a stretch of steps ended (take_end_counts() resets them), the
/// members' mean disagreement over its steps (NaN without an ensemble), and how many of its
/// learned rewards fell outside the data's range (set_data_ranges), before any `bound_reward`
/// clamp: the model's reward head extrapolating (a step that leaves the state bounds is scored at
/// the state it reached).
struct ImaginedEnds {
  std::int64_t time_limit = 0, bounds = 0, terminated = 0, diverged = 0, uncertain = 0;
  std::int64_t rewards_outside_data = 0;
  // Per state entry (q then q̇): the bounds exits through it (the entry furthest outside the
  // range, in extents of the range). Which entry ends imagined episodes tells a model straying
  // from one that merely travels: Hopper's rootx leaves the data's range by moving on.
  std::vector<std::int64_t> bounds_through;
  double disagreement_sum = 0;
  std::int64_t disagreement_count = 0;
  double mean_disagreement() const { return disagreement_count ? disagreement_sum / static_cast<double>(disagreement_count) : NAN; }
};

class WorldModel;
class Physics;

class SurrogateEnvironment final : public Environment,
                                   public PhysicalEnvironment,
                                   public PolicyConditionedEnvironment,
                                   public RenderableEnvironment {
 public:
  struct Config {
    Spec<Environment> real;  // the environment imitated: its spaces, and what is borrowed
    Spec<WorldModel> world_model = "GroundTruth";
    Borrowing borrow;
    bool end_outside_bounds = true;
    std::optional<std::int64_t> max_episode_steps;  // when the time limit is not borrowed
    Precision precision = Precision::float64;
    // With end_outside_bounds: also end (truncate) where a state leaves the range of the start
    // states widened by this multiple of its extent on each side -- where the model has no data.
    // For environments whose states have no natural bounds (MuJoCo's); unset: the spec's bounds only.
    std::optional<config::Bounded<double, 0.0, 1000.0>> data_bounds_margin;
    ImaginedEpisodeGuards guards;
  };
  struct Options {
    Borrowing borrow;
    bool end_outside_bounds = true;
    std::optional<std::int64_t> max_episode_steps;
    Precision precision = Precision::float64;
    c10::Device device{c10::DeviceType::CPU};
    std::uint64_t seed = 0;
    std::optional<double> data_bounds_margin;
    ImaginedEpisodeGuards guards;
  };

  SurrogateEnvironment(const Config& config, BuildContext& ctx);
  SurrogateEnvironment(std::shared_ptr<WorldModel> model, std::shared_ptr<Environment> real, const Options& options);
  /// Without a real environment (planning): `spec` gives the spaces and number of environments,
  /// `physics` what is borrowed; the reset cannot be borrowed (start states come from data).
  SurrogateEnvironment(std::shared_ptr<WorldModel> model, EnvironmentSpec spec, std::shared_ptr<const Physics> physics,
                       const Options& options);

  const EnvironmentSpec& spec() const override { return spec_; }
  StepResult reset(std::optional<std::uint64_t> seed) override;
  StepResult reset_where(const at::Tensor& mask) override;
  StepResult step(const at::Tensor& action) override;
  at::Tensor state() const override;
  StepResult set_state(const at::Tensor& state) override;
  EpisodeProgress progress() const override;
  void set_progress(const EpisodeProgress& progress) override;
  std::shared_ptr<const Physics> physics() const override { return physics_; }
  void set_acting_policy(const Actor* actor) override { actor_ = actor; }
  // Drawn by the real environment's renderer (the states are the same coordinates); a surrogate
  // made without one (planning's) cannot be drawn.
  RenderInfo render_info() const override;
  std::unique_ptr<StateRenderer> make_renderer(RenderSize size) const override;
  void save(TensorMap& out, const std::string& prefix) const override;
  void load(const TensorMap& in, const std::string& prefix) override;

  /// Start states for episodes when the reset is not borrowed: rows are drawn uniformly.
  void set_start_states(const at::Tensor& states);
  /// What the guards bound by: the data's range of rewards and whether it holds a termination.
  void set_data_ranges(double reward_low, double reward_high, bool terminations_seen);
  /// How episodes ended since the last call.
  ImaginedEnds take_end_counts();
  /// The time limit of imagined episodes from now on (branched rollouts); needs an own time limit.
  void set_max_episode_steps(std::int64_t steps);
  WorldModel& world_model() { return *model_; }

 private:
  void initialise();
  /// Whether any episode started (x_ changed).
  bool start_episodes(const at::Tensor& mask);
  at::Tensor observe(const at::Tensor& x) const;
  /// Counts the rows of `exited` (bounds exits) by the entry of x_next furthest outside the range.
  void count_bounds_exits(const at::Tensor& x_next, const at::Tensor& exited);
  /// `unchanged`: whether x_ is still the state final_obs and final_state describe (no episode
  /// started), so that they serve as the next observation and state too.
  StepResult result(const at::Tensor& final_obs, const at::Tensor& reward, const at::Tensor& terminated,
                    const at::Tensor& truncated, const at::Tensor& ep_return, const at::Tensor& ep_length,
                    const at::Tensor& final_state = {}, bool unchanged = false) const;

  std::shared_ptr<WorldModel> model_;
  std::shared_ptr<Environment> real_;
  std::shared_ptr<const Physics> physics_;
  Options options_;
  EnvironmentSpec spec_;
  at::Tensor x_;        // [B, 2N] in the model's precision
  at::Tensor elapsed_;  // [B] int64
  at::Tensor returns_;  // [B] float64
  at::Tensor start_states_;
  at::Tensor low_, high_;
  at::Generator generator_;  // draws start states from recorded data
  const Actor* actor_ = nullptr;  // the acting policy, handed over by whoever steps this
  at::Tensor clip_low_, clip_high_;  // the simulator's clipping bounds (±inf where it does not clip)
  double reward_low_ = -INFINITY, reward_high_ = INFINITY;
  bool terminations_seen_ = true;
  ImaginedEnds ends_;
};

}  // namespace athletes
