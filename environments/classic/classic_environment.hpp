#pragma once
// The batched classic-control environments. A `Model` is one environment's physics on raw
// doubles (EnvPool's shape: the concrete environment implements reset, step and observe; this
// class owns seeding, time limits, auto-reset, episode statistics and the output tensors).
//
// A Model provides:
//   static constexpr int kStateSize, kQ (number of generalised coordinates), kObsSize;
//   static constexpr bool kDiscrete;  struct State (trivially copyable);
//   static constexpr std::int64_t kDefaultMaxSteps, kActionSize;
//   static EnvironmentSpec spec(ObservationLayout);  (id, dt, spaces, names, coordinates, forces)
//   static std::shared_ptr<const Physics> physics();  (the same equations on tensors)
//   static void reset(Pcg64&, State&);
//   static Outcome step(State&, Action);  (Action: std::int64_t or float)
//   static void observe(const State&, float* gymnasium_observation);
//   static void to_generalized(const State&, double* x);  static void from_generalized(const double* x, State&);
//   static RenderInfo render_info();  static std::unique_ptr<StateRenderer> renderer(RenderSize);  (its picture)
#include <cstdint>
#include <cstring>
#include <optional>
#include <type_traits>
#include <vector>

#include "athletes/build_context.hpp"
#include "athletes/config/types.hpp"
#include "athletes/environment.hpp"
#include "athletes/render.hpp"
#include "environments/classic/model_types.hpp"
#include "environments/classic/pcg64.hpp"

namespace athletes::classic {

struct ClassicConfig {
  config::Bounded<std::int64_t, 1, 16777216> num_envs = 1;
  std::optional<std::int64_t> max_episode_steps;  // default: Gymnasium's registration; 0: no limit
  ObservationLayout observation = ObservationLayout::gymnasium;
  bool autoreset = true;  // false: a finished sub-environment waits for reset() (Gymnasium's single-env API)
};

/// The non-template part: output tensors, action conversion, RNGs and counters.
class ClassicEnvironmentBase : public Environment, public PhysicalEnvironment, public RenderableEnvironment {
 public:
  const EnvironmentSpec& spec() const override { return spec_; }
  EpisodeProgress progress() const override;
  void set_progress(const EpisodeProgress& progress) override;

 protected:
  ClassicEnvironmentBase(EnvironmentSpec spec, const ClassicConfig& config, std::int64_t default_max_steps,
                         std::int64_t generalized_size);

  struct Outputs {
    float* observation;
    double* reward;
    bool* terminated;
    bool* truncated;
    float* final_observation;
    double* episode_return;
    std::int64_t* episode_length;
    double* state;        // [B, 2N]
    double* final_state;  // [B, 2N]
  };
  /// Switches to the other output set (the previous result stays valid) and returns its memory.
  Outputs begin_outputs();
  StepResult current_result() const;
  /// The actions as contiguous int64 (Discrete) or float32 (Box) of the right shape, validated.
  const std::int64_t* discrete_actions(const at::Tensor& action);
  const float* box_actions(const at::Tensor& action);
  double* new_state_tensor(at::Tensor& out) const;  // [B, 2N] float64
  const bool* read_mask(const at::Tensor& mask, at::Tensor& keep) const;
  const double* read_state_tensor(const at::Tensor& x, at::Tensor& keep) const;
  void save_common(TensorMap& out, const std::string& prefix, const void* states, std::size_t bytes) const;
  void load_common(const TensorMap& in, const std::string& prefix, void* states, std::size_t bytes);

  EnvironmentSpec spec_;
  std::int64_t num_envs_;
  std::int64_t obs_size_;
  std::int64_t generalized_size_;
  std::vector<Pcg64> rngs_;
  std::vector<std::int64_t> elapsed_;
  std::vector<double> returns_;

 private:
  StepResult results_[2];
  int current_ = 0;
  at::Tensor action_buffer_;
};

template <class Model>
class ClassicEnvironment final : public ClassicEnvironmentBase {
 public:
  using Config = ClassicConfig;
  using State = typename Model::State;
  static_assert(std::is_trivially_copyable_v<State>);

  ClassicEnvironment(const Config& config, BuildContext&)
      : ClassicEnvironmentBase(Model::spec(config.observation), config, Model::kDefaultMaxSteps, 2 * Model::kQ),
        layout_(config.observation),
        autoreset_(config.autoreset),
        states_(static_cast<std::size_t>(num_envs_)) {}

  StepResult reset(std::optional<std::uint64_t> seed) override {
    if (seed)
      for (std::int64_t i = 0; i < num_envs_; ++i) rngs_[i].seed(*seed + static_cast<std::uint64_t>(i));
    return start_episodes(nullptr);
  }

  StepResult reset_where(const at::Tensor& mask) override {
    at::Tensor keep;
    return start_episodes(read_mask(mask, keep));
  }

  StepResult step(const at::Tensor& action) override {
    if constexpr (Model::kDiscrete) return step_with(discrete_actions(action));
    else return step_with(box_actions(action));
  }

  at::Tensor state() const override {
    at::Tensor x;
    double* p = new_state_tensor(x);
    for (std::int64_t i = 0; i < num_envs_; ++i) Model::to_generalized(states_[i], p + i * generalized_size_);
    return x;
  }

  StepResult set_state(const at::Tensor& x) override {
    at::Tensor keep;
    const double* p = read_state_tensor(x, keep);
    Outputs out = begin_outputs();
    for (std::int64_t i = 0; i < num_envs_; ++i) {
      Model::from_generalized(p + i * generalized_size_, states_[i]);
      write_observation(states_[i], out.observation + i * obs_size_);
      Model::to_generalized(states_[i], out.state + i * generalized_size_);
      clear_flags(out, i);
    }
    return current_result();
  }

  /// One sub-environment's raw simulator state (Gymnasium's `env.unwrapped.state` layout).
  State& raw_state(std::int64_t i) { return states_[static_cast<std::size_t>(i)]; }

  void save(TensorMap& out, const std::string& prefix) const override {
    save_common(out, prefix, states_.data(), states_.size() * sizeof(State));
  }
  void load(const TensorMap& in, const std::string& prefix) override {
    load_common(in, prefix, states_.data(), states_.size() * sizeof(State));
  }

  std::shared_ptr<const Physics> physics() const override { return Model::physics(); }

  RenderInfo render_info() const override { return Model::render_info(); }
  std::unique_ptr<StateRenderer> make_renderer(RenderSize size) const override { return Model::renderer(size); }

 private:
  // Starts a new episode in every sub-environment (mask null) or in the masked ones.
  StepResult start_episodes(const bool* mask) {
    Outputs out = begin_outputs();
    for (std::int64_t i = 0; i < num_envs_; ++i) {
      if (!mask || mask[i]) {
        Model::reset(rngs_[i], states_[i]);
        elapsed_[i] = 0;
        returns_[i] = 0;
      }
      write_observation(states_[i], out.observation + i * obs_size_);
      Model::to_generalized(states_[i], out.state + i * generalized_size_);
      clear_flags(out, i);
    }
    return current_result();
  }

  template <class A>
  StepResult step_with(const A* actions) {
    Outputs out = begin_outputs();
    const std::int64_t limit = spec_.max_episode_steps;
    for (std::int64_t i = 0; i < num_envs_; ++i) {
      State& s = states_[i];
      const Outcome o = Model::step(s, actions[i * Model::kActionSize]);
      const std::int64_t t = ++elapsed_[i];
      returns_[i] += o.reward;
      const bool truncated = limit > 0 && t >= limit;
      float* obs = out.observation + i * obs_size_;
      out.reward[i] = o.reward;
      out.terminated[i] = o.terminated;
      out.truncated[i] = truncated;
      if (o.terminated || truncated) {
        write_observation(s, out.final_observation + i * obs_size_);
        Model::to_generalized(s, out.final_state + i * generalized_size_);
        out.episode_return[i] = returns_[i];
        out.episode_length[i] = t;
        if (autoreset_) {  // same-step auto-reset
          Model::reset(rngs_[i], s);
          elapsed_[i] = 0;
          returns_[i] = 0;
        }
      } else {
        out.episode_return[i] = 0;
        out.episode_length[i] = 0;
      }
      write_observation(s, obs);
      Model::to_generalized(s, out.state + i * generalized_size_);
    }
    return current_result();
  }

  void write_observation(const State& s, float* obs) const {
    if (layout_ == ObservationLayout::gymnasium) {
      Model::observe(s, obs);
    } else {
      double x[2 * Model::kQ];
      Model::to_generalized(s, x);
      for (int k = 0; k < 2 * Model::kQ; ++k) obs[k] = static_cast<float>(x[k]);
    }
  }

  static void clear_flags(const Outputs& out, std::int64_t i) {
    out.reward[i] = 0;
    out.terminated[i] = false;
    out.truncated[i] = false;
    out.episode_return[i] = 0;
    out.episode_length[i] = 0;
  }

  ObservationLayout layout_;
  bool autoreset_;
  std::vector<State> states_;
};

/// The spec of a model in the chosen observation layout.
EnvironmentSpec with_layout(EnvironmentSpec spec, ObservationLayout layout, std::vector<double> generalized_low,
                            std::vector<double> generalized_high);

}  // namespace athletes::classic
