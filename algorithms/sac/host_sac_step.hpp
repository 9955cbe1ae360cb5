#pragma once
// SAC's gradient step (sac.cpp's box: the temperature, the critics' regression to the soft target,
// the actor against the updated critics) on host memory, CPU float32, with every gradient written
// out by hand over HostMlp's passes and the optimizers stepped on their flat buffers. Why: at
// RLtools' sizes (2 × 64 networks, 100-row batches) a step through libtorch — even with HostMlp's
// passes as autograd functions — spends ~0.75 CPU-ms, of which the products are ~0.15: the rest is
// dispatching about fifty operators and their backward nodes. The autograd step stays the
// reference (and what every other device runs); tests/algorithms/sac_test.cpp holds the two to the
// same parameters and losses.
#include <cstdint>
#include <vector>

#include "athletes/numerics/activation.hpp"
#include "athletes/numerics/host_mlp.hpp"

namespace athletes {

class FlatAdamW;

class HostSacStep {
 public:
  struct Shape {
    std::int64_t observation = 0, action = 0;
    std::vector<std::int64_t> actor_hidden, critic_hidden;
    Activation activation = Activation::relu;
  };
  /// One minibatch, row-major float32: observations [B, O], actions [B, A] (squashed, in [−1, 1]),
  /// rewards and terminated [B], next observations [B, O], and the standard normal draws of the
  /// reparameterised actions at o and at o' [B, A] each (drawn by the caller from its stream, in
  /// the autograd step's order).
  struct Batch {
    std::int64_t rows = 0;
    const float *observations, *actions, *rewards, *next_observations, *terminated, *noise, *next_noise;
  };
  struct Settings {
    double gamma = 0.99, target_entropy = -1;
    bool learn_alpha = true;
  };
  struct Losses {
    double actor = 0, critic = 0, alpha = 0, entropy = 0;
  };

  /// The optimizers hold the actor's layers, the two critics' layers back to back (q1 then q2)
  /// and log α; `targets` the target critics in the critics' layout.
  HostSacStep(const Shape& shape, FlatAdamW& actor, FlatAdamW& critics, FlatAdamW& log_alpha, const float* targets);
  /// Whether the three optimizers' parameters are float32 host memory.
  static bool supported(const FlatAdamW& actor, const FlatAdamW& critics, const FlatAdamW& log_alpha);

  /// One gradient step; the target critics are the caller's (their Polyak step follows).
  Losses step(const Batch& batch, const Settings& settings);

 private:
  // tanh(μ + σ ε) and log π of the actor's outputs [B, 2A] (means, then unclamped log σ).
  void squash(const float* out, const float* noise, std::int64_t rows, float* action, float* log_prob) const;
  // The critic's input [o, a] of each row.
  const float* critic_input(const float* observation, const float* action, std::int64_t rows);

  FlatAdamW &actor_optimizer_, &critic_optimizer_, &alpha_optimizer_;
  const float* targets_;
  std::int64_t O_, A_;
  // Each pass's activations stay with its network until that network's next forward: actor_
  // keeps o's for the actor's backward, the two critics theirs at (o, ã) for dL/dã.
  HostMlp actor_, actor_next_, critic1_, critic2_;
  std::vector<float> input_, action_, log_prob_, next_action_, next_log_prob_, target_, delta1_, delta2_;
  std::vector<float> grad_input1_, grad_input2_, actor_grad_, critic_grad_, scratch_grad_, actor_delta_;
};

}  // namespace athletes
