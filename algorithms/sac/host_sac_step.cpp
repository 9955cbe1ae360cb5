#include "algorithms/sac/host_sac_step.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "athletes/optim/flat_adamw.hpp"

namespace athletes {
namespace {

const float kHalfLog2Pi = static_cast<float>(0.5 * std::log(2 * M_PI));
constexpr float kSquashEpsilon = 1e-6f;  // SB3's ε in log(1 − tanh²u + ε)
constexpr float kLogStdMin = -20.0f, kLogStdMax = 2.0f;

}  // namespace

bool HostSacStep::supported(const FlatAdamW& actor, const FlatAdamW& critics, const FlatAdamW& log_alpha) {
  return actor.on_host() && critics.on_host() && log_alpha.on_host();
}

HostSacStep::HostSacStep(const Shape& s, FlatAdamW& actor, FlatAdamW& critics, FlatAdamW& log_alpha, const float* targets)
    : actor_optimizer_(actor), critic_optimizer_(critics), alpha_optimizer_(log_alpha), targets_(targets), O_(s.observation),
      A_(s.action), actor_(HostMlp::layer_widths(s.observation, s.actor_hidden, 2 * s.action), s.activation),
      actor_next_(HostMlp::layer_widths(s.observation, s.actor_hidden, 2 * s.action), s.activation),
      critic1_(HostMlp::layer_widths(s.observation + s.action, s.critic_hidden, 1), s.activation),
      critic2_(HostMlp::layer_widths(s.observation + s.action, s.critic_hidden, 1), s.activation) {
  if (actor.size() != actor_.parameter_count() || critics.size() != 2 * critic1_.parameter_count() || log_alpha.size() != 1)
    throw std::logic_error("HostSacStep: the networks' parameters are not the layout HostMlp computes");
  actor_grad_.resize(static_cast<std::size_t>(actor.size()));
  critic_grad_.resize(static_cast<std::size_t>(critics.size()));
  scratch_grad_.resize(static_cast<std::size_t>(critic1_.parameter_count()));
}

void HostSacStep::squash(const float* out, const float* noise, std::int64_t rows, float* action, float* log_prob) const {
  const std::int64_t A = A_;
  for (std::int64_t i = 0; i < rows; ++i) {
    float gaussian = 0.0f, correction = 0.0f;
    for (std::int64_t k = 0; k < A; ++k) {
      const float log_std = std::clamp(out[i * 2 * A + A + k], kLogStdMin, kLogStdMax);
      const float e = noise[i * A + k];
      const float a = std::tanh(out[i * 2 * A + k] + std::exp(log_std) * e);
      action[i * A + k] = a;
      gaussian += -0.5f * e * e - log_std - kHalfLog2Pi;
      correction += std::log(1 - a * a + kSquashEpsilon);
    }
    log_prob[i] = gaussian - correction;
  }
}

const float* HostSacStep::critic_input(const float* observation, const float* action, std::int64_t rows) {
  const std::int64_t W = O_ + A_;
  input_.resize(static_cast<std::size_t>(rows * W));
  for (std::int64_t i = 0; i < rows; ++i) {
    std::memcpy(input_.data() + i * W, observation + i * O_, sizeof(float) * O_);
    std::memcpy(input_.data() + i * W + O_, action + i * A_, sizeof(float) * A_);
  }
  return input_.data();
}

HostSacStep::Losses HostSacStep::step(const Batch& b, const Settings& s) {
  const std::int64_t B = b.rows, A = A_, P = critic1_.parameter_count();
  const auto rows = static_cast<std::size_t>(B);
  const float inv_rows = 1.0f / static_cast<float>(B);
  Losses l;
  action_.resize(rows * A);
  log_prob_.resize(rows);
  next_action_.resize(rows * A);
  next_log_prob_.resize(rows);
  target_.resize(rows);
  delta1_.resize(rows);
  delta2_.resize(rows);

  // ã, log π(ã|o) at the actor's current parameters (its pass kept for the actor's backward).
  const float* out = actor_.forward(actor_optimizer_.data(), b.observations, B);
  squash(out, b.noise, B, action_.data(), log_prob_.data());
  float* log_alpha = alpha_optimizer_.data();
  const float alpha = std::exp(*log_alpha);
  double log_prob_sum = 0;
  for (std::size_t i = 0; i < rows; ++i) log_prob_sum += log_prob_[i];
  const double log_prob_mean = log_prob_sum / static_cast<double>(B);
  if (s.learn_alpha) {  // L_α = −log α · mean(log π + H̄)
    l.alpha = -static_cast<double>(*log_alpha) * (log_prob_mean + s.target_entropy);
    float grad = static_cast<float>(-(log_prob_mean + s.target_entropy));
    alpha_optimizer_.step_host(&grad);
  }
  l.entropy = -log_prob_mean;

  // y = r + γ (1 − d) (min_i Q̄_i(o', ã') − α log π(ã'|o')).
  const float* next_out = actor_next_.forward(actor_optimizer_.data(), b.next_observations, B);
  squash(next_out, b.next_noise, B, next_action_.data(), next_log_prob_.data());
  const float* next_input = critic_input(b.next_observations, next_action_.data(), B);
  const float* q1_next = critic1_.forward(targets_, next_input, B);
  const float* q2_next = critic2_.forward(targets_ + P, next_input, B);
  const auto gamma = static_cast<float>(s.gamma);
  for (std::size_t i = 0; i < rows; ++i)
    target_[i] = b.rewards[i] + gamma * (1 - b.terminated[i]) * (std::min(q1_next[i], q2_next[i]) - alpha * next_log_prob_[i]);

  // L_Q = ½ Σ_i mean((Q_i(o, a) − y)²): dL/dQ_i = (Q_i − y) / B.
  const float* critics = critic_optimizer_.data();
  const float* input = critic_input(b.observations, b.actions, B);
  double critic_loss = 0;
  for (int net = 0; net < 2; ++net) {
    HostMlp& critic = net == 0 ? critic1_ : critic2_;
    const float* q = critic.forward(critics + net * P, input, B);
    double sum = 0;
    for (std::size_t i = 0; i < rows; ++i) {
      const float e = q[i] - target_[i];
      sum += static_cast<double>(e) * e;
      delta1_[i] = e * inv_rows;
    }
    critic_loss += 0.5 * sum / static_cast<double>(B);
    critic.backward(critics + net * P, delta1_.data(), critic_grad_.data() + net * P);
  }
  critic_optimizer_.step_host(critic_grad_.data());
  l.critic = critic_loss;

  // L_π = mean(α log π(ã|o) − min_i Q_i(o, ã)) against the updated critics; torch's minimum gives
  // a tie half the gradient each way.
  const float* pi_input = critic_input(b.observations, action_.data(), B);
  const float* q1 = critic1_.forward(critics, pi_input, B);
  const float* q2 = critic2_.forward(critics + P, pi_input, B);
  double actor_loss = 0;
  for (std::size_t i = 0; i < rows; ++i) {
    actor_loss += static_cast<double>(alpha * log_prob_[i] - std::min(q1[i], q2[i]));
    const float share = q1[i] == q2[i] ? 0.5f : 1.0f;
    delta1_[i] = q1[i] <= q2[i] ? -share * inv_rows : 0.0f;
    delta2_[i] = q2[i] <= q1[i] ? -share * inv_rows : 0.0f;
  }
  l.actor = actor_loss / static_cast<double>(B);
  // dL/dã through both critics (their parameters' gradients unused).
  const std::int64_t W = O_ + A;
  grad_input1_.resize(static_cast<std::size_t>(B * W));
  grad_input2_.resize(static_cast<std::size_t>(B * W));
  critic1_.backward(critics, delta1_.data(), scratch_grad_.data(), grad_input1_.data());
  critic2_.backward(critics + P, delta2_.data(), scratch_grad_.data(), grad_input2_.data());
  // Back through ã = tanh(μ + σ ε) and log π to the actor's outputs (means, then log σ; the
  // clamp passes the gradient inside [−20, 2] only, as torch's).
  actor_delta_.resize(static_cast<std::size_t>(B * 2 * A));
  const float c_log_prob = alpha * inv_rows;
  for (std::int64_t i = 0; i < B; ++i)
    for (std::int64_t k = 0; k < A; ++k) {
      const float raw_log_std = out[i * 2 * A + A + k];
      const float log_std = std::clamp(raw_log_std, kLogStdMin, kLogStdMax);
      const float a = action_[i * A + k], e = b.noise[i * A + k], one_minus = 1 - a * a;
      const float d_action = grad_input1_[i * W + O_ + k] + grad_input2_[i * W + O_ + k];
      const float d_u = d_action * one_minus + c_log_prob * 2 * a * one_minus / (one_minus + kSquashEpsilon);
      actor_delta_[i * 2 * A + k] = d_u;
      const bool inside = raw_log_std >= kLogStdMin && raw_log_std <= kLogStdMax;
      actor_delta_[i * 2 * A + A + k] = inside ? d_u * std::exp(log_std) * e - c_log_prob : 0.0f;
    }
  actor_.backward(actor_optimizer_.data(), actor_delta_.data(), actor_grad_.data());
  actor_optimizer_.step_host(actor_grad_.data());
  return l;
}

}  // namespace athletes
