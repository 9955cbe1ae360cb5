// LNNc on the host kernels (lnnc.hpp): the fused fit step and step for one-stage integrators,
// RK4's stages as autograd functions, and the network input's jets they take — each tested
// against the reference path of lnnc.cpp (tests/worlds/host_lagrangian_*_test.cpp).
#include <ATen/ATen.h>
#include <torch/torch.h>

#include "athletes/transition_buffer.hpp"
#include "worlds/lnn/actor_jet_table.hpp"
#include "worlds/lnn/host_lagrangian_inputs.hpp"
#include "worlds/lnn/lnnc.hpp"

namespace athletes {

bool LNNc::forwards_on_host(const at::Tensor& x) const {
  return training_.host_kernels && fits_on_host() && x.is_cpu() && x.scalar_type() == options_.dtype().toScalarType() &&
         (x.scalar_type() == at::kFloat || x.scalar_type() == at::kDouble);
}

bool LNNc::predicts_on_host(const at::Tensor& x) const {
  return training_.host_predictions && fits_on_host() && x.is_cpu() && (x.scalar_type() == at::kFloat || x.scalar_type() == at::kDouble);
}

at::Tensor LNNc::host_predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const {
  const HostLagrangianInputJet in = host_input_jet(x, u, actor);
  const HostParameters net = host_parameters(/*trained=*/false);
  return host_lagrangian_step(host_problem(), in.z, in.tangents, in.curvatures, in.jacobian_q, x, net.weights, net.biases, net.head);
}

HostLagrangianInputJet LNNc::host_input_jet(const at::Tensor& x, const at::Tensor& u, const Actor* actor, bool constant_actor) const {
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

LNNc::HostParameters LNNc::host_parameters(bool trained) const {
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

bool LNNc::stages_on_host(const at::Tensor& x, const ForwardMode& mode) const {
  return (mode.training ? training_.host_kernels : training_.host_predictions) && serves_on_host() && !fits_on_host() && x.is_cpu() &&
         x.scalar_type() == options_.dtype().toScalarType() && (x.scalar_type() == at::kFloat || x.scalar_type() == at::kDouble);
}

at::Tensor LNNc::host_accelerations(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
  const HostLagrangianInputJet in = host_input_jet(x, u, actor, mode.training && !x.requires_grad());
  const HostParameters net = host_parameters(mode.training);
  const bool penalty = mode.diagnostics && config_.mass_penalty > 0;
  const HostLagrangianStageResult stage = host_lagrangian_stage(host_problem(), in.z, in.tangents, in.curvatures, in.jacobian_q, net.weights,
                                                                net.biases, net.head, penalty, forces(x, u));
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

HostLagrangianProblem LNNc::host_problem() const {
  HostLagrangianProblem p;
  p.coordinates = n_;
  p.activation = lagrangian_.shape().activation;
  p.integrator = integrator_;
  p.dt = dt_;
  p.mass_regularizer = config_.mass_regularizer;
  p.velocity_regularizer = config_.velocity_regularizer;
  return p;
}

bool LNNc::serves_on_host() const {
  const auto& shape = lagrangian_.shape();
  return shape.architecture == LagrangianArchitecture::mlp && shape.ensemble == 1 && shape.dropout == 0 &&
         config_.action_input != ActionInput::force && config_.derivatives == DerivativePath::closed_form && HostLagrangianProblem::supported(shape.activation);
}

bool LNNc::fits_on_host() const {
  return serves_on_host() && !has_forces() && HostLagrangianProblem::supported(lagrangian_.shape().activation, integrator_);
}

LNNc::HostInputs LNNc::host_inputs(const at::Tensor& x_in, const at::Tensor& u, const Actor* actor, const at::Tensor& actor_rows) const {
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

at::Tensor LNNc::host_fit_rows(const Transitions& all, const Actor* actor) const {
  if (!full_mode() || !actor || all.size() == 0) return {};
  return actor_jet_table(*actor, all.x);
}

template <class T>
std::vector<HostLagrangianLayer<T>> LNNc::host_layers(T* gradient) const {
  const Mlp& net = lagrangian_.mlps().front();
  std::vector<HostLagrangianLayer<T>> hidden;
  for (std::size_t l = 0; l + 1 < net.layers.size(); ++l) {
    const Dense& d = net.layers[l];
    hidden.push_back({d.W.data_ptr<T>(), d.b.data_ptr<T>(), d.W.size(0), d.W.size(1),
                      gradient ? gradient + flat_offset(d.W) : nullptr, gradient ? gradient + flat_offset(d.b) : nullptr});
  }
  return hidden;
}

std::optional<at::Tensor> LNNc::host_forward(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const {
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

std::optional<LNNc::HostStep> LNNc::host_dynamics_step(const Transitions& batch, const Actor* actor, at::Tensor& gradient,
                                           const at::Tensor& rows) const {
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

}  // namespace athletes
