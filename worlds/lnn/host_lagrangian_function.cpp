#include "worlds/lnn/host_lagrangian_function.hpp"

#include <torch/torch.h>

#include "worlds/lnn/host_lagrangian_inputs_backward.hpp"

#include <limits>

namespace athletes {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

template <class T>
std::vector<HostLagrangianLayer<T>> layers_of(const variable_list& weights, const variable_list& biases) {
  std::vector<HostLagrangianLayer<T>> layers;
  for (std::size_t l = 0; l < weights.size(); ++l)
    layers.push_back({weights[l].data_ptr<T>(), biases[l].data_ptr<T>(), weights[l].size(0), weights[l].size(1), nullptr, nullptr});
  return layers;
}

template <class T>
HostLagrangianInputs<T> inputs_of(const at::Tensor& z, const at::Tensor& tangents, const at::Tensor& curvatures,
                                  const at::Tensor& jacobian_q, const at::Tensor& x) {
  return {z.data_ptr<T>(), tangents.data_ptr<T>(), curvatures.defined() ? curvatures.data_ptr<T>() : nullptr,
          jacobian_q.data_ptr<T>(), x.data_ptr<T>(), nullptr, nullptr, nullptr};
}

HostLagrangianProblem problem_of(AutogradContext* ctx, std::int64_t rows, std::int64_t features) {
  HostLagrangianProblem p;
  p.rows = rows;
  p.features = features;
  p.coordinates = ctx->saved_data["coordinates"].toInt();
  p.activation = static_cast<Activation>(ctx->saved_data["activation"].toInt());
  p.integrator = static_cast<Integrator>(ctx->saved_data["integrator"].toInt());
  p.dt = ctx->saved_data["dt"].to<double>();
  p.mass_regularizer = ctx->saved_data["mass_regularizer"].to<double>();
  p.velocity_regularizer = ctx->saved_data["velocity_regularizer"].to<double>();
  return p;
}

// The forward's tape, kept in the autograd context for the fit's backward (an IValue capsule).
struct KeptRecord final : torch::CustomClassHolder {
  std::unique_ptr<HostLagrangianStepRecord> record;
};

void save_problem(AutogradContext* ctx, const HostLagrangianProblem& problem) {
  ctx->saved_data["coordinates"] = problem.coordinates;
  ctx->saved_data["activation"] = static_cast<std::int64_t>(problem.activation);
  ctx->saved_data["integrator"] = static_cast<std::int64_t>(problem.integrator);
  ctx->saved_data["dt"] = problem.dt;
  ctx->saved_data["mass_regularizer"] = problem.mass_regularizer;
  ctx->saved_data["velocity_regularizer"] = problem.velocity_regularizer;
}

struct HostLagrangianStep : torch::autograd::Function<HostLagrangianStep> {
  static at::Tensor forward(AutogradContext* ctx, const HostLagrangianProblem& problem, at::Tensor z, at::Tensor tangents,
                            at::Tensor curvatures, at::Tensor jacobian_q, at::Tensor x, variable_list weights,
                            variable_list biases, at::Tensor head) {
    save_problem(ctx, problem);
    ctx->saved_data["layers"] = static_cast<std::int64_t>(weights.size());
    ctx->saved_data["has_curvatures"] = curvatures.defined();
    variable_list saved{z, tangents, curvatures.defined() ? curvatures : at::empty({0}, z.options()), jacobian_q, x, head};
    saved.insert(saved.end(), weights.begin(), weights.end());
    saved.insert(saved.end(), biases.begin(), biases.end());
    ctx->save_for_backward(saved);
    const HostLagrangianProblem p = problem_of(ctx, z.size(0), z.size(1));
    at::Tensor x_next = at::empty_like(x);
    bool finite = false;
    if (z.scalar_type() == at::kDouble)
      finite = host_lagrangian_step<double>(p, inputs_of<double>(z, tangents, curvatures, jacobian_q, x), layers_of<double>(weights, biases),
                                            head.data_ptr<double>(), x_next.data_ptr<double>());
    else
      finite = host_lagrangian_step<float>(p, inputs_of<float>(z, tangents, curvatures, jacobian_q, x), layers_of<float>(weights, biases),
                                           head.data_ptr<float>(), x_next.data_ptr<float>());
    if (!finite) x_next.fill_(std::numeric_limits<double>::quiet_NaN());  // the caller detects and drops it
    return x_next;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const variable_list saved = ctx->get_saved_variables();
    const auto layers = static_cast<std::size_t>(ctx->saved_data["layers"].toInt());
    const bool has_curvatures = ctx->saved_data["has_curvatures"].toBool();
    const at::Tensor &z = saved[0], &tangents = saved[1], &jacobian_q = saved[3], &x = saved[4], &head = saved[5];
    const at::Tensor curvatures = has_curvatures ? saved[2] : at::Tensor();
    const variable_list weights(saved.begin() + 6, saved.begin() + 6 + static_cast<std::ptrdiff_t>(layers));
    const variable_list biases(saved.begin() + 6 + static_cast<std::ptrdiff_t>(layers), saved.end());
    const at::Tensor g = grad_outputs[0].contiguous();
    const HostLagrangianProblem p = problem_of(ctx, z.size(0), z.size(1));
    at::Tensor z_bar = at::empty_like(z), tangents_bar = at::empty_like(tangents), jacobian_q_bar = at::empty_like(jacobian_q);
    at::Tensor curvatures_bar = has_curvatures ? at::empty_like(curvatures) : at::Tensor(), x_bar = at::empty_like(x);
    auto run = [&](auto zero) {
      using T = decltype(zero);
      const HostLagrangianInputAdjoints<T> out{z_bar.data_ptr<T>(), tangents_bar.data_ptr<T>(),
                                               has_curvatures ? curvatures_bar.data_ptr<T>() : nullptr, jacobian_q_bar.data_ptr<T>(),
                                               x_bar.data_ptr<T>()};
      return host_lagrangian_step_backward<T>(p, inputs_of<T>(z, tangents, curvatures, jacobian_q, x), layers_of<T>(weights, biases),
                                              head.data_ptr<T>(), g.data_ptr<T>(), out);
    };
    const bool finite = z.scalar_type() == at::kDouble ? run(0.0) : run(0.0f);
    if (!finite)  // a non-finite gradient the optimizer refuses (step_if_finite)
      for (at::Tensor* t : {&z_bar, &tangents_bar, &curvatures_bar, &jacobian_q_bar, &x_bar})
        if (t->defined()) t->fill_(std::numeric_limits<double>::quiet_NaN());
    // One per forward argument: none for the problem, none for the parameters (constants here).
    variable_list grads{at::Tensor(), z_bar, tangents_bar, curvatures_bar, jacobian_q_bar, x_bar};
    grads.resize(grads.size() + 2 * layers + 1);
    return grads;
  }
};

// An optional argument: an empty tensor stands for none (autograd functions take defined tensors).
at::Tensor or_undefined(const at::Tensor& t) { return t.numel() > 0 ? t : at::Tensor(); }

template <class T>
T* data_or_null(const at::Tensor& t) {
  return t.defined() ? t.data_ptr<T>() : nullptr;
}

struct HostLagrangianInputFunction : torch::autograd::Function<HostLagrangianInputFunction> {
  static variable_list forward(AutogradContext* ctx, const StateEncoding& encoding, at::Tensor x, at::Tensor value,
                               at::Tensor jacobian, at::Tensor hessian, at::Tensor mean, at::Tensor inv_std,
                               at::Tensor inverse_scale) {
    ctx->save_for_backward({x, value, jacobian, hessian, mean, inv_std, inverse_scale});
    jacobian = or_undefined(jacobian), hessian = or_undefined(hessian), mean = or_undefined(mean), inv_std = or_undefined(inv_std);
    ctx->saved_data["n"] = encoding.n;
    ctx->saved_data["angles"] = encoding.angles;
    ctx->saved_data["others"] = encoding.others;
    ctx->saved_data["raw_angles"] = encoding.raw_angles;
    ctx->saved_data["degree"] = encoding.degree;
    const std::int64_t B = x.size(0), N = encoding.n, K = N + 1, F = encoding.size() + value.size(1);
    at::Tensor z = at::empty({B, F}, x.options()), tangents = at::empty({B, K, F}, x.options());
    at::Tensor curvatures = at::empty({B, F, K, K}, x.options()), jacobian_q = at::empty({B, F, N}, x.options());
    auto run = [&](auto zero) {
      using T = decltype(zero);
      const HostActionJet<T> a{value.size(1), value.data_ptr<T>(), data_or_null<T>(jacobian), data_or_null<T>(hessian),
                               inverse_scale.data_ptr<T>()};
      host_lagrangian_inputs<T>(encoding, data_or_null<T>(mean), data_or_null<T>(inv_std), x.data_ptr<T>(), B, a, z.data_ptr<T>(),
                                tangents.data_ptr<T>(), curvatures.data_ptr<T>(), jacobian_q.data_ptr<T>());
    };
    x.scalar_type() == at::kDouble ? run(0.0) : run(0.0f);
    return {z, tangents, curvatures, jacobian_q};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    StateEncoding encoding;
    encoding.n = ctx->saved_data["n"].toInt();
    encoding.angles = ctx->saved_data["angles"].toIntVector();
    encoding.others = ctx->saved_data["others"].toIntVector();
    encoding.raw_angles = ctx->saved_data["raw_angles"].toBool();
    encoding.degree = ctx->saved_data["degree"].toInt();
    const variable_list saved = ctx->get_saved_variables();
    const at::Tensor &x = saved[0], &value = saved[1], &inverse_scale = saved[6];
    const at::Tensor jacobian = or_undefined(saved[2]), hessian = or_undefined(saved[3]);
    const at::Tensor mean = or_undefined(saved[4]), inv_std = or_undefined(saved[5]);
    std::vector<at::Tensor> g;
    for (const auto& o : grad_outputs) g.push_back(o.contiguous());
    at::Tensor x_bar = at::empty_like(x), value_bar = at::empty_like(value);
    at::Tensor jacobian_bar = jacobian.defined() ? at::empty_like(jacobian) : at::Tensor();
    at::Tensor hessian_bar = hessian.defined() ? at::empty_like(hessian) : at::Tensor();
    auto run = [&](auto zero) {
      using T = decltype(zero);
      const HostActionJet<T> a{value.size(1), value.data_ptr<T>(), data_or_null<T>(jacobian), data_or_null<T>(hessian),
                               inverse_scale.data_ptr<T>()};
      const HostLagrangianInputsAdjoints<T> bar{g[0].data_ptr<T>(), g[1].data_ptr<T>(), g[2].data_ptr<T>(), g[3].data_ptr<T>()};
      host_lagrangian_inputs_backward<T>(encoding, data_or_null<T>(mean), data_or_null<T>(inv_std), x.data_ptr<T>(), x.size(0), a, bar,
                                         x_bar.data_ptr<T>(), value_bar.data_ptr<T>(), data_or_null<T>(jacobian_bar),
                                         data_or_null<T>(hessian_bar));
    };
    x.scalar_type() == at::kDouble ? run(0.0) : run(0.0f);
    // One per forward argument: none for the encoding, the statistics and the scale (constants).
    return {at::Tensor(), x_bar, value_bar, jacobian_bar, hessian_bar, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

struct HostLagrangianStageFunction : torch::autograd::Function<HostLagrangianStageFunction> {
  // TensorLists: autograd counts each parameter as an input (the fit's gradient goes to them).
  static variable_list forward(AutogradContext* ctx, const HostLagrangianProblem& problem, at::Tensor z, at::Tensor tangents,
                               at::Tensor curvatures, at::Tensor jacobian_q, at::Tensor force, at::TensorList weight_list,
                               at::TensorList bias_list, at::Tensor head, bool penalty) {
    const variable_list weights = weight_list.vec(), biases = bias_list.vec();
    bool parameters = head.requires_grad();
    for (const auto* list : {&weights, &biases})
      for (const at::Tensor& t : *list) parameters = parameters || t.requires_grad();
    save_problem(ctx, problem);
    ctx->saved_data["layers"] = static_cast<std::int64_t>(weights.size());
    ctx->saved_data["parameters"] = parameters;
    variable_list saved{z, tangents, curvatures, jacobian_q, head, force};
    saved.insert(saved.end(), weights.begin(), weights.end());
    saved.insert(saved.end(), biases.begin(), biases.end());
    ctx->save_for_backward(saved);
    const HostLagrangianProblem p = problem_of(ctx, z.size(0), z.size(1));
    const std::int64_t B = z.size(0);
    at::Tensor qdd = at::empty({B, problem.coordinates}, z.options());
    // Kept only for a fit's backward (dreaming's stages evaluate the forward again: memory).
    auto kept = c10::make_intrusive<KeptRecord>();
    HostLagrangianStage stage;
    auto run = [&](auto zero) {
      using T = decltype(zero);
      HostLagrangianInputs<T> in = inputs_of<T>(z, tangents, or_undefined(curvatures), jacobian_q, /*x, unused=*/z);
      in.force = data_or_null<T>(or_undefined(force));
      stage = host_lagrangian_accelerations<T>(p, in, layers_of<T>(weights, biases), head.data_ptr<T>(), qdd.data_ptr<T>(), penalty,
                                               parameters ? &kept->record : nullptr);
    };
    z.scalar_type() == at::kDouble ? run(0.0) : run(0.0f);
    ctx->saved_data["record"] = c10::IValue::make_capsule(kept);
    at::Tensor counts = at::tensor({stage.indefinite, stage.failed}, at::kLong);
    ctx->mark_non_differentiable({counts});
    return {qdd, at::scalar_tensor(stage.penalty, z.options()), counts};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const variable_list saved = ctx->get_saved_variables();
    const auto layers = static_cast<std::ptrdiff_t>(ctx->saved_data["layers"].toInt());
    const bool parameters = ctx->saved_data["parameters"].toBool();
    const at::Tensor &z = saved[0], &tangents = saved[1], &jacobian_q = saved[3], &head = saved[4];
    const at::Tensor curvatures = or_undefined(saved[2]), force = or_undefined(saved[5]);
    const variable_list weights(saved.begin() + 6, saved.begin() + 6 + layers), biases(saved.begin() + 6 + layers, saved.end());
    const auto kept = c10::static_intrusive_pointer_cast<KeptRecord>(ctx->saved_data["record"].toCapsule());
    const HostLagrangianProblem p = problem_of(ctx, z.size(0), z.size(1));
    const at::Tensor qdd_bar = grad_outputs[0].defined() ? grad_outputs[0].contiguous() : at::zeros({z.size(0), p.coordinates}, z.options());
    const double penalty_bar = grad_outputs[1].defined() ? grad_outputs[1].item<double>() : 0.0;
    at::Tensor z_bar = at::empty_like(z), tangents_bar = at::empty_like(tangents), jacobian_q_bar = at::empty_like(jacobian_q);
    at::Tensor curvatures_bar = curvatures.defined() ? at::empty_like(curvatures) : at::Tensor();
    at::Tensor force_bar = force.defined() ? at::empty_like(force) : at::Tensor();
    variable_list grad_W, grad_b;
    at::Tensor grad_head;
    if (parameters) {
      for (const at::Tensor& w : weights) grad_W.push_back(at::zeros_like(w));
      for (const at::Tensor& b : biases) grad_b.push_back(at::zeros_like(b));
      grad_head = at::zeros_like(head);
    }
    auto run = [&](auto zero) {
      using T = decltype(zero);
      std::vector<HostLagrangianLayer<T>> hidden = layers_of<T>(weights, biases);
      for (std::size_t l = 0; parameters && l < hidden.size(); ++l) {
        hidden[l].grad_W = grad_W[l].data_ptr<T>();
        hidden[l].grad_b = grad_b[l].data_ptr<T>();
      }
      const HostLagrangianInputAdjoints<T> out{z_bar.data_ptr<T>(), tangents_bar.data_ptr<T>(), data_or_null<T>(curvatures_bar),
                                               jacobian_q_bar.data_ptr<T>(), nullptr, data_or_null<T>(force_bar)};
      HostLagrangianInputs<T> in = inputs_of<T>(z, tangents, curvatures, jacobian_q, /*x, unused=*/z);
      in.force = data_or_null<T>(force);
      host_lagrangian_accelerations_backward<T>(p, in, hidden, head.data_ptr<T>(), qdd_bar.data_ptr<T>(), penalty_bar, out,
                                                parameters ? grad_head.data_ptr<T>() : nullptr, kept->record.get());
    };
    z.scalar_type() == at::kDouble ? run(0.0) : run(0.0f);
    // One per forward argument: none for the problem and the penalty flag.
    variable_list grads{at::Tensor(), z_bar, tangents_bar, curvatures_bar, jacobian_q_bar, force_bar};
    grads.insert(grads.end(), grad_W.begin(), grad_W.end());
    if (!parameters) grads.resize(grads.size() + weights.size());
    grads.insert(grads.end(), grad_b.begin(), grad_b.end());
    if (!parameters) grads.resize(grads.size() + biases.size());
    grads.push_back(grad_head);
    grads.push_back(at::Tensor());
    return grads;
  }
};

}  // namespace

at::Tensor host_lagrangian_step(const HostLagrangianProblem& problem, const at::Tensor& z, const at::Tensor& tangents,
                                const at::Tensor& curvatures, const at::Tensor& jacobian_q, const at::Tensor& x,
                                const std::vector<at::Tensor>& weights, const std::vector<at::Tensor>& biases,
                                const at::Tensor& head) {
  return HostLagrangianStep::apply(problem, z.contiguous(), tangents.contiguous(),
                                   curvatures.defined() ? curvatures.contiguous() : curvatures, jacobian_q.contiguous(),
                                   x.contiguous(), weights, biases, head.contiguous());
}

HostLagrangianInputJet host_lagrangian_input_jet(const StateEncoding& encoding, const at::Tensor& mean, const at::Tensor& inv_std,
                                                 const at::Tensor& x, const at::Tensor& value, const at::Tensor& jacobian,
                                                 const at::Tensor& hessian, const at::Tensor& inverse_scale) {
  // autograd functions take defined tensors only: an empty one stands for none.
  auto optional = [&](const at::Tensor& t) { return t.defined() ? t.contiguous() : at::empty({0}, x.options()); };
  const variable_list out = HostLagrangianInputFunction::apply(encoding, x.contiguous(), value.contiguous(), optional(jacobian),
                                                               optional(hessian), optional(mean), optional(inv_std),
                                                               inverse_scale.contiguous());
  return {out[0], out[1], out[2], out[3]};
}

HostLagrangianStageResult host_lagrangian_stage(const HostLagrangianProblem& problem, const at::Tensor& z, const at::Tensor& tangents,
                                                const at::Tensor& curvatures, const at::Tensor& jacobian_q,
                                                const std::vector<at::Tensor>& weights, const std::vector<at::Tensor>& biases,
                                                const at::Tensor& head, bool penalty, const at::Tensor& force) {
  const auto optional = [&](const at::Tensor& t) { return t.defined() ? t.contiguous() : at::empty({0}, z.options()); };
  if (force.defined() && (force.dim() != 2 || force.size(0) != z.size(0) || force.size(1) != problem.coordinates))
    throw std::invalid_argument("host_lagrangian_stage: the force must be [rows, coordinates]");
  const variable_list out = HostLagrangianStageFunction::apply(problem, z.contiguous(), tangents.contiguous(), optional(curvatures),
                                                               jacobian_q.contiguous(), optional(force).to(z.scalar_type()),
                                                               at::TensorList(weights), at::TensorList(biases), head.contiguous(), penalty);
  const at::Tensor counts = out[2];
  return {out[0], penalty ? out[1] : at::Tensor(), counts[0].item<std::int64_t>(), counts[1].item<std::int64_t>()};
}

}  // namespace athletes
