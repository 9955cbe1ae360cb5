// The dreaming update (thesis Alg. 4, §3): imagined rollouts of the current actor through a
// differentiable world model, maximising the critic's values along them.
//
//   for N iterations:
//     sample B states of the rollout batch; v_b = 0
//     for h = 1..H:  a = π_θ(o) + ε (reparameterised; straight-through Gumbel-softmax for
//                    discrete actions);  x = M.dynamics(x, a);  v_b += v_φ(o(x), a)
//     loss = −mean_b(v_b / H);  step the actor's optimizer only
//
// The critic sees the action that led to each state (Eq. 3.3); values after an imagined
// termination are masked, the termination being the world model's continue head (Alg. 6) unless
// `borrow_termination` takes the real rule. A trajectory that leaves the numbers (a diverging
// model) is dropped before its values enter the loss: its chunk is imagined again without it, so
// no NaN reaches the actor's gradient, and a step whose gradient is still non-finite is skipped
// and counted. The world model comes from the update context (Dyna passes its own) or from this
// updater's `world_model` (e.g. GroundTruth, the thesis's Fig. 4.1). Batches are cut into chunks
// whose gradients are accumulated, so the graph stays bounded. On the host kernels (PPO's
// `host_kernels`, CPU) the actor and critic are HostMlp autograd functions (host_policy/host_value);
// where the world model takes the actor's jet at x, the policy at x is that jet's (PolicyAtState).
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include "algorithms/ppo/actor_critic.hpp"
#include "algorithms/ppo/actor_critic_updater.hpp"
#include "athletes/build_context.hpp"
#include "athletes/interrupt.hpp"
#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

class Dreaming final : public ActorCriticUpdater {
 public:
  struct Config {
    config::Bounded<std::int64_t, 1, 1000> horizon = 5;
    config::Bounded<std::int64_t, 0, 100000> num_sgd_iters = 30;
    BatchSize batch_size;  // `all`: the whole rollout batch every iteration
    config::Bounded<std::int64_t, 1, 10000000> chunk_size = 4096;  // samples per backward pass
    config::Bounded<double, 0.0, 100.0> action_noise = 0.1;        // ε's standard deviation
    config::Bounded<double, 0.0, 1000.0> max_grad_norm = 0.5;
    bool borrow_termination = false;  // true: the real environment's rule instead of the continue head
    Spec<WorldModel> world_model;    // used when the update context carries none
    std::string metrics_prefix = "Dreaming";  // its metrics as Dreaming.loss, ...

    static std::optional<std::string> retired(std::string_view key) {
      if (key == "model_termination")
        return "the world model's continue head is the default now; `borrow_termination: true` takes the real rule";
      return std::nullopt;
    }
  };

  Dreaming(const Config& c, BuildContext& ctx)
      : config_(c), physics_(ctx.physics), generator_(at::make_generator<at::CPUGeneratorImpl>(ctx.seed)) {
    if (!c.world_model.empty()) {
      BuildContext child = ctx.child("world_model");
      own_world_ = c.world_model.build(child);
    }
  }

  const std::string& metrics_prefix() const override { return config_.metrics_prefix; }

  Metrics update(ActorCritic& n, const RolloutBatch& b, UpdateContext& context) override {
    WorldModel* world = context.world_model ? context.world_model : own_world_.get();
    if (!world) throw std::invalid_argument("Dreaming needs a world model: run it inside Dyna or give it `world_model:`");
    if (!b.states.defined()) throw std::invalid_argument("Dreaming needs the generalised states of a physical environment");
    const std::int64_t N = b.states.size(0);
    const std::int64_t M = config_.batch_size.value == 0 ? N : std::min<std::int64_t>(config_.batch_size.value, N);
    const PolicyActor actor(n);
    double first = NAN, last = NAN, loss_sum = 0;
    std::int64_t dropped = 0, skipped = 0;
    for (std::int64_t it = 0; it < config_.num_sgd_iters; ++it) {
      throw_if_interrupted();
      const at::Tensor rows = M == N ? at::Tensor() : at::randperm(N, generator_, at::kLong).narrow(0, 0, M);
      n.actor_optimizer->zero_grad();
      double value_sum = 0;
      for (std::int64_t start = 0; start < M; start += config_.chunk_size) {
        const std::int64_t size = std::min<std::int64_t>(config_.chunk_size, M - start);
        at::Tensor x = rows.defined() ? b.states.index_select(0, rows.narrow(0, start, size).to(b.states.device()))
                                      : b.states.narrow(0, start, size);
        Imagined im = imagine(n, *world, actor, x);
        // A diverged trajectory's graph holds non-finite numbers that a zero mask does not keep
        // out of the backward pass (0 · NaN), so the chunk is imagined again without it.
        for (int attempt = 0; attempt < 2 && !im.finite.all().item<bool>(); ++attempt) {
          const at::Tensor keep = im.finite.nonzero().squeeze(1);
          dropped += x.size(0) - keep.size(0);
          x = x.index_select(0, keep.to(x.device()));
          im = x.size(0) > 0 ? imagine(n, *world, actor, x) : Imagined{};
          if (x.size(0) == 0) break;
        }
        if (!im.value.defined()) continue;
        const at::Tensor v = at::where(im.finite.to(im.value.device()), im.value, at::zeros_like(im.value));
        const at::Tensor loss = -v.sum() / static_cast<double>(M);
        loss.backward();
        value_sum += v.sum().item<double>();
      }
      if (!n.actor_optimizer->step_if_finite(config_.max_grad_norm)) ++skipped;
      const double mean_value = value_sum / static_cast<double>(M);
      if (it == 0) first = mean_value;
      last = mean_value;
      loss_sum += -mean_value;
    }
    n.critic_optimizer->zero_grad();  // the critic was only a path for the gradient
    const double iters = std::max<double>(1.0, static_cast<double>(config_.num_sgd_iters.value));
    return {{"loss", loss_sum / iters}, {"value_first", first}, {"value_last", last},
            {"diverged_trajectories", static_cast<double>(dropped)}, {"skipped_steps", static_cast<double>(skipped)}};
  }

  void save(TensorMap& out, const std::string& prefix) const override {
    out[prefix + "generator"] = generator_.get_state();
    if (own_world_) own_world_->save(out, prefix + "world_model.");
  }
  void load(const TensorMap& in, const std::string& prefix) override {
    generator_.set_state(require(in, prefix + "generator"));
    if (own_world_) own_world_->load(in, prefix + "world_model.");
  }

 private:
  struct Imagined {
    at::Tensor value;   // [B] Σ_h alive_h · v(o_h, a_h) / H
    at::Tensor finite;  // [B] bool: every imagined state and value of the trajectory is a number
  };

  Imagined imagine(const ActorCritic& n, WorldModel& world, const PolicyActor& actor, at::Tensor x) {
    const std::int64_t H = config_.horizon;
    at::Tensor total = torch::zeros({x.size(0)}, torch::TensorOptions().dtype(at::kFloat).device(x.device()));
    at::Tensor alive = torch::ones_like(total);
    at::Tensor finite = torch::ones({x.size(0)}, torch::TensorOptions().dtype(at::kBool).device(x.device()));
    for (std::int64_t h = 0; h < H; ++h) {
      // The policy at x, once for the action and, where the world model takes the actor's jet at
      // x (full-mode LNNc), for that jet too: the mean is its value.
      std::optional<PolicyAtState> at_x;
      if (world.takes_actor_jet()) at_x.emplace(actor, x);
      const ActionDistribution dist = at_x ? at_x->distribution() : n.host_policy(n.observe_states(x));
      at::Tensor action, u;
      if (n.discrete) {
        action = dist.rsample_straight_through(generator_);  // one-hot forward, relaxed gradient
        u = athletes::physical_input(n.spec, action);
      } else {
        auto noise = torch::randn(dist.mean.sizes(), generator_, torch::TensorOptions().dtype(at::kFloat)).to(dist.mean.device());
        action = dist.mean + config_.action_noise.value * noise;
        u = n.clip_to_box(action);
      }
      const Actor* inside = at_x ? static_cast<const Actor*>(&*at_x) : &actor;
      const at::Tensor x_next = world.dynamics(x, u.to(x.scalar_type()), inside).to(x.scalar_type());
      const at::Tensor v = n.host_value(n.observe_states(x_next), n.encode_action(action));
      {
        torch::NoGradGuard no_grad;
        finite = finite.logical_and(x_next.isfinite().all(1).to(finite.device())).logical_and(v.isfinite().to(finite.device()));
      }
      // Masked by selection, not by a product: alive · NaN would be NaN.
      const at::Tensor counted = alive.to(at::kBool).logical_and(finite.to(alive.device()));
      total = total + at::where(counted, v, at::zeros_like(v));
      {
        torch::NoGradGuard no_grad;
        at::Tensor cont;
        if (!config_.borrow_termination) cont = world.continues(x_next).to(at::kFloat) >= 0.5;
        else if (physics_) cont = physics_->terminated(x_next).logical_not();
        else throw std::invalid_argument("Dreaming: `borrow_termination` needs the real environment's physics");
        alive = alive * cont.to(at::kFloat).to(alive.device()) * finite.to(alive.dtype());
      }
      x = at::where(alive.unsqueeze(1).to(at::kBool), x_next, x_next.detach().nan_to_num());
    }
    return {total / static_cast<double>(H), finite};
  }

  Config config_;
  std::shared_ptr<const Physics> physics_;
  std::shared_ptr<WorldModel> own_world_;
  at::Generator generator_;
};

ATHLETES_REGISTER(ActorCriticUpdater, Dreaming, "Dreaming");

}  // namespace athletes
