#pragma once
// LNNc, the Lagrangian neural network for control (thesis §3.1.3, Fig. 3.3). A network
// (lagrangian_network.hpp) maps (features of x = (q, q̇), optionally the action) to L; here q̈
// follows from the Euler–Lagrange equation with M solved (euler_lagrange.hpp), forces are added,
// and the state is stepped by the environment's integration scheme.
//   partial      the action is an input of L like any other;
//   full         L̃(q, q̇) = L(q, q̇, π(q, q̇)): the actor inside L, every derivative total;
//                the action's value is the recorded one, its derivatives the actor's
//                (`world_action: taken`), or the actor's own action (`actor`, Alg. 6 literally);
//   generalized  plus a network for a non-conservative generalised force (Xiao et al., Eq. 11).
// Actions may also enter as an input-affine generalised force F = B·u (`action_input: force`
// or `both`, a generalised-force variant): then L can ignore the action and full mode collapses
// toward partial, so Table C.1's default keeps the action inside L only.
// The reference path (ATen, autograd) is lnnc.cpp; the host kernels' paths are lnnc_host.cpp.
#include <ATen/core/Tensor.h>

#include <optional>
#include <vector>

#include "athletes/config/types.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/lnn/host_lagrangian_fit.hpp"
#include "worlds/lnn/host_lagrangian_function.hpp"
#include "worlds/lnn/lagrangian_network.hpp"

namespace athletes {

ATHLETES_ENUM(LagrangianMode, partial, full)
// Where the action enters: inside L only (Table C.1's `is_generalized: false`, the default), as
// a learned input-affine generalised force B·u only, or both.
ATHLETES_ENUM(ActionInput, lagrangian, force, both)
ATHLETES_ENUM(DerivativePath, closed_form, autograd)
ATHLETES_ENUM(WorldAction, taken, actor)

class LNNc final : public LearnedWorld {
 public:
  struct Config {
    LagrangianMode mode = LagrangianMode::partial;
    bool generalized = false;
    ActionInput action_input = ActionInput::lagrangian;
    LagrangianArchitecture architecture = LagrangianArchitecture::blocks;
    std::vector<std::int64_t> hidden{64, 64};
    Activation activation = Activation::softplus;  // of the `mlp` architecture
    config::Bounded<std::int64_t, 1, 100000> num_lagrangians = 1000;
    config::Bounded<std::int64_t, 1, 64> ensemble = 1;  // members whose Lagrangians are averaged
    config::Bounded<std::int64_t, 1, 2> polynomial_degree = 2;
    bool raw_angles = true;  // the wrapped angle as a feature beside sin and cos
    config::Bounded<std::int64_t, 1, 1024> se_ratio = 4;
    config::Bounded<double, 0.0, 0.9> dropout = 0.0;
    config::Bounded<double, 0.0, 1e6> mass_regularizer = 1e-3;      // εI added to M
    config::Bounded<double, 0.0, 1e6> velocity_regularizer = 0.0;   // c|q̇|² added to L
    config::Bounded<double, 0.0, 1e6> mass_penalty = 0.0;  // weight of mean relu(−λ_min(M))² in the loss
    std::optional<Integrator> integrator;  // default: the simulator's scheme, semi-implicit for explicit Euler
    DerivativePath derivatives = DerivativePath::closed_form;
    WorldAction world_action = WorldAction::taken;
    WorldTraining training;
  };

  LNNc(const Config& c, BuildContext& ctx);
  bool takes_actor_jet() const override { return full_mode() && config_.derivatives == DerivativePath::closed_form; }
  /// λ_min / |λ|_max of M + εI (the matrix its accelerations solve with) at (x, u): scale-free,
  /// 1 for a multiple of the identity, <= 0 where no kinetic energy fits the learned L (−∞
  /// where M is not finite).
  at::Tensor physical_margin(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override;

 private:
  // The simulator's scheme, except that explicit Euler becomes semi-implicit Euler: explicit Euler
  // adds energy to every oscillation at each step, and a learned Lagrangian rolled out open-loop
  // leaves the data (CartPole's pole falls and swings) where that gain compounds. Measured on
  // CartPole (bench/world_accuracy, a trained agent's trajectories, seed 0): state error after
  // 100 steps 19.6 with explicit Euler, 0.40 with semi-implicit Euler (MLP: 0.41).
  static Integrator default_integrator(Integrator simulator);

  // L(x, u) [B, 1] on tensors or jets; `action` is the action's representation in the same type.
  template <class V>
  V lagrangian_input(const V& x, const V* action) const;

  template <class V>
  V lagrangian(const V& x, const V* action, const ForwardMode& mode) const;

  // The generalised force Q [B, N] on the equation's right side (B·u and the force network), or
  // undefined where the model has neither.
  at::Tensor forces(const at::Tensor& x, const at::Tensor& u) const;
  bool has_forces() const { return config_.action_input != ActionInput::lagrangian || config_.generalized; }

  // M, C and ∇_q L of the Euler–Lagrange equation at the states x.
  // `actor` null: partial derivatives (only the sign choice at construction asks for them in full
  // mode; everything that predicts with a full-mode model must hand it the actor).
  LagrangianTerms euler_lagrange_terms(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const;

  at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const;

  // Full mode differentiates L(q, q̇, π(q, q̇)): without the actor it would silently become the
  // partial model, which nobody fitted.
  bool full_mode() const { return config_.mode == LagrangianMode::full && config_.action_input != ActionInput::force; }

  at::Tensor predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const override;

  // ---- the host kernels' paths (lnnc_host.cpp), tested against the reference path above ----

  // Predictions without a graph on the host kernels, as the fit (`training.host_kernels`).
  bool forwards_on_host(const at::Tensor& x) const;

  // Predictions (dreaming, planning, measurements) on the host kernels where asked for
  // (`training.host_predictions`); the autograd fit keeps the reference path.
  bool predicts_on_host(const at::Tensor& x) const;

  // The network input's jet in the N + 1 directions (the features and the actor's derivatives),
  // the Lagrangian's terms, q̈ and the step on host kernels, each an autograd function
  // (host_lagrangian_function.hpp) differentiable in x, u and the actor's jet.
  at::Tensor host_predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const;

  // The network input's jet at x as an autograd function of x and the actor (in full mode).
  // `constant_actor`: a fit at a data state, where the actor's jet is a constant.
  HostLagrangianInputJet host_input_jet(const at::Tensor& x, const at::Tensor& u, const Actor* actor, bool constant_actor = false) const;

  // The hidden layers' parameters and the summed heads; `trained`: as the fit's variables (their
  // gradients formed), else detached (constants: dreaming steps only the actor).
  struct HostParameters {
    std::vector<at::Tensor> weights, biases;
    at::Tensor head;
  };
  HostParameters host_parameters(bool trained) const;

  // Integrator stages on the host kernels (the integrators the fused step does not serve, RK4,
  // and any integrator of a model with generalised forces, which the stages add in ATen):
  // the fit where `training.host_kernels`, predictions where `training.host_predictions`. The
  // one-stage integrators' autograd path stays the ATen reference the fused kernels are held to.
  bool stages_on_host(const at::Tensor& x, const ForwardMode& mode) const;

  // One stage's q̈ as autograd functions (the actor's jet, the input's jet, the Lagrangian's
  // terms and the solve), differentiable in the stage state, the action and — in a fit — the
  // parameters; the mass diagnostics and penalty as accelerations() reports them.
  at::Tensor host_accelerations(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const;

  // What the host kernels compute with, apart from the batch's sizes and the loss.
  HostLagrangianProblem host_problem() const;

  // The host kernels (host_lagrangian_fit.hpp) serve one plain-MLP member with the action
  // inside L (and maybe a force too) and closed-form derivatives; the fused fit and step a
  // one-stage integrator without generalised forces.
  bool serves_on_host() const;
  bool fits_on_host() const override;

  // What the parameters do not change: the network input's jet (features, the action and in
  // full mode the actor's derivatives) in the N + 1 directions, on the host (no graph).
  struct HostInputs {
    at::Tensor x, values, tangents, curvatures, jacobian_q;
  };
  // `actor_rows`: the batch's rows of host_fit_rows()' table, or undefined (the actor's jet is
  // evaluated here).
  HostInputs host_inputs(const at::Tensor& x_in, const at::Tensor& u, const Actor* actor, const at::Tensor& actor_rows = {}) const;

  // The actor does not change during a fit: its jet at every stored state, once per update.
  at::Tensor host_fit_rows(const Transitions& all, const Actor* actor) const override;

  template <class T>
  std::vector<HostLagrangianLayer<T>> host_layers(T* gradient) const;

  // A prediction without a graph (planning, the planning gate's measurement) on the host kernels:
  // no ATen operator per layer or per jet. nullopt where a row's q̈ is not finite: the reference
  // path then gives NaN in that row only.
  std::optional<at::Tensor> host_forward(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const;

  std::optional<HostStep> host_dynamics_step(const Transitions& batch, const Actor* actor, at::Tensor& gradient,
                                             const at::Tensor& rows) const override;

  // ---- the fit's set-up and diagnostics ----

  void fit_normalization(const Transitions& all) override;

  // L and −L (with −F) describe the same motion, but M + εI is well conditioned only where M is
  // positive definite. A random Lagrangian may start with M negative on most states (measured:
  // one seed in three on Pendulum); fitted from there, M changed sign across the state space,
  // its singular states gave q̈ outliers and the model ended worse than constant velocity. So
  // the initial sign is chosen under which M is positive definite on most of the first data.
  void orient_kinetic_energy(const Transitions& all);

  static void negate(const Dense& d);

  void record_mass_statistics(const at::Tensor& M, TrainingDiagnostics& d) const;

  at::Tensor extra_loss(const Transitions&, const TrainingDiagnostics& d, Metrics& metrics) const override;

  Config config_;
  Integrator integrator_;
  LagrangianNetwork lagrangian_;
  at::Tensor input_matrix_;  // B in F = B·u
  Mlp force_net_;
};

}  // namespace athletes
