#include "algorithms/ppo/host_networks.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "algorithms/ppo/actor_critic.hpp"

namespace athletes {
namespace {

const float kHalfLog2Pi = static_cast<float>(0.5 * std::log(2 * M_PI));

// log Σ_j e^{x_j}, shifted by the maximum as torch's log_softmax is.
float log_sum_exp(const float* x, std::int64_t n) {
  const float top = *std::max_element(x, x + n);
  float sum = 0.0f;
  for (std::int64_t j = 0; j < n; ++j) sum += std::exp(x[j] - top);
  return top + std::log(sum);
}

}  // namespace

void log_softmax_rows(const float* logits, std::int64_t rows, std::int64_t n, float* out) {
  for (std::int64_t i = 0; i < rows; ++i) {
    const float* x = logits + i * n;
    const float normaliser = log_sum_exp(x, n);
    for (std::int64_t j = 0; j < n; ++j) out[i * n + j] = x[j] - normaliser;
  }
}

void sample_categorical(const float* logits, const float* uniform, std::int64_t rows, std::int64_t n, std::int64_t* action,
                        float* log_prob) {
  for (std::int64_t i = 0; i < rows; ++i) {
    const float* x = logits + i * n;
    std::int64_t best = 0;
    float best_score = 0.0f;
    for (std::int64_t j = 0; j < n; ++j) {
      const float u = std::clamp(uniform[i * n + j], 1e-20f, 1.0f);
      const float score = x[j] - std::log(-std::log(u));
      if (j == 0 || score > best_score) {  // the first maximum, as argmax
        best = j;
        best_score = score;
      }
    }
    action[i] = best;
    log_prob[i] = x[best] - log_sum_exp(x, n);
  }
}

void sample_gaussian(const float* mean, const float* log_std, const float* normal, std::int64_t rows, std::int64_t dims,
                     float* action, float* log_prob) {
  for (std::int64_t i = 0; i < rows; ++i) {
    float lp = 0.0f;
    for (std::int64_t k = 0; k < dims; ++k) {
      const float sigma = std::exp(log_std[k]);
      const float a = mean[i * dims + k] + sigma * normal[i * dims + k];
      action[i * dims + k] = a;
      const float z = (a - mean[i * dims + k]) / sigma;
      lp += -0.5f * z * z - log_std[k] - kHalfLog2Pi;
    }
    log_prob[i] = lp;
  }
}

bool HostNetworks::supported(const ActorCritic& n) {
  return n.device.is_cpu() && n.actor_optimizer->on_host() && n.critic_optimizer->on_host();
}

HostNetworks::HostNetworks(ActorCritic& n)
    : n_(n),
      actor_(HostMlp::layer_widths(n.spec.observation_space.flat_size(), n.config.actor_hidden, n.action_dim), n.config.actor_activation),
      critic_(HostMlp::layer_widths(n.spec.observation_space.flat_size() + (n.config.critic_uses_previous_action ? n.action_dim : 0),
                     n.config.critic_hidden, 1),
              n.config.critic_activation),
      observation_width_(n.spec.observation_space.flat_size()), action_width_(n.action_dim) {
  // The flat buffers must hold exactly the Linear layers in order (and log σ after the actor's).
  if (n.actor_optimizer->size() != actor_.parameter_count() + (n.discrete ? 0 : n.action_dim) ||
      n.critic_optimizer->size() != critic_.parameter_count())
    throw std::logic_error("HostNetworks: the networks' parameters are not the layout HostMlp computes");
  actor_grad_.resize(static_cast<std::size_t>(n.actor_optimizer->size()));
  critic_grad_.resize(static_cast<std::size_t>(n.critic_optimizer->size()));
}

const float* HostNetworks::policy(const float* observation, std::int64_t rows) {
  return actor_.forward(n_.actor_optimizer->data(), observation, rows);
}

const float* HostNetworks::log_std() const { return n_.actor_optimizer->data() + actor_.parameter_count(); }

const float* HostNetworks::critic_input(const float* observation, const float* previous_action, std::int64_t rows) {
  if (!n_.config.critic_uses_previous_action) return observation;
  const std::int64_t O = observation_width_, A = action_width_, W = O + A;
  critic_in_.resize(static_cast<std::size_t>(rows * W));
  for (std::int64_t i = 0; i < rows; ++i) {
    std::memcpy(critic_in_.data() + i * W, observation + i * O, sizeof(float) * O);
    std::memcpy(critic_in_.data() + i * W + O, previous_action + i * A, sizeof(float) * A);
  }
  return critic_in_.data();
}

const float* HostNetworks::value(const float* observation, const float* previous_action, std::int64_t rows) {
  return critic_.forward(n_.critic_optimizer->data(), critic_input(observation, previous_action, rows), rows);
}

double HostNetworks::critic_step(const float* observation, const float* previous_action, const float* returns,
                                 std::int64_t rows, double max_grad_norm) {
  const double loss = critic_gradient(observation, previous_action, returns, rows, critic_grad_.data());
  n_.critic_optimizer->step_host(critic_grad_.data(), max_grad_norm);
  return loss;
}

double HostNetworks::critic_gradient(const float* observation, const float* previous_action, const float* returns,
                                     std::int64_t rows, float* gradient) {
  const float* params = n_.critic_optimizer->data();
  const float* v = critic_.forward(params, critic_input(observation, previous_action, rows), rows);
  delta_.resize(static_cast<std::size_t>(rows));
  double loss = 0;
  const float scale = 2.0f / static_cast<float>(rows);
  for (std::int64_t i = 0; i < rows; ++i) {
    const float e = v[i] - returns[i];
    loss += static_cast<double>(e) * e;
    delta_[i] = scale * e;  // d mean((v − R)²) / dv
  }
  critic_.backward(params, delta_.data(), gradient);
  return loss / static_cast<double>(rows);
}

HostNetworks::Surrogate HostNetworks::actor_step(const Minibatch& b, double clip_eps, double entropy_coef, double kl_coef,
                                                 double max_grad_norm) {
  const Surrogate s = actor_gradient(b, clip_eps, entropy_coef, kl_coef, actor_grad_.data());
  n_.actor_optimizer->step_host(actor_grad_.data(), max_grad_norm);
  return s;
}

HostNetworks::Surrogate HostNetworks::actor_gradient(const Minibatch& b, double clip_eps, double entropy_coef,
                                                     double kl_coef, float* gradient) {
  const std::int64_t rows = b.rows, A = action_width_;
  const float* params = n_.actor_optimizer->data();
  const float* out = actor_.forward(params, b.observations, rows);
  delta_.resize(static_cast<std::size_t>(rows * A));
  const float lo = static_cast<float>(1 - clip_eps), hi = static_cast<float>(1 + clip_eps);
  const float inv_rows = 1.0f / static_cast<float>(rows);
  const float c_entropy = static_cast<float>(entropy_coef) * inv_rows, c_kl = static_cast<float>(kl_coef) * inv_rows;
  double surrogate_sum = 0, entropy_sum = 0, kl_sum = 0, clipped = 0;
  // The surrogate's gradient with respect to log π(a|o): torch's min() gives an equal pair half
  // the gradient each, so inside the clip range the full ρA flows; outside it only when the
  // unclipped term is the smaller one.
  auto surrogate = [&](std::int64_t i, float log_prob, float& d_log_prob) {
    const float ratio = std::exp(log_prob - b.old_log_probs[i]);
    const float adv = b.advantages[i];
    const float unclipped = ratio * adv, clip_term = std::clamp(ratio, lo, hi) * adv;
    surrogate_sum += std::min(unclipped, clip_term);
    clipped += std::abs(ratio - 1.0f) > static_cast<float>(clip_eps) ? 1.0 : 0.0;
    d_log_prob = unclipped <= clip_term ? -adv * ratio * inv_rows : 0.0f;
  };
  float* log_std_grad = gradient + actor_.parameter_count();
  if (n_.discrete) {
    log_probs_.resize(static_cast<std::size_t>(3 * A));
    float* lp = log_probs_.data();  // log π
    float* p = lp + A;              // π
    float* q = p + A;               // π_old
    for (std::int64_t i = 0; i < rows; ++i) {
      log_softmax_rows(out + i * A, 1, A, lp);
      const float* lq = b.old_policy + i * A;
      float entropy = 0.0f, kl = 0.0f;
      for (std::int64_t j = 0; j < A; ++j) {
        p[j] = std::exp(lp[j]);
        q[j] = std::exp(lq[j]);
        entropy -= p[j] * lp[j];
        kl += q[j] * (lq[j] - lp[j]);
      }
      entropy_sum += entropy;
      kl_sum += kl;
      const std::int64_t a = b.discrete_actions[i];
      float d_log_prob = 0.0f;
      surrogate(i, lp[a], d_log_prob);
      float* g = delta_.data() + i * A;
      // ∂log π(a)/∂z_j = [j = a] − p_j;  ∂H/∂z_j = −p_j (log p_j + H);  ∂KL(q‖p)/∂z_j = p_j − q_j.
      for (std::int64_t j = 0; j < A; ++j)
        g[j] = d_log_prob * ((j == a ? 1.0f : 0.0f) - p[j]) + c_entropy * p[j] * (lp[j] + entropy) + c_kl * (p[j] - q[j]);
    }
  } else {
    // Per dimension: σ, σ², σ_old² (log σ is shared by every row).
    log_probs_.resize(static_cast<std::size_t>(5 * A));
    float* sigma = log_probs_.data();
    float* var = sigma + A;
    float* old_var = var + A;
    float* z = old_var + A;     // the row's (a − μ)/σ
    float* diff = z + A;        // the row's μ_old − μ
    const float* s = log_std();
    const float* so = b.old_log_std;
    for (std::int64_t k = 0; k < A; ++k) {
      sigma[k] = std::exp(s[k]);
      var[k] = std::exp(2.0f * s[k]);
      old_var[k] = std::exp(2.0f * so[k]);
    }
    std::fill(log_std_grad, log_std_grad + A, 0.0f);
    for (std::int64_t i = 0; i < rows; ++i) {
      float log_prob = 0.0f, entropy = 0.0f, kl = 0.0f;
      for (std::int64_t k = 0; k < A; ++k) {
        z[k] = (b.continuous_actions[i * A + k] - out[i * A + k]) / sigma[k];
        diff[k] = b.old_policy[i * A + k] - out[i * A + k];
        log_prob += -0.5f * z[k] * z[k] - s[k] - kHalfLog2Pi;
        entropy += 0.5f + kHalfLog2Pi + s[k];
        kl += s[k] - so[k] + (old_var[k] + diff[k] * diff[k]) / (2.0f * var[k]) - 0.5f;
      }
      entropy_sum += entropy;
      kl_sum += kl;
      float d_log_prob = 0.0f;
      surrogate(i, log_prob, d_log_prob);
      // ∂log π/∂μ = z/σ, ∂log π/∂log σ = z² − 1; ∂KL/∂μ = (μ − μ_old)/σ², ∂KL/∂log σ = 1 − (σ_old² + Δ²)/σ².
      for (std::int64_t k = 0; k < A; ++k) {
        delta_[i * A + k] = d_log_prob * z[k] / sigma[k] - c_kl * diff[k] / var[k];
        log_std_grad[k] += d_log_prob * (z[k] * z[k] - 1.0f) + c_kl * (1.0f - (old_var[k] + diff[k] * diff[k]) / var[k]);
      }
    }
    // ∂H/∂log σ_k = 1 on every row.
    for (std::int64_t k = 0; k < A; ++k) log_std_grad[k] -= static_cast<float>(entropy_coef);
  }
  actor_.backward(params, delta_.data(), gradient);
  Surrogate r;
  const double m = static_cast<double>(rows);
  r.entropy = entropy_sum / m;
  r.kl = kl_sum / m;
  r.clip_fraction = clipped / m;
  r.loss = -surrogate_sum / m - entropy_coef * r.entropy + kl_coef * r.kl;
  return r;
}

}  // namespace athletes
