// PPO's hand-written host kernels (HostMlp, HostNetworks, FlatAdamW::step_host) against libtorch's
// autograd, the reference: outputs, gradients of Alg. 2's losses, optimizer steps, and whole
// training iterations.
#include <catch2/catch.hpp>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include "algorithms/ppo/host_networks.hpp"
#include "algorithms/ppo/actor_critic.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "support/environments.hpp"
#include "support/training.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

double max_abs(const at::Tensor& x) { return x.numel() ? x.abs().max().item<double>() : 0.0; }

// ‖a − b‖∞ relative to the larger of ‖b‖∞ and 1e-3 (gradients of ~1e-4 still count).
double relative_error(const at::Tensor& a, const at::Tensor& b) {
  return max_abs(a.to(at::kDouble) - b.to(at::kDouble)) / std::max(max_abs(b), 1e-3);
}

at::Tensor flat_grad(const FlatAdamW& opt) {
  std::vector<at::Tensor> g;
  for (const auto& p : opt.parameters()) g.push_back(p.grad().defined() ? p.grad().reshape({-1}) : torch::zeros({p.numel()}));
  return torch::cat(g);
}

at::Tensor view(const float* p, std::int64_t n) { return torch::from_blob(const_cast<float*>(p), {n}, at::kFloat).clone(); }

struct Case {
  std::string env;
  Activation actor, critic;
  bool previous_action;
};

}  // namespace

TEST_CASE("HostNetworks' policy, values and loss gradients match autograd's", "[ppo][host]") {
  const std::vector<Case> cases = {{"CartPole-v1", Activation::tanh, Activation::leaky_relu, true},
                                   {"Acrobot-v1", Activation::relu, Activation::elu, false},
                                   {"Pendulum-v1", Activation::softplus, Activation::tanh, true},
                                   {"MountainCarContinuous-v0", Activation::elu, Activation::relu, false}};
  for (const auto& c : cases) {
    for (const double entropy_coef : {0.0, 0.05}) {
      DYNAMIC_SECTION(c.env << " entropy " << entropy_coef) {
        auto env = make_env("{type: " + c.env + ", num_envs: 2}");
        PPO::Config config;
        config.actor_hidden = {16, 8};
        config.critic_hidden = {12};
        config.actor_activation = c.actor;
        config.critic_activation = c.critic;
        config.critic_uses_previous_action = c.previous_action;
        config.initial_log_std = -0.3;
        ActorCritic n(config, env->spec(), torch::kCPU, nullptr);
        REQUIRE(n.host);
        HostNetworks& host = *n.host;
        torch::manual_seed(5);
        const std::int64_t N = 37, O = env->spec().observation_space.flat_size(), A = n.action_dim;
        auto obs = torch::randn({N, O});
        at::Tensor actions = n.discrete ? torch::randint(A, {N}, torch::kLong) : torch::randn({N, A});
        auto prev = n.encode_action(n.discrete ? torch::randint(A, {N}, torch::kLong) : torch::randn({N, A}));
        auto returns = torch::randn({N});
        auto advantages = torch::randn({N});

        // The forward passes.
        torch::NoGradGuard outer_no_grad;
        ActionDistribution now = n.policy(obs);
        const at::Tensor out = n.discrete ? now.logits : now.mean;
        CHECK(relative_error(view(host.policy(obs.data_ptr<float>(), N), N * A), out.reshape({-1})) < 1e-5);
        CHECK(relative_error(view(host.value(obs.data_ptr<float>(), prev.data_ptr<float>(), N), N), n.value(obs, prev)) < 1e-5);

        // π_old: the current policy moved a little, and log-probabilities off by up to ±0.6, so
        // ratios fall both inside and outside the clip range.
        ActionDistribution old;
        old.discrete = n.discrete;
        if (n.discrete) old.logits = now.logits + 0.3 * torch::randn_like(now.logits);
        else {
          old.mean = now.mean + 0.3 * torch::randn_like(now.mean);
          old.log_std = now.log_std - 0.2;
        }
        auto old_log_probs = (now.log_prob(actions) + 0.6 * (2 * torch::rand({N}) - 1)).contiguous();

        // Critic: autograd's gradient of the mean squared error.
        at::Tensor critic_reference;
        double critic_loss_reference;
        {
          torch::AutoGradMode grad_on(true);
          n.critic_optimizer->zero_grad();
          auto loss = torch::mse_loss(n.value(obs, prev), returns);
          loss.backward();
          critic_reference = flat_grad(*n.critic_optimizer);
          critic_loss_reference = loss.item<double>();
        }
        std::vector<float> critic_grad(static_cast<std::size_t>(n.critic_optimizer->size()));
        const double critic_loss =
            host.critic_gradient(obs.data_ptr<float>(), prev.data_ptr<float>(), returns.data_ptr<float>(), N, critic_grad.data());
        CHECK(critic_loss == Approx(critic_loss_reference).epsilon(1e-5));
        CHECK(relative_error(view(critic_grad.data(), n.critic_optimizer->size()), critic_reference) < 1e-4);

        // Actor: the clipped surrogate with entropy bonus and KL penalty, as Proximal writes it.
        const double clip = 0.2, kl_coef = 0.7;
        at::Tensor actor_reference;
        double loss_ref, entropy_ref, kl_ref, clip_ref;
        {
          torch::AutoGradMode grad_on(true);
          n.actor_optimizer->zero_grad();
          auto dist = n.policy(obs);
          auto ratio = (dist.log_prob(actions) - old_log_probs).exp();
          auto surrogate = torch::min(ratio * advantages, ratio.clamp(1 - clip, 1 + clip) * advantages);
          auto kl = old.kl(dist).mean();
          auto entropy = dist.entropy().mean();
          auto loss = -surrogate.mean() - entropy_coef * entropy + kl_coef * kl;
          loss.backward();
          actor_reference = flat_grad(*n.actor_optimizer);
          loss_ref = loss.item<double>();
          entropy_ref = entropy.item<double>();
          kl_ref = kl.item<double>();
          clip_ref = ((ratio - 1).abs() > clip).to(at::kFloat).mean().item<double>();
        }
        REQUIRE(clip_ref > 0.1);  // the clip is exercised
        REQUIRE(clip_ref < 0.9);
        at::Tensor old_policy = n.discrete ? torch::log_softmax(old.logits, 1).contiguous() : old.mean.contiguous();
        at::Tensor old_log_std = n.discrete ? at::Tensor() : old.log_std[0].contiguous();
        HostNetworks::Minibatch mb;
        mb.rows = N;
        mb.observations = obs.data_ptr<float>();
        if (n.discrete) mb.discrete_actions = actions.data_ptr<std::int64_t>();
        else mb.continuous_actions = actions.data_ptr<float>();
        mb.old_log_probs = old_log_probs.data_ptr<float>();
        mb.advantages = advantages.data_ptr<float>();
        mb.old_policy = old_policy.data_ptr<float>();
        mb.old_log_std = n.discrete ? nullptr : old_log_std.data_ptr<float>();
        std::vector<float> actor_grad(static_cast<std::size_t>(n.actor_optimizer->size()));
        const auto s = host.actor_gradient(mb, clip, entropy_coef, kl_coef, actor_grad.data());
        CHECK(s.loss == Approx(loss_ref).epsilon(1e-5).margin(1e-6));
        CHECK(s.entropy == Approx(entropy_ref).epsilon(1e-5));
        CHECK(s.kl == Approx(kl_ref).epsilon(1e-4).margin(1e-6));
        CHECK(s.clip_fraction == Approx(clip_ref));
        CHECK(relative_error(view(actor_grad.data(), n.actor_optimizer->size()), actor_reference) < 1e-4);

      }
    }
  }
}

TEST_CASE("FlatAdamW's host step is its tensor step", "[ppo][host][optim]") {
  auto make = [] {
    torch::manual_seed(3);
    return std::vector<torch::Tensor>{torch::randn({7, 5}).requires_grad_(), torch::randn({5}).requires_grad_()};
  };
  auto a = make(), b = make();
  FlatAdamW host(a, 1e-2, 0.1), reference(b, 1e-2, 0.1);
  for (int step = 0; step < 5; ++step) {
    auto g = torch::randn({40}) * (step + 1);
    std::vector<float> gradient(g.data_ptr<float>(), g.data_ptr<float>() + 40);
    const double clip = step % 2 ? 1.0 : 0.0;
    const double norm = host.step_host(gradient.data(), clip);
    b[0].mutable_grad() = g.narrow(0, 0, 35).reshape({7, 5}).clone();
    b[1].mutable_grad() = g.narrow(0, 35, 5).clone();
    const double reference_norm = reference.step(clip);
    CHECK(norm == Approx(reference_norm).epsilon(1e-6));
    for (int i = 0; i < 2; ++i) CHECK(relative_error(a[i].detach(), b[i].detach()) < 1e-6);
  }
}

TEST_CASE("PPO trains the same with host kernels as through autograd", "[ppo][host]") {
  // Two updates: the first rollout's actions agree exactly (same parameters, same random draws),
  // the first update's metrics to float32 rounding, and the policy after both closely.
  for (const std::string name : {"ppo/cartpole", "ppo/pendulum", "ppo/acrobot"}) {
    DYNAMIC_SECTION(name) {
      auto run_one = [&](bool host_kernels, std::vector<at::Tensor>& actions, std::vector<Metrics>& updates, TensorMap& state) {
        auto run = load_run(std::string(ATHLETES_SOURCE_DIR) + "/configs/" + name + ".yaml",
                            {"runner.progress_bar=false", "agent.host_kernels=" + std::string(host_kernels ? "true" : "false"),
                             "agent.updaters.0.entropy_coef=0.01", "agent.updaters.0.kl_coef=0.2"});
        Session session(run);
        updates = train_updates(session, run, 2, 3, &actions);
        session.agent().save(state, "");
      };
      std::vector<at::Tensor> host_actions, reference_actions;
      std::vector<Metrics> host_updates, reference_updates;
      TensorMap host_state, reference_state;
      run_one(true, host_actions, host_updates, host_state);
      run_one(false, reference_actions, reference_updates, reference_state);
      REQUIRE(host_actions.size() == reference_actions.size());
      // The first rollout (before any update) is identical.
      const std::size_t first_rollout = host_actions.size() / 2;
      for (std::size_t i = 0; i < first_rollout; ++i) {
        INFO("step " << i);
        if (host_actions[i].is_floating_point()) CHECK(relative_error(host_actions[i], reference_actions[i]) < 1e-5);
        else CHECK(torch::equal(host_actions[i], reference_actions[i]));
      }
      for (std::size_t u = 0; u < 2; ++u)
        for (const char* key : {"actor_loss", "critic_loss", "entropy", "kl", "clip_fraction"}) {
          INFO("update " << u << " " << key);
          // The first update sees identical data; the second data gathered by policies that differ
          // by rounding, so a few samples differ.
          const double tolerance = u == 0 ? 1e-3 : 0.1;
          CHECK(host_updates[u].at(key) == Approx(reference_updates[u].at(key)).epsilon(tolerance).margin(tolerance / 10));
        }
      for (const auto& key : {"actor.net.0.weight", "actor.net.2.weight", "critic.net.0.weight", "critic.net.4.bias"}) {
        INFO(key);
        REQUIRE(host_state.count(key));
        CHECK(relative_error(host_state.at(key), reference_state.at(key)) < 2e-2);
      }
    }
  }
}
