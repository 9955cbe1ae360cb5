// LearnedWorld's reward and continue heads on the host kernels (HostMlp, PPO's; CPU float32 with
// training.host_kernels): their SGD step without autograd, and their predictions without a
// graph, features included (host_state_features.hpp).
#include <torch/torch.h>

#include <cmath>

#include "athletes/numerics/vector_kernels.hpp"
#include "athletes/transition_buffer.hpp"
#include "worlds/common/host_state_features.hpp"
#include "worlds/common/learned_world.hpp"

namespace athletes {

void LearnedWorld::host_heads_step(const Transitions& batch, double& reward_loss, double& continue_loss) {
  torch::NoGradGuard no_grad;
  const std::int64_t B = batch.size();
  const float* params = head_optimizer_->data();
  const std::int64_t reward_size = reward_host_->parameter_count();
  std::fill(head_gradient_.begin(), head_gradient_.end(), 0.0f);
  std::vector<float> output_bar(static_cast<std::size_t>(B));
  // mean (r − y)² of the reward head's output r
  if (training_.learn_reward) {
    const at::Tensor input = head_input(batch.x, batch.u, batch.x_next).contiguous();
    const at::Tensor target = batch.reward.to(at::kFloat).contiguous();
    const float* r = reward_host_->forward(params, input.data_ptr<float>(), B);
    const float* y = target.data_ptr<float>();
    double loss = 0;
    for (std::int64_t b = 0; b < B; ++b) {
      const float d = r[b] - y[b];
      loss += static_cast<double>(d) * d;
      output_bar[b] = 2.0f * d / static_cast<float>(B);
    }
    reward_loss += loss / static_cast<double>(B);
    reward_host_->backward(params, output_bar.data(), head_gradient_.data());
  }
  // mean w (σ(o) − y)², or mean w (softplus(o) − y o) (the cross-entropy), of the continue head's
  // logit o, w the row's class weight
  if (training_.learn_continue) {
    const at::Tensor input = host_features(batch.x_next);
    const at::Tensor target = batch.continues.to(at::kFloat).contiguous();
    const float* o = continue_host_->forward(params + reward_size, input.data_ptr<float>(), B);
    const float* y = target.data_ptr<float>();
    const bool cross_entropy = training_.continue_loss == ContinueLoss::cross_entropy;
    const auto ended = static_cast<float>(termination_weight_), went_on = static_cast<float>(continuation_weight_);
    double loss = 0;
    for (std::int64_t b = 0; b < B; ++b) {
      const float w = y[b] < 0.5f ? ended : went_on;
      const float c = 1.0f / (1.0f + std::exp(-o[b])), d = c - y[b];
      if (cross_entropy) {
        const float softplus = o[b] > 0 ? o[b] + std::log1p(std::exp(-o[b])) : std::log1p(std::exp(o[b]));
        loss += static_cast<double>(w) * (softplus - y[b] * o[b]);
        output_bar[b] = w * d / static_cast<float>(B);
      } else {
        loss += static_cast<double>(w) * d * d;
        output_bar[b] = 2.0f * w * d / static_cast<float>(B) * c * (1.0f - c);
      }
    }
    continue_loss += loss / static_cast<double>(B);
    continue_host_->backward(params + reward_size, output_bar.data(), head_gradient_.data() + reward_size);
  }
  if (std::isfinite(vec::sum_squares(head_gradient_.data(), static_cast<std::int64_t>(head_gradient_.size())))) head_optimizer_->step_host(head_gradient_.data(), training_.max_grad_norm);  // else refused, as step_if_finite
}

void LearnedWorld::host_features(const at::Tensor& x, at::Tensor& out, std::int64_t column) const {
  const at::Tensor xc = x.contiguous();
  const Standardizer& s = heads_have_own_features() ? head_standardizer_ : features_;
  const at::Tensor mean = s.mean.defined() ? s.mean.contiguous() : at::Tensor();
  const at::Tensor inv_std = s.inv_std.defined() ? s.inv_std.contiguous() : at::Tensor();
  host_state_features<float>(head_encoding_, mean.defined() ? mean.data_ptr<float>() : nullptr,
                             inv_std.defined() ? inv_std.data_ptr<float>() : nullptr, xc.data_ptr<float>(), xc.size(0),
                             out.data_ptr<float>(), out.size(1), column);
}

at::Tensor LearnedWorld::host_features(const at::Tensor& x) const {
  at::Tensor out = at::empty({x.size(0), head_encoding_.size()}, x.options());
  host_features(x, out, 0);
  return out;
}

bool LearnedWorld::heads_on_host(const at::Tensor& input) const {
  return reward_host_ && !at::GradMode::is_enabled() && input.is_cpu() && input.scalar_type() == at::kFloat;
}

at::Tensor LearnedWorld::host_head(const HostMlp& shape, std::int64_t offset, const at::Tensor& input) const {
  // A network of its own per call (HostMlp keeps its layers' outputs): predictions stay const
  // and may run concurrently, as the modules' do.
  HostMlp net(shape.widths(), shape.activation());
  const at::Tensor x = input.contiguous();
  const std::int64_t B = x.size(0);
  const float* y = net.forward(head_optimizer_->data() + offset, x.data_ptr<float>(), B);
  at::Tensor out = at::empty({B}, x.options());
  std::copy(y, y + B, out.data_ptr<float>());
  return out;
}

}  // namespace athletes
