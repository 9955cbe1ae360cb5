#include "worlds/lnn/host_lagrangian_function.hpp"

#include <torch/torch.h>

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

struct HostLagrangianStep : torch::autograd::Function<HostLagrangianStep> {
  static at::Tensor forward(AutogradContext* ctx, const HostLagrangianProblem& problem, at::Tensor z, at::Tensor tangents,
                            at::Tensor curvatures, at::Tensor jacobian_q, at::Tensor x, variable_list weights,
                            variable_list biases, at::Tensor head) {
    ctx->saved_data["coordinates"] = problem.coordinates;
    ctx->saved_data["activation"] = static_cast<std::int64_t>(problem.activation);
    ctx->saved_data["integrator"] = static_cast<std::int64_t>(problem.integrator);
    ctx->saved_data["dt"] = problem.dt;
    ctx->saved_data["mass_regularizer"] = problem.mass_regularizer;
    ctx->saved_data["velocity_regularizer"] = problem.velocity_regularizer;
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

}  // namespace

at::Tensor host_lagrangian_step(const HostLagrangianProblem& problem, const at::Tensor& z, const at::Tensor& tangents,
                                const at::Tensor& curvatures, const at::Tensor& jacobian_q, const at::Tensor& x,
                                const std::vector<at::Tensor>& weights, const std::vector<at::Tensor>& biases,
                                const at::Tensor& head) {
  return HostLagrangianStep::apply(problem, z.contiguous(), tangents.contiguous(),
                                   curvatures.defined() ? curvatures.contiguous() : curvatures, jacobian_q.contiguous(),
                                   x.contiguous(), weights, biases, head.contiguous());
}

}  // namespace athletes
