// PPO's dreaming updater (thesis Alg. 4): the shared dreaming loop (algorithms/dreaming/) over
// PPO's actor-critic, from the rollout batch's states. The critic sees the action that led to
// each state (Eq. 3.3). On the host kernels (PPO's `host_kernels`, CPU) the actor and critic are
// HostMlp autograd functions (host_policy/host_value); where the world model takes the actor's
// jet at x, the policy at x is that jet's (PolicyAtState), so the actor runs once for both.
#include <torch/torch.h>

#include "algorithms/dreaming/dreaming.hpp"
#include "algorithms/ppo/actor_critic.hpp"
#include "algorithms/ppo/actor_critic_updater.hpp"
#include "athletes/physics.hpp"
#include "athletes/registry.hpp"

namespace athletes {
namespace {

class ActorCriticDreamable final : public Dreamable {
 public:
  explicit ActorCriticDreamable(ActorCritic& n) : n_(n), actor_(n) {}

  Choice choose(const at::Tensor& x, double noise, bool actor_jet_at_x, at::Generator& generator) const override {
    // The policy at x, once for the action and, where the world model takes the actor's jet at
    // x (full-mode LNNc), for that jet too: the mean is its value.
    std::shared_ptr<const PolicyAtState> at_x = actor_jet_at_x ? std::make_shared<const PolicyAtState>(actor_, x) : nullptr;
    const ActionDistribution dist = at_x ? at_x->distribution() : n_.host_policy(n_.observe_states(x));
    Choice c;
    if (n_.discrete) {
      c.action = dist.rsample_straight_through(generator);  // one-hot forward, relaxed gradient
      c.input = athletes::physical_input(n_.spec, c.action);
    } else {
      const at::Tensor eps = torch::randn(dist.mean.sizes(), generator, torch::TensorOptions().dtype(at::kFloat)).to(dist.mean.device());
      c.action = dist.mean + noise * eps;
      c.input = n_.clip_to_box(c.action);
      c.applied = c.input;
    }
    if (at_x) c.inside = at_x;
    else c.inside = std::shared_ptr<const Actor>(std::shared_ptr<const Actor>(), &actor_);  // not owned
    return c;
  }

  at::Tensor value(const at::Tensor& x_next, const at::Tensor& action) const override {
    return n_.host_value(n_.observe_states(x_next), n_.encode_action(action));
  }

  FlatAdamW& actor_optimizer() const override { return *n_.actor_optimizer; }
  void clear_critic_gradients() const override { n_.critic_optimizer->zero_grad(); }

  std::unique_ptr<Snapshot> snapshot(const at::Tensor& observations) const override {
    torch::NoGradGuard no_grad;
    return std::make_unique<PolicySnapshot>(n_, n_.policy(observations).detached_copy());
  }

 private:
  class PolicySnapshot final : public Snapshot {
   public:
    PolicySnapshot(const ActorCritic& n, ActionDistribution before) : n_(n), before_(std::move(before)) {}
    at::Tensor kl(const at::Tensor& rows, const at::Tensor& observations) const override {
      return before_.rows(rows).kl(n_.policy(observations));
    }

   private:
    const ActorCritic& n_;
    ActionDistribution before_;
  };

  ActorCritic& n_;
  const PolicyActor actor_;
};

class Dreaming final : public ActorCriticUpdater {
 public:
  using Config = DreamingConfig;

  Dreaming(const Config& c, BuildContext& ctx) : dreamer_(c, ctx) {}

  const std::string& metrics_prefix() const override { return dreamer_.config().metrics_prefix; }

  Metrics update(ActorCritic& n, const RolloutBatch& b, UpdateContext& context) override {
    const ActorCriticDreamable agent(n);
    return dreamer_.update(agent, {b.states, b.observations, b.returns}, context);
  }

  void save(TensorMap& out, const std::string& prefix) const override { dreamer_.save(out, prefix); }
  void load(const TensorMap& in, const std::string& prefix) override { dreamer_.load(in, prefix); }

 private:
  Dreamer dreamer_;
};

ATHLETES_REGISTER(ActorCriticUpdater, Dreaming, "Dreaming");

}  // namespace
}  // namespace athletes
