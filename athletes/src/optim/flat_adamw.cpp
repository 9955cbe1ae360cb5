#include "athletes/optim/flat_adamw.hpp"

#include <torch/torch.h>

#include <cmath>

#include "athletes/numerics/vector_kernels.hpp"

namespace athletes {

FlatAdamW::FlatAdamW(std::vector<torch::Tensor> params, double lr, double weight_decay, double beta1, double beta2,
                     double eps)
    : params_(std::move(params)), lr_(lr), weight_decay_(weight_decay), beta1_(beta1), beta2_(beta2), eps_(eps) {
  std::int64_t total = 0;
  for (const auto& p : params_) total += p.numel();
  const auto options = params_.empty() ? torch::TensorOptions() : params_.front().options();
  flat_ = torch::empty({total}, options.requires_grad(false));
  std::int64_t offset = 0;
  torch::NoGradGuard no_grad;
  for (auto& p : params_) {
    auto view = flat_.narrow(0, offset, p.numel());
    view.copy_(p.detach().reshape({-1}));
    p.set_data(view.view(p.sizes()));  // the parameter now lives inside the flat buffer
    offset += p.numel();
  }
  moments_ = fresh_moments();
}

FlatAdamW::Moments FlatAdamW::fresh_moments() const { return {torch::zeros_like(flat_), torch::zeros_like(flat_), 0}; }

void FlatAdamW::zero_grad() {
  for (auto& p : params_) p.mutable_grad().reset();
}

torch::Tensor FlatAdamW::flat_gradient() const {
  std::vector<torch::Tensor> grads;
  grads.reserve(params_.size());
  for (const auto& p : params_)
    grads.push_back(p.grad().defined() ? p.grad().reshape({-1}) : torch::zeros({p.numel()}, p.options()));
  return torch::cat(grads);
}

void FlatAdamW::apply(const torch::Tensor& g, Moments& m, double lr) {
  ++m.steps;
  flat_.mul_(1 - lr * weight_decay_);
  m.exp_avg.mul_(beta1_).add_(g, 1 - beta1_);
  m.exp_avg_sq.mul_(beta2_).addcmul_(g, g, 1 - beta2_);
  const double bias1 = 1 - std::pow(beta1_, static_cast<double>(m.steps));
  const double bias2 = 1 - std::pow(beta2_, static_cast<double>(m.steps));
  auto denom = (m.exp_avg_sq.sqrt() / std::sqrt(bias2)).add_(eps_);
  flat_.addcdiv_(m.exp_avg, denom, -lr / bias1);
}

double FlatAdamW::step(double max_norm) {
  torch::NoGradGuard no_grad;
  auto g = flat_gradient();
  double norm = 0;
  if (max_norm > 0) {
    norm = g.norm().item<double>();
    if (norm > max_norm) g.mul_(max_norm / (norm + 1e-6));
  }
  apply(g, moments_, lr_);
  return norm;
}

bool FlatAdamW::step_if_finite(double max_norm, double* norm_out) { return step_if_finite(max_norm, moments_, lr_, norm_out); }

bool FlatAdamW::step_if_finite(double max_norm, Moments& moments, double lr, double* norm_out) {
  torch::NoGradGuard no_grad;
  auto g = flat_gradient();
  const double norm = g.norm().item<double>();
  if (norm_out) *norm_out = norm;
  if (!std::isfinite(norm)) return false;
  if (max_norm > 0 && norm > max_norm) g.mul_(max_norm / (norm + 1e-6));
  apply(g, moments, lr);
  return true;
}

bool FlatAdamW::on_host() const { return flat_.device().is_cpu() && flat_.scalar_type() == at::kFloat; }

float* FlatAdamW::data() { return flat_.data_ptr<float>(); }

std::int64_t FlatAdamW::size() const { return flat_.numel(); }

double FlatAdamW::step_host(float* g, double max_norm) {
  if (!on_host()) throw std::logic_error("FlatAdamW::step_host: the parameters are not float32 host memory");
  const std::int64_t n = flat_.numel();
  double norm = 0;
  if (max_norm > 0) {
    norm = std::sqrt(vec::sum_squares(g, n));
    if (norm > max_norm) vec::scale(g, n, static_cast<float>(max_norm / (norm + 1e-6)));
  }
  ++moments_.steps;
  const double bias1 = 1 - std::pow(beta1_, static_cast<double>(moments_.steps));
  const double bias2 = 1 - std::pow(beta2_, static_cast<double>(moments_.steps));
  vec::AdamWStep c;
  c.decay = static_cast<float>(1 - lr_ * weight_decay_);
  c.beta1 = static_cast<float>(beta1_);
  c.one_minus_beta1 = static_cast<float>(1 - beta1_);
  c.beta2 = static_cast<float>(beta2_);
  c.one_minus_beta2 = static_cast<float>(1 - beta2_);
  c.sqrt_bias2 = static_cast<float>(std::sqrt(bias2));
  c.eps = static_cast<float>(eps_);
  c.step = static_cast<float>(-lr_ / bias1);
  vec::adamw(flat_.data_ptr<float>(), moments_.exp_avg.data_ptr<float>(), moments_.exp_avg_sq.data_ptr<float>(), g, n, c);
  return norm;
}

void FlatAdamW::save(TensorMap& out, const std::string& prefix) const {
  out[prefix + "exp_avg"] = moments_.exp_avg.cpu().clone();
  out[prefix + "exp_avg_sq"] = moments_.exp_avg_sq.cpu().clone();
  out[prefix + "step"] = torch::scalar_tensor(moments_.steps, torch::kLong);
  out[prefix + "lr"] = torch::scalar_tensor(lr_, torch::kDouble);
}

void FlatAdamW::load(const TensorMap& in, const std::string& prefix) {
  moments_.exp_avg.copy_(require(in, prefix + "exp_avg"));
  moments_.exp_avg_sq.copy_(require(in, prefix + "exp_avg_sq"));
  moments_.steps = require(in, prefix + "step").item<std::int64_t>();
  lr_ = require(in, prefix + "lr").item<double>();
}

}  // namespace athletes
