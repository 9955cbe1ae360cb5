#pragma once
// Any world model behind the Environment interface (§3.3, §B.3.1). It may borrow the real
// environment's reward, termination rule, time limit and reset distribution, or start from
// states sampled from recorded data. Imagined episodes are also truncated when they leave the
// state bounds and terminated when the model diverges (non-finite states).
#include <ATen/core/Generator.h>

#include <memory>
#include <optional>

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
  };
  struct Options {
    Borrowing borrow;
    bool end_outside_bounds = true;
    std::optional<std::int64_t> max_episode_steps;
    Precision precision = Precision::float64;
    c10::Device device{c10::DeviceType::CPU};
    std::uint64_t seed = 0;
    std::optional<double> data_bounds_margin;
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
  WorldModel& world_model() { return *model_; }

 private:
  void initialise();
  /// Whether any episode started (x_ changed).
  bool start_episodes(const at::Tensor& mask);
  at::Tensor observe(const at::Tensor& x) const;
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
};

}  // namespace athletes
