#pragma once
// AdamW over one flat buffer: the parameters become views into it, so a step is a handful of
// tensor ops instead of ~10 per parameter tensor (libtorch's AdamW), which dominated PPO's update
// of small networks. Same update rule as torch.optim.AdamW (decoupled weight decay).
#include <torch/types.h>

#include <string>
#include <vector>

#include "athletes/tensor_map.hpp"

namespace athletes {

class FlatAdamW {
 public:
  /// Adam's moments and step count. An updater that steps the same parameters with another
  /// objective may keep its own, so that neither objective's gradient scale sets the other's step
  /// sizes (Adam divides by the running second moment: a gradient far larger than the ones the
  /// moments saw gives steps of up to ~30× the learning rate).
  struct Moments {
    torch::Tensor exp_avg, exp_avg_sq;
    std::int64_t steps = 0;
  };

  FlatAdamW(std::vector<torch::Tensor> params, double lr, double weight_decay, double beta1 = 0.9, double beta2 = 0.999,
            double eps = 1e-8);

  void zero_grad();
  /// Clips the global gradient norm (if max_norm > 0), then steps; returns the norm before clipping.
  double step(double max_norm = 0);
  /// As step(), but a non-finite gradient is refused (nothing changes): returns false then.
  bool step_if_finite(double max_norm, double* norm = nullptr);
  /// The same step with other moments (fresh_moments()) and learning rate.
  bool step_if_finite(double max_norm, Moments& moments, double lr, double* norm = nullptr);
  Moments fresh_moments() const;
  /// The same step from a gradient the caller computed by hand (no autograd), in one pass over
  /// host memory; `gradient` (one float per parameter, flat order) is clipped in place. CPU
  /// float32 parameters only (see on_host()).
  double step_host(float* gradient, double max_norm = 0);
  /// Whether the parameters are float32 host memory, so step_host() and data() may be used.
  bool on_host() const;
  /// The flat parameters (host memory, see on_host()).
  float* data();
  std::int64_t size() const;
  void set_lr(double lr) { lr_ = lr; }
  double lr() const { return lr_; }
  const std::vector<torch::Tensor>& parameters() const { return params_; }

  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  torch::Tensor flat_gradient() const;
  void apply(const torch::Tensor& g, Moments& moments, double lr);
  std::vector<torch::Tensor> params_;
  torch::Tensor flat_;
  Moments moments_;
  double lr_, weight_decay_, beta1_, beta2_, eps_;
};

}  // namespace athletes
