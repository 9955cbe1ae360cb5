// The thesis's "MobileNet-like" world model (§B.1): blocks of Linear → Softplus → LayerNorm →
// Dropout with squeeze-and-excitation and residual connections, predicting the next state (as a
// residual x' = x + Δ scaled by the data's one-step change). EnsembleBlockNet averages K
// independently initialised nets. Dropout is active only while fitting.
#include <ATen/ATen.h>
#include <torch/torch.h>

#include "athletes/registry.hpp"
#include "worlds/common/learned_world.hpp"

namespace athletes {

struct BlockNetConfig {
  std::vector<std::int64_t> hidden{64, 64};
  config::Bounded<std::int64_t, 1, 1024> se_ratio = 4;
  config::Bounded<double, 0.0, 0.9> dropout = 0.1;
  config::Bounded<std::int64_t, 1, 64> members = 5;  // EnsembleBlockNet only
  WorldTraining training;
};

class BlockNetWorld : public LearnedWorld {
 public:
  BlockNetWorld(const BlockNetConfig& c, BuildContext& ctx, std::int64_t members) : LearnedWorld(c.training, ctx, false, 1) {
    for (std::int64_t m = 0; m < members; ++m)
      nets_.emplace_back(*net_, "member" + std::to_string(m), encoding_.size() + u_dim_, c.hidden, 2 * n_, c.se_ratio,
                         c.dropout, generator_);
    finish_construction();
  }

 private:
  at::Tensor predict(const at::Tensor& x, const at::Tensor& u, const Actor*, const ForwardMode& mode) const override {
    const at::Tensor in = at::cat({features_(encoding_.features(x)), u / u_scale_}, 1);
    at::Tensor sum = nets_[0](in, mode);
    for (std::size_t m = 1; m < nets_.size(); ++m) sum = sum + nets_[m](in, mode);
    return x + (sum / static_cast<double>(nets_.size())) * delta_scale_;
  }

  std::vector<BlockStack> nets_;
};

class BlockNet final : public BlockNetWorld {
 public:
  using Config = BlockNetConfig;
  BlockNet(const Config& c, BuildContext& ctx) : BlockNetWorld(c, ctx, 1) {}
};

class EnsembleBlockNet final : public BlockNetWorld {
 public:
  using Config = BlockNetConfig;
  EnsembleBlockNet(const Config& c, BuildContext& ctx) : BlockNetWorld(c, ctx, c.members) {}
};

ATHLETES_REGISTER(WorldModel, BlockNet, "BlockNet");
ATHLETES_REGISTER(WorldModel, EnsembleBlockNet, "EnsembleBlockNet");

}  // namespace athletes
