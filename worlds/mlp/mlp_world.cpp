// Dyna-MLP's world model (thesis §4.3): an MLP of (features of x, u) that predicts the state's
// time derivative ẋ = f(x, u) and integrates it (explicit Euler as the thesis, or RK4 with f
// evaluated at every stage), or predicts the next state directly as a residual x' = x + Δ.
// Outputs are scaled by the data's one-step change.
#include <ATen/ATen.h>
#include <torch/torch.h>

#include "athletes/registry.hpp"
#include "worlds/common/learned_world.hpp"

namespace athletes {

ATHLETES_ENUM(MlpTarget, derivative, next_state)

class MLPWorld final : public LearnedWorld {
 public:
  struct Config {
    std::vector<std::int64_t> hidden{64, 64};
    Activation activation = Activation::relu;
    MlpTarget predicts = MlpTarget::next_state;
    bool rk4 = false;  // `derivative`: integrate ẋ with RK4 instead of explicit Euler
    WorldTraining training;
  };

  MLPWorld(const Config& c, BuildContext& ctx) : LearnedWorld(c.training, ctx, false, 1), config_(c) {
    if (c.predicts == MlpTarget::derivative && dt_ <= 0)
      throw std::invalid_argument(spec_.id + ": predicting ẋ needs the environment's time step");
    net = Mlp(*net_, "mlp", encoding_.size() + u_dim_, c.hidden, 2 * n_, c.activation, generator_);
    finish_construction();
  }

 private:
  at::Tensor predict(const at::Tensor& x, const at::Tensor& u, const Actor*, const ForwardMode&) const override {
    // The network's output in units of one step's typical change.
    auto change = [&](const at::Tensor& s) { return net(at::cat({features_(encoding_.features(s)), u / u_scale_}, 1)) * delta_scale_; };
    if (config_.predicts == MlpTarget::next_state || !config_.rk4) return x + change(x);  // Euler: x + dt·ẋ
    const at::Tensor k1 = change(x), k2 = change(x + 0.5 * k1), k3 = change(x + 0.5 * k2), k4 = change(x + k3);
    return x + (k1 + 2 * k2 + 2 * k3 + k4) / 6.0;  // RK4 on ẋ = change / dt
  }

  Config config_;
  Mlp net;
};

ATHLETES_REGISTER(WorldModel, MLPWorld, "MLP");

}  // namespace athletes
