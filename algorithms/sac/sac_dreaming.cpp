// LBPO over SAC: what the shared dreaming update (algorithms/dreaming/) sees of SAC, and when it
// runs. Its actions are tanh(μ(o) + ε), ε ~ N(0, action_noise²) — the critics' encoding, scaled to
// the box for the world model; a state's value is min_i Q_i(o, tanh μ(o)), the critics at the
// policy's squashed mean there. So the actor is moved along the critics' values of the states its
// actions reach through the world model (and, in full mode, through the actor inside its
// Lagrangian), on top of SAC's own step at the replayed observations.
#include <torch/torch.h>

#include "algorithms/ppo/action_distribution.hpp"
#include "algorithms/sac/sac.hpp"
#include "athletes/optim/flat_adamw.hpp"

namespace athletes {

class SAC::Dreams final : public Dreamable {
 public:
  explicit Dreams(const SAC& sac) : sac_(sac) {}

  Choice choose(const at::Tensor& x, double noise, bool, at::Generator& generator) const override {
    const at::Tensor mean = sac_.gaussian(sac_.observe(x)).mean;
    const at::Tensor eps = torch::randn(mean.sizes(), generator, torch::TensorOptions().dtype(at::kFloat)).to(mean.device());
    Choice c;
    c.action = (mean + noise * eps).tanh();
    c.input = sac_.to_box(c.action);
    c.applied = c.action;  // squashed: inside the box already
    c.inside = std::shared_ptr<const Actor>(std::shared_ptr<const Actor>(), sac_.actor_at_state_.get());  // not owned
    return c;
  }

  at::Tensor value(const at::Tensor& x_next, const at::Tensor&) const override {
    const at::Tensor o = sac_.observe(x_next);
    const at::Tensor a = sac_.gaussian(o).mean.tanh();
    return at::minimum(sac_.q(sac_.q1_, o, a), sac_.q(sac_.q2_, o, a));
  }

  FlatAdamW& actor_optimizer() const override { return *sac_.actor_optimizer_; }
  void clear_critic_gradients() const override { sac_.critic_optimizer_->zero_grad(); }

  std::unique_ptr<Snapshot> snapshot(const at::Tensor& observations) const override {
    torch::NoGradGuard no_grad;
    return std::make_unique<GaussianSnapshot>(sac_, sac_.gaussian(observations.to(sac_.ctx_.device)).detached_copy());
  }

 private:
  // KL of the Gaussians before the squashing: tanh is a bijection, so it is the squashed policies' KL.
  class GaussianSnapshot final : public Snapshot {
   public:
    GaussianSnapshot(const SAC& sac, ActionDistribution before) : sac_(sac), before_(std::move(before)) {}
    at::Tensor kl(const at::Tensor& rows, const at::Tensor& observations) const override {
      return before_.rows(rows.to(before_.mean.device())).kl(sac_.gaussian(observations.to(sac_.ctx_.device)));
    }

   private:
    const SAC& sac_;
    ActionDistribution before_;
  };

  const SAC& sac_;
};

// From batch_size · num_sgd_iters start states of the replay data (real ones only unless
// `from_imagined`), each iteration drawing its batch among them; `all`: one batch of SAC's size,
// all of it every iteration.
Metrics SAC::dream(const UpdateContext& context) {
  const DreamingConfig& d = dreamer_->config();
  const std::int64_t pool = d.batch_size.value == 0 ? config_.batch_size.value
                                                    : d.batch_size.value * std::max<std::int64_t>(1, d.num_sgd_iters);
  const ReplayBatch starts = batch(pool, d.from_imagined);
  UpdateContext real = context;
  real.imagined = false;  // where the start states come from is chosen above
  return dreamer_->update(Dreams(*this), {starts.states, starts.observations, {}}, real);
}

}  // namespace athletes
