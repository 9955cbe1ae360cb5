// LNNc's reference path: the Lagrangian's terms by jets (or autograd), q̈ from the
// Euler–Lagrange equation with M solved, the integrator's stages through ATen, and the fit's
// set-up and diagnostics (lnnc.hpp).
#include "worlds/lnn/lnnc.hpp"

#include <ATen/ATen.h>
#include <torch/torch.h>

#include <cmath>
#include <optional>

#include "athletes/numerics/derivatives.hpp"
#include "athletes/registry.hpp"
#include "athletes/transition_buffer.hpp"
#include "worlds/common/integrate.hpp"
#include "worlds/lnn/euler_lagrange.hpp"

namespace athletes {

LNNc::LNNc(const Config& c, BuildContext& ctx)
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

Integrator LNNc::default_integrator(Integrator simulator) {
  return simulator == Integrator::euler ? Integrator::semi_implicit_euler : simulator;
}

template <class V>
V LNNc::lagrangian_input(const V& x, const V* action) const {
  V in = features_(encoding_.features(x));
  if (action) in = ops::cat({in, ops::affine(*action, 1.0 / u_scale_, at::Tensor())});
  return in;
}

template <class V>
V LNNc::lagrangian(const V& x, const V* action, const ForwardMode& mode) const {
  return lagrangian_(lagrangian_input(x, action), x, mode);
}

at::Tensor LNNc::forces(const at::Tensor& x, const at::Tensor& u) const {
  at::Tensor F;
  if (input_matrix_.defined()) F = at::mm(u / u_scale_, input_matrix_.t());
  if (config_.generalized) {
    auto f = force_net_(at::cat({features_(encoding_.features(x)), u / u_scale_}, 1));
    F = F.defined() ? F + f : f;
  }
  return F;
}

LagrangianTerms LNNc::euler_lagrange_terms(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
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

at::Tensor LNNc::accelerations(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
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

at::Tensor LNNc::predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
  if (full_mode() && !actor)
    throw std::invalid_argument(spec_.id + ": LNNc in full mode needs the acting policy (the actor is inside its Lagrangian), and none was handed to it");
  if (!mode.training && !at::GradMode::is_enabled() && forwards_on_host(x))
    if (std::optional<at::Tensor> x_next = host_forward(x, u, actor)) return *x_next;
  if (!mode.training && predicts_on_host(x)) return host_predict(x, u, actor);
  return integrate(x, dt_, integrator_, [&](const at::Tensor& s) { return accelerations(s, u, actor, mode); });
}

at::Tensor LNNc::physical_margin(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const {
  if (full_mode() && !actor)
    throw std::invalid_argument(spec_.id + ": LNNc in full mode needs the acting policy (the actor is inside its Lagrangian), and none was handed to it");
  // The reference path's M, derivatives and all: the actor's jet and the autograd path
  // differentiate with autograd even where the caller runs without gradients.
  at::AutoGradMode with_gradients(true);
  const at::Tensor xs = x.to(options_), us = u.to(options_).reshape({x.size(0), u_dim_});
  const LagrangianTerms terms = euler_lagrange_terms(xs, us, full_mode() ? actor : nullptr, ForwardMode{});
  const at::Tensor M = (0.5 * (terms.mass + terms.mass.transpose(1, 2))).detach().to(at::kDouble) +
                       config_.mass_regularizer.value * at::eye(n_, xs.options().dtype(at::kDouble));
  // A non-finite M (a state the model has blown up at) has no kinetic energy either.
  at::Tensor margin = at::full({x.size(0)}, -INFINITY, M.options());
  const at::Tensor finite = M.isfinite().flatten(1).all(1).nonzero().squeeze(1);
  if (finite.numel() > 0) {
    const at::Tensor eigenvalues = at::linalg_eigvalsh(M.index_select(0, finite));  // ascending
    margin.index_put_({finite}, eigenvalues.select(1, 0) / eigenvalues.abs().amax(1).clamp_min(1e-300));
  }
  return margin;
}

void LNNc::fit_normalization(const Transitions& all) {
  LearnedWorld::fit_normalization(all);
  orient_kinetic_energy(all);
}

void LNNc::orient_kinetic_energy(const Transitions& all) {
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

void LNNc::negate(const Dense& d) {
  d.W.neg_();
  d.b.neg_();
}

void LNNc::record_mass_statistics(const at::Tensor& M, TrainingDiagnostics& d) const {
  torch::NoGradGuard no_grad;
  const auto Md = M.detach() + config_.mass_regularizer.value * at::eye(n_, M.options());
  const auto info = std::get<1>(at::linalg_cholesky_ex(Md));
  d.sums["mass_not_pd"] += (info != 0).sum().item<double>();
  d.sums["mass_samples"] += static_cast<double>(M.size(0));
}

at::Tensor LNNc::extra_loss(const Transitions&, const TrainingDiagnostics& d, Metrics& metrics) const {
  const auto samples = d.sums.find("mass_samples");
  if (samples != d.sums.end() && samples->second > 0) metrics["mass_not_pd_fraction"] = d.sums.at("mass_not_pd") / samples->second;
  const at::Tensor& penalty = d.penalty;
  if (!penalty.defined()) return {};
  metrics["mass_penalty"] = penalty.item<double>();
  return config_.mass_penalty.value * penalty;
}

ATHLETES_REGISTER(WorldModel, LNNc, "LNNc");

}  // namespace athletes
