#pragma once
// What every learned world model shares (Alg. 6): the state encoding, input and output
// normalisation fitted to the first data it sees, reward and continue heads (ReLU MLPs with MSE),
// minibatch AdamW fitting with gradient clipping, and the guard that keeps non-finite
// predictions out of the optimizer (counted in the metrics). A model only says how it predicts
// x' from (x, u).
#include <ATen/core/Generator.h>
#include <torch/nn/module.h>

#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "athletes/build_context.hpp"
#include "athletes/config/types.hpp"
#include "athletes/environment.hpp"
#include "athletes/numerics/host_mlp.hpp"
#include "athletes/optim/flat_adamw.hpp"
#include "athletes/physics.hpp"
#include "athletes/precision.hpp"
#include "athletes/world_model.hpp"
#include "worlds/common/networks.hpp"
#include "worlds/common/state_encoding.hpp"

namespace athletes {

struct Transitions;

// The continue head's loss: the squared error of its probability (the thesis's, Alg. 7), or the
// Bernoulli cross-entropy of its logit (Dreamer's), whose gradient does not vanish where the
// sigmoid saturates on the wrong side.
ATHLETES_ENUM(ContinueLoss, squared_error, cross_entropy)

// What the reward and continue heads see of a state: the features the dynamics network sees
// (`model`: LNNc's degree-2 products and raw angles included), or the base encoding an MLP model
// sees (`base`: sin q, cos q, the other coordinates and the velocities, standardised). Products
// of unbounded features grow quadratically off the data, and a head trained on them extrapolates
// along with them.
ATHLETES_ENUM(HeadFeatures, model, base)

// How a multi-step loss's gradient reaches the parameters (training.rollout_steps): through the
// fed-back states too (backpropagation through the rollout), or at each step only (the state fed
// back a constant: each step a one-step loss at a state the model's own errors led to, toward
// the recorded next state — "data as demonstrator", Venkatraman et al. 2015).
ATHLETES_ENUM(RolloutGradient, through_states, per_step)

/// How a learned world model is fitted (Table C.1's world-model rows).
struct WorldTraining {
  config::Bounded<std::int64_t, 0, 100000000> num_sgd_iters = 2000;  // per update
  config::Bounded<std::int64_t, 1, 100000000> batch_size = 256;
  config::Bounded<double, 0.0, 1.0> lr = 1e-4;         // lr_dynamics
  config::Bounded<double, 0.0, 1.0> lr_reward = 1e-4;  // reward and continue heads
  config::Bounded<double, 0.0, 10.0> weight_decay = 1e-2;
  config::Bounded<double, 0.0, 1e6> max_grad_norm = 10.0;  // 0: no clipping
  bool learn_reward = true;    // false: the heads stay untrained (a surrogate borrows the real ones)
  bool learn_continue = true;
  ContinueLoss continue_loss = ContinueLoss::squared_error;
  // Terminations and continuations weighted by half their inverse frequency in the fitted data
  // (scikit-learn's "balanced"): CartPole's data holds one termination in ~20-200 rows, and an
  // unweighted head learns "continue" everywhere (measured: imagined episodes then ran past the
  // pole's fall to the state bounds). No effect on data without terminations.
  bool balance_continues = false;
  std::vector<std::int64_t> reward_hidden{64, 64};
  HeadFeatures head_features = HeadFeatures::model;
  // true: the coordinates the task is invariant to shifting (Coordinates::is_invariant: Hopper's
  // rootx) are left out of every feature, the dynamics' and the heads'; the reward head sees
  // their change x' − x instead (Hopper's forward reward). Their velocities stay features. Gymnasium's
  // observations drop rootx for the same reason: a state 10 m down the floor is the same state.
  bool drop_invariant_coordinates = false;
  // The dynamics loss over this many steps (1: the one-step loss). From each drawn row the model
  // is rolled out on its own predictions through the recorded actions of the rows that follow it
  // in its episode (transition_chains.hpp), and the normalised errors of every step reached are
  // averaged. A one-step fit never sees the states its own errors lead to, and planning rolls out
  // on exactly those (measured on Hopper, `athletes world eval`: an LNNc with a one-step error
  // near the MLP's was 3× as far off after 10 imagined steps). Fitted by autograd, not the fused
  // host step; a step costs about as many predictions as the rollouts reach.
  config::Bounded<std::int64_t, 1, 1000> rollout_steps = 1;
  RolloutGradient rollout_gradient = RolloutGradient::through_states;
  // A rollout stops where its state leaves the fitted data's range widened by this share of its
  // extent on each side (state_range.hpp, Dyna's data_bounds_margin rule): beyond it the errors
  // measure nothing the model could have learned, and their gradients through a diverging rollout
  // swamp the rest (measured on Hopper's LNNc, the first fit of 4-step rollouts without a bound:
  // a loss of 3·10⁶, M indefinite on 84 % of the states).
  config::Bounded<double, 0.0, 1000.0> rollout_range_margin = 0.5;
  bool normalize = true;
  // CPU float32: fit the dynamics with the model's hand-written host kernels where it has them
  // (LNNc, a plain-MLP Lagrangian: one fused kernel with a one-stage integrator, RK4's stages as
  // autograd functions of the stage states and the parameters), and the reward and continue heads
  // with HostMlp's; autograd otherwise.
  bool host_kernels = true;
  // Predictions with a gradient (dreaming) through the same kernels as autograd functions (LNNc:
  // host_lagrangian_function.hpp, the network input's jet and the step, or RK4's stages; tested
  // equal to autograd's). false: the ATen closed form and its graph. Measured (2026-12-18, world_model_predict):
  // a Pendulum dreaming step 9.5 / 10.5 against 12.7 / 14.8 CPU-ms, CartPole's 15.1 / 21.5 against
  // 42.3 / 44.8; the default run's five seeds 130.5 against 152.5 CPU-s (medians, in parallel pairs).
  bool host_predictions = true;
  // true: sin q, cos q and their products standardised by the data's spread too (measured on
  // CartPole: open-loop rollouts of every model then diverged, LNNc's state error 3.7e4 at step 100).
  bool standardize_bounded_features = false;
  /// Huber loss on the normalised error with this threshold instead of the squared error:
  /// a few wild predictions (an ill-conditioned mass matrix) then cannot swamp the gradient.
  std::optional<double> huber_delta;  // standardise inputs and scale outputs by the data's statistics
  Precision precision = Precision::float32;
};

/// Mean and scale of features, fitted once from data; applied as an affine map (tensor or jet).
struct Standardizer {
  at::Tensor mean, inv_std;  // undefined: identity
  /// Standardises each feature by the data's mean and spread, except those marked `bounded`
  /// (left as they are: their range is known, the data's spread may be tiny).
  void fit(const at::Tensor& features, const std::vector<bool>& bounded = {});
  template <class V>
  V operator()(const V& x) const {
    if (!mean.defined()) return x;
    return ops::affine(x, inv_std, -mean * inv_std);
  }
};

class LearnedWorld : public WorldModel {
 public:
  at::Tensor dynamics(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override;
  at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const override;
  at::Tensor continues(const at::Tensor& x_next) const override;
  Metrics update(const TransitionBuffer& data, const Actor* actor) override;
  void save(TensorMap& out, const std::string& prefix) const override;
  void load(const TensorMap& in, const std::string& prefix) override;

  /// The dynamics loss of one batch (with the model's extra terms) and its gradient, flat in
  /// the optimizer's layout, as one SGD step of update() computes them: by the autograd
  /// reference, or by the model's host kernels (`on_host`; nullopt where it has none for its
  /// configuration or the batch). For tests of the two paths against each other. `row_table`:
  /// the host step gathers what it can from host_fit_rows() over the batch, as update() does.
  std::optional<std::pair<double, at::Tensor>> dynamics_gradient(const Transitions& batch, const Actor* actor, bool on_host,
                                                                 bool row_table = false);

  /// The multi-step loss (training.rollout_steps) of one SGD step whose drawn rows are `starts`
  /// of `data`, as update() computes it (nullopt: no rollout stayed finite). For tests.
  std::optional<double> rollout_loss(const Transitions& data, const at::Tensor& starts, const Actor* actor = nullptr);

  /// Mean squared one-step error per state dimension on `data`, angles wrapped (no gradient).
  at::Tensor one_step_error(const Transitions& data, const Actor* actor = nullptr) const;
  const StateEncoding& encoding() const { return encoding_; }

 protected:
  LearnedWorld(const WorldTraining& training, BuildContext& ctx, bool raw_angles, std::int64_t degree);
  /// Call at the end of the subclass's constructor, once its parameters are registered on net_.
  void finish_construction();

  /// x' from x [B, 2N] and u [B, U] in the model's dtype (angles unwrapped).
  virtual at::Tensor predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const = 0;
  /// Extra terms of the loss (e.g. regularisers) from what the step's forward passes reported,
  /// and their metrics; called once per SGD step, which then clears `diagnostics`.
  virtual at::Tensor extra_loss(const Transitions& batch, const TrainingDiagnostics& diagnostics, Metrics& metrics) const {
    return {};
  }
  /// What host_dynamics_step() returns: the loss (as the autograd path's, extra terms included)
  /// and the metrics extra_loss() would report.
  struct HostStep {
    double loss = 0;
    Metrics metrics;
  };
  /// Whether host_dynamics_step() serves this model's configuration: one SGD step's dynamics
  /// loss on `batch` with its gradient added to `gradient` (flat, the optimizer's layout and the
  /// parameters' dtype, on the host) by hand-written kernels, without an autograd graph. nullopt:
  /// a non-finite number in this batch (or no host path); the autograd path then takes the step.
  virtual bool fits_on_host() const { return false; }
  /// `rows`: the batch's rows of host_fit_rows()' table (undefined: none, compute them).
  virtual std::optional<HostStep> host_dynamics_step(const Transitions& batch, const Actor* actor, at::Tensor& gradient,
                                                     const at::Tensor& rows) const {
    return std::nullopt;
  }
  /// What the host steps of one update would compute per row again and again, computed once for
  /// every stored transition: a [rows, C] table whose batch rows update() hands to each step
  /// (undefined: nothing to share). LNNc's is the actor's jet at the stored states, a constant
  /// of the fit.
  virtual at::Tensor host_fit_rows(const Transitions& all, const Actor* actor) const { return {}; }
  /// Where each of the dynamics parameters starts in the flat layout (the order of net_->in_order()).
  std::int64_t flat_offset(const at::Tensor& parameter) const;

  /// A model fitted in closed form (SINDy's regression) rather than by SGD fits itself to all the
  /// data here, once per update, and returns its metrics; the SGD loop then trains only the
  /// reward and continue heads. nullopt (the default): the dynamics are fitted by SGD.
  virtual std::optional<Metrics> fit_dynamics(const Transitions& all) { return std::nullopt; }
  /// Fits the input standardisation and output scales to the first data seen.
  virtual void fit_normalization(const Transitions& all);

  /// Wrapped state difference a − b (angles into [−π, π)).
  at::Tensor state_difference(const at::Tensor& a, const at::Tensor& b) const;

  WorldTraining training_;
  BuildContext ctx_;
  EnvironmentSpec spec_;
  std::shared_ptr<const Physics> physics_;
  StateEncoding encoding_;
  std::int64_t n_ = 0, u_dim_ = 0;
  double dt_ = 0;
  at::TensorOptions options_;
  at::Tensor angle_mask_;      // [2N] bool
  mutable at::Generator generator_;
  std::shared_ptr<ParameterTree> net_;    // the dynamics parameters
  std::shared_ptr<ParameterTree> heads_;  // reward and continue heads
  Standardizer features_;      // of encoding_.features(x)
  StateEncoding head_encoding_;   // what the heads see: encoding_, or its base (training.head_features)
  Standardizer head_standardizer_;  // of head_encoding_.features(x): features_ where the encodings agree
  at::Tensor u_scale_;         // [U]: inputs are divided by it
  at::Tensor delta_scale_;     // [2N]: std of the wrapped one-step change x' − x
  bool fitted_ = false;
  // The continue head's weights for this update's rows that terminated and that continued.
  double termination_weight_ = 1.0, continuation_weight_ = 1.0;

 private:
  at::Tensor head_input(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const;
  /// x' − x of the coordinates the features leave out (head_encoding_.invariant), [B, I], scaled
  /// by their one-step changes' spread: what the reward head sees of them.
  at::Tensor invariant_change(const at::Tensor& x, const at::Tensor& x_next) const;
  at::Tensor invariant_columns_;  // [I] long; undefined: none left out
  /// The autograd loss of `batch` (its non-finite rows dropped from it and counted); undefined
  /// when no row is finite.
  at::Tensor autograd_dynamics_loss(Transitions& batch, const Actor* actor, TrainingDiagnostics& diagnostics, Metrics& extra,
                                    std::int64_t& non_finite_rows) const;
  /// The multi-step loss (training.rollout_steps) of the rollouts from the rows `starts` of the
  /// data along their successors; a rollout that meets a non-finite prediction is dropped from
  /// the step (counted). Adds the mean rollout length to `extra`. Undefined when no rollout stays
  /// finite.
  /// What the rollouts of one update follow: the successors of its rows and the range they stay in.
  struct RolloutData {
    const Transitions& all;
    at::Tensor successors;  // successor_rows(all)
    at::Tensor low, high;   // [2N] in the model's options: the widened range of the data's states
  };
  at::Tensor autograd_rollout_loss(const RolloutData& data, at::Tensor starts, const Actor* actor, TrainingDiagnostics& diagnostics,
                                   Metrics& extra, std::int64_t& non_finite_rows) const;
  RolloutData rollout_data(const Transitions& all) const;
  /// One SGD step of the reward and continue heads on the host kernels (HostMlp, PPO's): the
  /// autograd path's losses and AdamW step, without its graph; adds the losses to the sums.
  void host_heads_step(const Transitions& batch, double& reward_loss, double& continue_loss);
  /// Predictions without a graph (planning, dreaming's continuation masks) run the heads on
  /// HostMlp where they are trained there: ~8 ATen operators fewer per head and call, which at
  /// planning's 32 rows is most of the head's time.
  bool heads_on_host(const at::Tensor& input) const;
  /// The output [B] of a head shaped as `shape` at `input`, from its parameters at `offset` in the
  /// heads' flat buffer.
  at::Tensor host_head(const HostMlp& shape, std::int64_t offset, const at::Tensor& input) const;
  /// Whether the heads see features of their own (training.head_features = base on a model whose
  /// encoding is not the base one).
  bool heads_have_own_features() const;
  /// The heads' standardised features of x [B, 2N] (autograd path).
  at::Tensor head_features(const at::Tensor& x) const;
  /// The heads' standardised features of x [B, 2N] into out's columns from `column` on (float32, CPU).
  void host_features(const at::Tensor& x, at::Tensor& out, std::int64_t column) const;
  /// The same as a [B, F] tensor of their own.
  at::Tensor host_features(const at::Tensor& x) const;
  Mlp reward_head_, continue_head_;
  std::unique_ptr<HostMlp> reward_host_, continue_host_;  // CPU float32 heads with training.host_kernels
  std::vector<float> head_gradient_;
  std::unique_ptr<FlatAdamW> optimizer_, head_optimizer_;
  std::int64_t updates_ = 0;
};

}  // namespace athletes
