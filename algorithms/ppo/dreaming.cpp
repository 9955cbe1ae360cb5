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
// termination are masked. The world model comes from the update context (Dyna passes its own)
// or from this updater's `world_model` (e.g. GroundTruth, the thesis's Fig. 4.1). Batches are cut
// into chunks whose gradients are accumulated, so the graph stays bounded.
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
    bool model_termination = false;  // true: the world model's continue head; false: the real rule
    Spec<WorldModel> world_model;    // used when the update context carries none
    std::string metrics_prefix = "Dreaming";  // its metrics as Dreaming.loss, ...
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
    const PolicyActor view(n);
    const Actor* actor = &view;
    double first = NAN, last = NAN, loss_sum = 0;
    for (std::int64_t it = 0; it < config_.num_sgd_iters; ++it) {
      throw_if_interrupted();
      const at::Tensor rows = M == N ? at::Tensor() : at::randperm(N, generator_, at::kLong).narrow(0, 0, M);
      n.actor_optimizer->zero_grad();
      double value_sum = 0;
      for (std::int64_t start = 0; start < M; start += config_.chunk_size) {
        const std::int64_t size = std::min<std::int64_t>(config_.chunk_size, M - start);
        at::Tensor x = rows.defined() ? b.states.index_select(0, rows.narrow(0, start, size).to(b.states.device()))
                                      : b.states.narrow(0, start, size);
        const at::Tensor v = imagine(n, *world, actor, x);  // [size] Σ_h v / H
        const at::Tensor loss = -v.sum() / static_cast<double>(M);
        loss.backward();
        value_sum += v.sum().item<double>();
      }
      n.actor_optimizer->step(config_.max_grad_norm);
      const double mean_value = value_sum / static_cast<double>(M);
      if (it == 0) first = mean_value;
      last = mean_value;
      loss_sum += -mean_value;
    }
    n.critic_optimizer->zero_grad();  // the critic was only a path for the gradient
    const double iters = std::max<double>(1.0, static_cast<double>(config_.num_sgd_iters.value));
    return {{"loss", loss_sum / iters}, {"value_first", first}, {"value_last", last}};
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
  // Σ_h alive_h · v(o_h, a_h) / H for imagined rollouts from x.
  at::Tensor imagine(const ActorCritic& n, WorldModel& world, const Actor* actor, at::Tensor x) {
    const std::int64_t H = config_.horizon;
    at::Tensor total = torch::zeros({x.size(0)}, torch::TensorOptions().dtype(at::kFloat).device(x.device()));
    at::Tensor alive = torch::ones_like(total);
    for (std::int64_t h = 0; h < H; ++h) {
      const ActionDistribution dist = n.policy(n.observe_states(x));
      at::Tensor action, u;
      if (n.discrete) {
        action = dist.rsample_straight_through(generator_);  // one-hot forward, relaxed gradient
        u = athletes::physical_input(n.spec, action);
      } else {
        auto noise = torch::randn(dist.mean.sizes(), generator_, torch::TensorOptions().dtype(at::kFloat)).to(dist.mean.device());
        action = dist.mean + config_.action_noise.value * noise;
        u = n.clip_to_box(action);
      }
      const at::Tensor x_next = world.dynamics(x, u.to(x.scalar_type()), actor).to(x.scalar_type());
      const at::Tensor v = n.value(n.observe_states(x_next), n.encode_action(action));
      total = total + alive * v;
      {
        torch::NoGradGuard no_grad;
        at::Tensor cont;
        if (config_.model_termination || !physics_) cont = world.continues(x_next).to(at::kFloat);
        else cont = 1.0 - physics_->terminated(x_next).to(at::kFloat);
        // A state outside the numbers (a diverging model) ends the imagined episode too.
        cont = cont * x_next.isfinite().all(1).to(at::kFloat);
        alive = alive * cont.to(alive.device());
      }
      x = at::where(alive.unsqueeze(1).to(at::kBool), x_next, x_next.detach().nan_to_num());
    }
    return total / static_cast<double>(H);
  }

  Config config_;
  std::shared_ptr<const Physics> physics_;
  std::shared_ptr<WorldModel> own_world_;
  at::Generator generator_;
};

ATHLETES_REGISTER(ActorCriticUpdater, Dreaming, "Dreaming");

}  // namespace athletes
