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
#include <ATen/ATen.h>
#include <torch/torch.h>

#include <optional>

#include "athletes/derivatives.hpp"
#include "athletes/registry.hpp"
#include "athletes/transition_buffer.hpp"
#include "worlds/common/integrate.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/lnn/actor_jet_table.hpp"
#include "worlds/lnn/euler_lagrange.hpp"
#include "worlds/lnn/host_lagrangian_fit.hpp"
#include "worlds/lnn/host_lagrangian_function.hpp"
#include "worlds/lnn/host_lagrangian_inputs.hpp"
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

  LNNc(const Config& c, BuildContext& ctx)
      : LearnedWorld(c.training, ctx, c.raw_angles, c.polynomial_degree), config_(c) {
    integrator_ = c.integrator ? *c.integrator : default_integrator(physics_ ? physics_->integrator() : Integrator::euler);
    if (dt_ <= 0) throw std::invalid_argument(spec_.id + ": LNNc needs the environment's time step");
    const bool action_in_l = c.action_input != ActionInput::force;
    const std::int64_t in = encoding_.size() + (action_in_l ? u_dim_ : 0);
    const LagrangianNetwork::Shape shape{c.architecture, c.hidden,   c.activation, c.num_lagrangians,
                                         c.ensemble,     c.se_ratio, c.dropout,    c.velocity_regularizer};
    lagrangian_ = LagrangianNetwork(*net_, in, n_, shape, generator_);
    if (c.action_input != ActionInput::lagrangian)
      input_matrix_ = net_->add("force_input_matrix", (at::rand({n_, u_dim_}, generator_) * 2 - 1) * 0.1);
    if (c.generalized)
      force_net_ = Mlp(*net_, "generalized_force", encoding_.size() + u_dim_, c.hidden, n_, Activation::softplus, generator_);
    finish_construction();
  }

 private:
  // The simulator's scheme, except that explicit Euler becomes semi-implicit Euler: explicit Euler
  // adds energy to every oscillation at each step, and a learned Lagrangian rolled out open-loop
  // leaves the data (CartPole's pole falls and swings) where that gain compounds. Measured on
  // CartPole (bench/world_accuracy, a trained agent's trajectories, seed 0): state error after
  // 100 steps 19.6 with explicit Euler, 0.40 with semi-implicit Euler (MLP: 0.41).
  static Integrator default_integrator(Integrator simulator) {
    return simulator == Integrator::euler ? Integrator::semi_implicit_euler : simulator;
  }

  // L(x, u) [B, 1] on tensors or jets; `action` is the action's representation in the same type.
  template <class V>
  V lagrangian_input(const V& x, const V* action) const {
    V in = features_(encoding_.features(x));
    if (action) in = ops::cat({in, ops::affine(*action, 1.0 / u_scale_, at::Tensor())});
    return in;
  }

  template <class V>
  V lagrangian(const V& x, const V* action, const ForwardMode& mode) const {
    return lagrangian_(lagrangian_input(x, action), x, mode);
  }

  at::Tensor forces(const at::Tensor& x, const at::Tensor& u) const {
    at::Tensor F;
    if (input_matrix_.defined()) F = at::mm(u / u_scale_, input_matrix_.t());
    if (config_.generalized) {
      auto f = force_net_(at::cat({features_(encoding_.features(x)), u / u_scale_}, 1));
      F = F.defined() ? F + f : f;
    }
    return F;
  }

  // M, C and ∇_q L of the Euler–Lagrange equation at the states x.
  // `actor` null: partial derivatives (only the sign choice at construction asks for them in full
  // mode; everything that predicts with a full-mode model must hand it the actor).
  LagrangianTerms euler_lagrange_terms(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
    const bool action_in_l = config_.action_input != ActionInput::force;
    const bool full = actor && action_in_l;
    LagrangianTerms terms;
    if (config_.derivatives == DerivativePath::closed_form) {
      const Jet X = Jet::variable(x);
      Jet A;
      if (full) {
        // A fit leaves the actor alone: at a data state (not an RK4 stage, which depends on the
        // model) the actor's jet is a constant, and no graph to the actor's parameters is built.
        std::optional<at::NoGradGuard> constant;
        if (mode.training && !x.requires_grad()) constant.emplace();
        A = actor->physical_input_jet(X);
        if (config_.world_action == WorldAction::taken) A = A.with_value(u);
      } else if (action_in_l) {
        A = Jet::constant(u, 2 * n_);
      }
      terms = lagrangian_.terms(lagrangian_input(X, action_in_l ? &A : nullptr), X, mode);
    } else {
      auto L = [&](const at::Tensor& xs) {
        at::Tensor a = u;
        if (full) {
          const at::Tensor pi = actor->physical_input(xs);
          a = config_.world_action == WorldAction::taken ? u + pi - pi.detach() : pi;
        }
        return lagrangian(xs, action_in_l ? &a : nullptr, mode).squeeze(1);
      };
      terms = lagrangian_terms(hessian_autograd(L, x, /*create_graph=*/true), n_);
    }
    return terms;
  }

  at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
    if (stages_on_host(x, mode)) return host_accelerations(x, u, actor, mode);
    const at::Tensor qdot = x.narrow(1, n_, n_);
    const LagrangianTerms terms = euler_lagrange_terms(x, u, full_mode() ? actor : nullptr, mode);
    if (mode.diagnostics) {
      record_mass_statistics(terms.mass, *mode.diagnostics);
      if (config_.mass_penalty > 0) {
        // A physical mass matrix is positive definite: penalise negative eigenvalues.
        const at::Tensor M = 0.5 * (terms.mass + terms.mass.transpose(1, 2));
        const at::Tensor lowest = n_ == 1 ? M.select(2, 0).select(1, 0) : std::get<0>(at::linalg_eigh(M)).select(1, 0);
        const at::Tensor p = at::relu(-lowest).pow(2).nan_to_num(0.0, 0.0, 0.0).mean();
        at::Tensor& penalty = mode.diagnostics->penalty;
        penalty = penalty.defined() ? penalty + p : p;
      }
    }
    return euler_lagrange_accelerations(terms, qdot, forces(x, u), config_.mass_regularizer);
  }

  // Full mode differentiates L(q, q̇, π(q, q̇)): without the actor it would silently become the
  // partial model, which nobody fitted.
  bool full_mode() const { return config_.mode == LagrangianMode::full && config_.action_input != ActionInput::force; }

  at::Tensor predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const override {
    if (full_mode() && !actor)
      throw std::invalid_argument(spec_.id + ": LNNc in full mode needs the acting policy (the actor is inside its Lagrangian), and none was handed to it");
    if (!mode.training && !at::GradMode::is_enabled() && forwards_on_host(x))
      if (std::optional<at::Tensor> x_next = host_forward(x, u, actor)) return *x_next;
    if (!mode.training && predicts_on_host(x)) return host_predict(x, u, actor);
    return integrate(x, dt_, integrator_, [&](const at::Tensor& s) { return accelerations(s, u, actor, mode); });
  }

  // Predictions without a graph on the host kernels, as the fit (`training.host_kernels`).
  bool forwards_on_host(const at::Tensor& x) const {
    return training_.host_kernels && fits_on_host() && x.is_cpu() && x.scalar_type() == options_.dtype().toScalarType() &&
           (x.scalar_type() == at::kFloat || x.scalar_type() == at::kDouble);
  }

  // Predictions (dreaming, planning, measurements) on the host kernels where asked for
  // (`training.host_predictions`); the autograd fit keeps the reference path.
  bool predicts_on_host(const at::Tensor& x) const {
    return training_.host_predictions && fits_on_host() && x.is_cpu() && (x.scalar_type() == at::kFloat || x.scalar_type() == at::kDouble);
  }

  // The network input's jet in the N + 1 directions (the features and the actor's derivatives),
  // the Lagrangian's terms, q̈ and the step on host kernels, each an autograd function
  // (host_lagrangian_function.hpp) differentiable in x, u and the actor's jet.
  at::Tensor host_predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const {
    const HostLagrangianInputJet in = host_input_jet(x, u, actor);
    const HostParameters net = host_parameters(/*trained=*/false);
    return host_lagrangian_step(host_problem(), in.z, in.tangents, in.curvatures, in.jacobian_q, x, net.weights, net.biases, net.head);
  }

  // The network input's jet at x as an autograd function of x and the actor (in full mode).
  // `constant_actor`: a fit at a data state, where the actor's jet is a constant.
  HostLagrangianInputJet host_input_jet(const at::Tensor& x, const at::Tensor& u, const Actor* actor, bool constant_actor = false) const {
    at::Tensor value = u, jacobian, hessian;
    if (full_mode()) {
      std::optional<at::NoGradGuard> constant;
      if (constant_actor) constant.emplace();
      const Jet a = actor->physical_input_jet(Jet::variable(x));
      if (config_.world_action == WorldAction::actor) value = a.value.to(x.scalar_type());
      jacobian = a.jacobian.to(x.scalar_type());
      if (a.hessian.defined()) hessian = a.hessian.to(x.scalar_type());
    }
    return host_lagrangian_input_jet(encoding_, features_.mean, features_.inv_std, x, value / u_scale_, jacobian, hessian, 1.0 / u_scale_);
  }

  // The hidden layers' parameters and the summed heads; `trained`: as the fit's variables (their
  // gradients formed), else detached (constants: dreaming steps only the actor).
  struct HostParameters {
    std::vector<at::Tensor> weights, biases;
    at::Tensor head;
  };
  HostParameters host_parameters(bool trained) const {
    const Mlp& net = lagrangian_.mlps().front();
    auto as_used = [&](const at::Tensor& t) { return trained ? t : t.detach(); };
    HostParameters p;
    for (std::size_t l = 0; l + 1 < net.layers.size(); ++l) {
      p.weights.push_back(as_used(net.layers[l].W));
      p.biases.push_back(as_used(net.layers[l].b));
    }
    p.head = as_used(net.layers.back().W).sum(0);
    return p;
  }

  // Integrator stages on the host kernels (the integrators the fused step does not serve: RK4):
  // the fit where `training.host_kernels`, predictions where `training.host_predictions`. The
  // one-stage integrators' autograd path stays the ATen reference the fused kernels are held to.
  bool stages_on_host(const at::Tensor& x, const ForwardMode& mode) const {
    return (mode.training ? training_.host_kernels : training_.host_predictions) && serves_on_host() && !fits_on_host() && x.is_cpu() &&
           x.scalar_type() == options_.dtype().toScalarType() && (x.scalar_type() == at::kFloat || x.scalar_type() == at::kDouble);
  }

  // One stage's q̈ as autograd functions (the actor's jet, the input's jet, the Lagrangian's
  // terms and the solve), differentiable in the stage state, the action and — in a fit — the
  // parameters; the mass diagnostics and penalty as accelerations() reports them.
  at::Tensor host_accelerations(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
    const HostLagrangianInputJet in = host_input_jet(x, u, actor, mode.training && !x.requires_grad());
    const HostParameters net = host_parameters(mode.training);
    const bool penalty = mode.diagnostics && config_.mass_penalty > 0;
    const HostLagrangianStageResult stage = host_lagrangian_stage(host_problem(), in.z, in.tangents, in.curvatures, in.jacobian_q, net.weights,
                                                                  net.biases, net.head, penalty);
    if (mode.diagnostics) {
      mode.diagnostics->sums["mass_not_pd"] += static_cast<double>(stage.indefinite);
      mode.diagnostics->sums["mass_samples"] += static_cast<double>(x.size(0));
      if (penalty) {
        at::Tensor& sum = mode.diagnostics->penalty;
        sum = sum.defined() ? sum + stage.penalty : stage.penalty;
      }
    }
    return stage.qdd;
  }

  // What the host kernels compute with, apart from the batch's sizes and the loss.
  HostLagrangianProblem host_problem() const {
    HostLagrangianProblem p;
    p.coordinates = n_;
    p.activation = lagrangian_.shape().activation;
    p.integrator = integrator_;
    p.dt = dt_;
    p.mass_regularizer = config_.mass_regularizer;
    p.velocity_regularizer = config_.velocity_regularizer;
    return p;
  }

  // The host kernels (host_lagrangian_fit.hpp) serve one plain-MLP member with the action
  // inside L only and closed-form derivatives; the fused fit and step a one-stage integrator.
  bool serves_on_host() const {
    const auto& shape = lagrangian_.shape();
    return shape.architecture == LagrangianArchitecture::mlp && shape.ensemble == 1 && shape.dropout == 0 &&
           config_.action_input == ActionInput::lagrangian && !config_.generalized &&
           config_.derivatives == DerivativePath::closed_form && HostLagrangianProblem::supported(shape.activation);
  }
  bool fits_on_host() const override {
    return serves_on_host() && HostLagrangianProblem::supported(lagrangian_.shape().activation, integrator_);
  }

  // What the parameters do not change: the network input's jet (features, the action and in
  // full mode the actor's derivatives) in the N + 1 directions, on the host (no graph).
  struct HostInputs {
    at::Tensor x, values, tangents, curvatures, jacobian_q;
  };
  // `actor_rows`: the batch's rows of host_fit_rows()' table, or undefined (the actor's jet is
  // evaluated here).
  HostInputs host_inputs(const at::Tensor& x_in, const at::Tensor& u, const Actor* actor, const at::Tensor& actor_rows = {}) const {
    torch::NoGradGuard no_grad;
    const at::Tensor x = x_in.contiguous();
    const std::int64_t B = x.size(0), K = n_ + 1, F = encoding_.size() + u_dim_;
    at::Tensor action = u, action_jacobian, action_hessian;
    if (full_mode()) {
      const Jet a = actor_rows.defined() ? unpack_actor_jet(actor_rows, u_dim_, n_) : actor_jet(*actor, x);
      if (config_.world_action == WorldAction::actor) action = a.value.to(x.scalar_type());
      action_jacobian = a.jacobian.to(x.scalar_type()).contiguous();
      if (a.hessian.defined()) action_hessian = a.hessian.to(x.scalar_type()).contiguous();
    }
    action = (action / u_scale_).contiguous();
    const at::Tensor inverse_scale = (1.0 / u_scale_).contiguous();
    HostInputs in{x, at::empty({B, F}, x.options()), at::empty({B, K, F}, x.options()), at::empty({B, F, K, K}, x.options()),
                  at::empty({B, F, n_}, x.options())};
    const at::Tensor mean = features_.mean.defined() ? features_.mean.contiguous() : at::Tensor();
    const at::Tensor inv_std = features_.inv_std.defined() ? features_.inv_std.contiguous() : at::Tensor();
    auto run = [&](auto zero) {
      using T = decltype(zero);
      HostActionJet<T> a{u_dim_, action.data_ptr<T>(), action_jacobian.defined() ? action_jacobian.data_ptr<T>() : nullptr,
                         action_hessian.defined() ? action_hessian.data_ptr<T>() : nullptr, inverse_scale.data_ptr<T>()};
      host_lagrangian_inputs<T>(encoding_, mean.defined() ? mean.data_ptr<T>() : nullptr,
                                inv_std.defined() ? inv_std.data_ptr<T>() : nullptr, x.data_ptr<T>(), B, a, in.values.data_ptr<T>(),
                                in.tangents.data_ptr<T>(), in.curvatures.data_ptr<T>(), in.jacobian_q.data_ptr<T>());
    };
    x.scalar_type() == at::kDouble ? run(0.0) : run(0.0f);
    return in;
  }

  // The actor does not change during a fit: its jet at every stored state, once per update.
  at::Tensor host_fit_rows(const Transitions& all, const Actor* actor) const override {
    if (!full_mode() || !actor || all.size() == 0) return {};
    return actor_jet_table(*actor, all.x);
  }

  template <class T>
  std::vector<HostLagrangianLayer<T>> host_layers(T* gradient) const {
    const Mlp& net = lagrangian_.mlps().front();
    std::vector<HostLagrangianLayer<T>> hidden;
    for (std::size_t l = 0; l + 1 < net.layers.size(); ++l) {
      const Dense& d = net.layers[l];
      hidden.push_back({d.W.data_ptr<T>(), d.b.data_ptr<T>(), d.W.size(0), d.W.size(1),
                        gradient ? gradient + flat_offset(d.W) : nullptr, gradient ? gradient + flat_offset(d.b) : nullptr});
    }
    return hidden;
  }

  // A prediction without a graph (planning, the planning gate's measurement) on the host kernels:
  // no ATen operator per layer or per jet. nullopt where a row's q̈ is not finite: the reference
  // path then gives NaN in that row only.
  std::optional<at::Tensor> host_forward(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const {
    const HostInputs in = host_inputs(x, u, actor);
    HostLagrangianProblem problem = host_problem();
    problem.rows = x.size(0);
    problem.features = in.values.size(1);
    const at::Tensor head = lagrangian_.mlps().front().layers.back().W.sum(0).contiguous();
    at::Tensor x_next = at::empty_like(in.x);
    auto run = [&](auto zero) {
      using T = decltype(zero);
      const HostLagrangianInputs<T> hin{in.values.data_ptr<T>(), in.tangents.data_ptr<T>(), in.curvatures.data_ptr<T>(),
                                        in.jacobian_q.data_ptr<T>(), in.x.data_ptr<T>(), nullptr, nullptr, nullptr};
      return host_lagrangian_step<T>(problem, hin, host_layers<T>(nullptr), head.data_ptr<T>(), x_next.data_ptr<T>());
    };
    if (!(x.scalar_type() == at::kDouble ? run(0.0) : run(0.0f))) return std::nullopt;
    return x_next;
  }

  std::optional<HostStep> host_dynamics_step(const Transitions& batch, const Actor* actor, at::Tensor& gradient,
                                             const at::Tensor& rows) const override {
    if (full_mode() && !actor)
      throw std::invalid_argument(spec_.id + ": LNNc in full mode needs the acting policy (the actor is inside its Lagrangian), and none was handed to it");
    torch::NoGradGuard no_grad;
    const HostInputs in = host_inputs(batch.x, batch.u, actor, rows);
    const at::Tensor x_next = batch.x_next.contiguous(), scale = delta_scale_.contiguous();
    const at::Tensor angles = angle_mask_.cpu().contiguous();
    const Dense& out = lagrangian_.mlps().front().layers.back();
    const at::Tensor head = out.W.sum(0).contiguous(), grad_head = at::zeros_like(head);

    HostLagrangianProblem problem = host_problem();
    problem.rows = in.x.size(0);
    problem.features = in.values.size(1);
    problem.mass_penalty = config_.mass_penalty;
    problem.huber_delta = training_.huber_delta;
    auto run = [&](auto zero) -> HostLagrangianResult {
      using T = decltype(zero);
      const HostLagrangianInputs<T> hin{in.values.data_ptr<T>(), in.tangents.data_ptr<T>(), in.curvatures.data_ptr<T>(),
                                        in.jacobian_q.data_ptr<T>(), in.x.data_ptr<T>(), x_next.data_ptr<T>(),
                                        scale.data_ptr<T>(), angles.data_ptr<bool>()};
      return host_lagrangian_fit<T>(problem, hin, host_layers<T>(gradient.data_ptr<T>()), head.data_ptr<T>(), grad_head.data_ptr<T>());
    };
    const HostLagrangianResult r = gradient.scalar_type() == at::kDouble ? run(0.0) : run(0.0f);
    if (!r.finite) return std::nullopt;
    // L sums the heads: each head's weights get the summed weights' gradient (its bias none).
    const std::int64_t heads = out.W.size(0), width = out.W.size(1);
    gradient.narrow(0, flat_offset(out.W), heads * width).view({heads, width}).add_(grad_head.unsqueeze(0));
    HostStep step{r.loss, {{"mass_not_pd_fraction", static_cast<double>(r.indefinite) / static_cast<double>(problem.rows)}}};
    if (config_.mass_penalty > 0) step.metrics["mass_penalty"] = r.penalty;
    return step;
  }

  void fit_normalization(const Transitions& all) override {
    LearnedWorld::fit_normalization(all);
    orient_kinetic_energy(all);
  }

  // L and −L (with −F) describe the same motion, but M + εI is well conditioned only where M is
  // positive definite. A random Lagrangian may start with M negative on most states (measured:
  // one seed in three on Pendulum); fitted from there, M changed sign across the state space,
  // its singular states gave q̈ outliers and the model ended worse than constant velocity. So
  // the initial sign is chosen under which M is positive definite on most of the first data.
  void orient_kinetic_energy(const Transitions& all) {
    torch::NoGradGuard no_grad;
    const std::int64_t rows = std::min<std::int64_t>(all.size(), 1024);
    const LagrangianTerms t = euler_lagrange_terms(all.x.narrow(0, 0, rows), all.u.narrow(0, 0, rows).reshape({rows, u_dim_}), nullptr, ForwardMode{});
    const at::Tensor M = 0.5 * (t.mass + t.mass.transpose(1, 2));
    const double positive = (std::get<1>(at::linalg_cholesky_ex(M)) == 0).to(at::kDouble).mean().item<double>();
    if (positive >= 0.5) return;
    lagrangian_.negate();
    if (input_matrix_.defined()) input_matrix_.neg_();
    if (config_.generalized) negate(force_net_.layers.back());
  }

  static void negate(const Dense& d) {
    d.W.neg_();
    d.b.neg_();
  }

  void record_mass_statistics(const at::Tensor& M, TrainingDiagnostics& d) const {
    torch::NoGradGuard no_grad;
    const auto Md = M.detach() + config_.mass_regularizer.value * at::eye(n_, M.options());
    const auto info = std::get<1>(at::linalg_cholesky_ex(Md));
    d.sums["mass_not_pd"] += (info != 0).sum().item<double>();
    d.sums["mass_samples"] += static_cast<double>(M.size(0));
  }

  at::Tensor extra_loss(const Transitions&, const TrainingDiagnostics& d, Metrics& metrics) const override {
    const auto samples = d.sums.find("mass_samples");
    if (samples != d.sums.end() && samples->second > 0) metrics["mass_not_pd_fraction"] = d.sums.at("mass_not_pd") / samples->second;
    const at::Tensor& penalty = d.penalty;
    if (!penalty.defined()) return {};
    metrics["mass_penalty"] = penalty.item<double>();
    return config_.mass_penalty.value * penalty;
  }

  Config config_;
  Integrator integrator_;
  LagrangianNetwork lagrangian_;
  at::Tensor input_matrix_;  // B in F = B·u
  Mlp force_net_;
};

ATHLETES_REGISTER(WorldModel, LNNc, "LNNc");

}  // namespace athletes
