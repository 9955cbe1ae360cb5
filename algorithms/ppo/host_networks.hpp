#pragma once
// PPO's actor and critic on host memory (CPU, float32): the policy's outputs, the values and the
// proximal update's SGD steps (Alg. 2) computed by HostMlp, with the gradients of the clipped
// surrogate, entropy bonus, KL penalty and critic regression written out by hand. Why: at PPO's
// sizes (two 64×64 networks, 256-row minibatches) libtorch's operator dispatch and autograd cost
// 4–5× the arithmetic. The autograd path stays the reference and what every other device runs; a
// test holds the two to the same parameters and actions.
#include <cstdint>
#include <vector>

#include "athletes/numerics/host_mlp.hpp"

namespace athletes {

struct ActorCritic;

class HostNetworks {
 public:
  explicit HostNetworks(ActorCritic& n);
  /// Whether n's parameters are float32 host memory.
  static bool supported(const ActorCritic& n);

  /// Logits (Categorical) or means (Gaussian), [rows, A]; valid until the next policy() call.
  const float* policy(const float* observation, std::int64_t rows);
  /// The Gaussian policy's log standard deviations [A] (the parameter itself).
  const float* log_std() const;
  /// v(o, a_prev) on the standardised scale, [rows]; a_prev is the critic's encoding of the
  /// previous action (ignored unless the critic uses it). Valid until the next value() call.
  const float* value(const float* observation, const float* previous_action, std::int64_t rows);

  /// The critic's mean squared error to the standardised returns and its gradient (flat, in the
  /// critic optimizer's layout).
  double critic_gradient(const float* observation, const float* previous_action, const float* returns, std::int64_t rows,
                         float* gradient);
  /// One SGD step of the critic on that loss; the loss.
  double critic_step(const float* observation, const float* previous_action, const float* returns, std::int64_t rows,
                     double max_grad_norm);

  struct Minibatch {
    std::int64_t rows = 0;
    const float* observations = nullptr;
    const std::int64_t* discrete_actions = nullptr;  // Categorical [rows]
    const float* continuous_actions = nullptr;       // Gaussian [rows, A]
    const float* old_log_probs = nullptr;            // log π_old(a|o) [rows]
    const float* advantages = nullptr;               // [rows]
    const float* old_policy = nullptr;  // π_old: log-probabilities [rows, n] or means [rows, A]
    const float* old_log_std = nullptr;  // Gaussian π_old [A]
  };
  struct Surrogate {
    double loss = 0, entropy = 0, kl = 0, clip_fraction = 0;  // minibatch means
  };
  /// The actor's loss −mean(min(ρA, clip(ρ)A)) − c_H·mean(H) + c_KL·mean(KL(π_old‖π)) and its
  /// gradient (flat, in the actor optimizer's layout: the layers, then log σ).
  Surrogate actor_gradient(const Minibatch& batch, double clip_eps, double entropy_coef, double kl_coef, float* gradient);
  /// One SGD step of the actor on that loss.
  Surrogate actor_step(const Minibatch& batch, double clip_eps, double entropy_coef, double kl_coef, double max_grad_norm);

 private:
  const float* critic_input(const float* observation, const float* previous_action, std::int64_t rows);

  ActorCritic& n_;
  HostMlp actor_, critic_;
  std::int64_t observation_width_, action_width_;
  std::vector<float> critic_in_, actor_grad_, critic_grad_, delta_, log_probs_;
};

/// Categorical: Gumbel-max samples argmax(logits − log(−log u)) for uniform u, as
/// ActionDistribution::sample draws them, with their log-probabilities.
void sample_categorical(const float* logits, const float* uniform, std::int64_t rows, std::int64_t n, std::int64_t* action,
                        float* log_prob);
/// Gaussian: mean + e^{log σ}·ε for standard normal ε, with their log-probabilities.
void sample_gaussian(const float* mean, const float* log_std, const float* normal, std::int64_t rows, std::int64_t dims,
                     float* action, float* log_prob);
/// Row-wise log-softmax [rows, n].
void log_softmax_rows(const float* logits, std::int64_t rows, std::int64_t n, float* out);

}  // namespace athletes
