// The dreaming update (thesis Alg. 4, §3): imagined rollouts of the current actor through a
// differentiable world model, maximising the critic's values along them.
//
//   for N iterations:
//     sample B start states; v_b = 0
//     for h = 1..H:  a = π_θ(o) + ε (reparameterised; straight-through Gumbel-softmax for
//                    discrete actions);  x = M.dynamics(x, a);  v_b += v_φ(o(x), a)
//     loss = −mean_b(v_b / H);  step the actor's optimizer only
//
// What π and v are is the agent family's (Dreamable): PPO's critic sees the action that led to
// each state (Eq. 3.3); SAC's values a state by its critics at its policy's action there. Values
// after an imagined termination are masked, the termination being the world model's continue
// head (Alg. 6) unless `borrow_termination` takes the real rule. A trajectory that leaves the
// numbers (a diverging model) is dropped before its values enter the loss: its chunk is imagined
// again without it, so no NaN reaches the actor's gradient, and a step whose gradient is still
// non-finite is skipped and counted. The world model comes from the update context (Dyna passes
// its own) or from the config's `world_model` (e.g. GroundTruth, the thesis's Fig. 4.1). Batches
// are cut into chunks whose gradients are accumulated, so the graph stays bounded.
//
// Guards against exploiting the model (each off by default, the thesis's Alg. 4 as printed):
// `support_margin` counts values only while the imagined state stays inside the range of the data
// the model was fitted on (the update context's support, widened by margin × extent); `from_imagined:
// false` dreams from real data only; `when_model_distrusted: false` skips dreaming while the
// owner's gate distrusts the model; `clip_critic_action` gives the critic the action the
// environment would apply; `kl_coef` adds KL(π_before ‖ π_θ) on the start states (a trust region
// around the policy the update began with) and `lr` gives the actor its own learning rate here
// (scaled, as the owner's learning rates are, by the update context's trust in the model);
// `stop_actor_derivatives` holds the actor's derivatives inside a full-mode model's Lagrangian
// constant, so the gradient reaches the actor through its actions only.
#include "algorithms/dreaming/dreaming.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>

#include "athletes/interrupt.hpp"
#include "athletes/optim/flat_adamw.hpp"
#include "athletes/physics.hpp"
#include "athletes/progress.hpp"

namespace athletes {
namespace {

// The states whose values count: the data's range widened by margin × extent per entry (an
// extent of 0 still leaves margin × 1e-3); undefined bounds where no support applies.
struct Support {
  at::Tensor low, high;            // where values count (support_margin), undefined: anywhere
  at::Tensor data_low, data_high;  // the data's own range, for the diagnostics
};

// What the dreamed states and the critic's values there looked like: the share of states
// outside the data's range and the values' range, beside the range of the returns the critic
// was fitted to (values far outside it are the critic's extrapolation, not its knowledge).
struct Diagnostics {
  double states = 0, outside = 0, value_min = INFINITY, value_max = -INFINITY, disagreement = 0;
  void see(const at::Tensor& x_next, const at::Tensor& v, const at::Tensor& alive, const Support& s) {
    const at::Tensor counted = alive.to(at::kBool);
    const std::int64_t c = counted.sum().item<std::int64_t>();
    if (c == 0) return;
    const at::Tensor out = (x_next < s.data_low).logical_or(x_next > s.data_high).any(1).logical_and(counted);
    states += static_cast<double>(c);
    outside += static_cast<double>(out.sum().item<std::int64_t>());
    const at::Tensor vc = v.masked_select(counted);
    value_min = std::min(value_min, vc.min().item<double>());
    value_max = std::max(value_max, vc.max().item<double>());
  }
  void see_disagreement(const at::Tensor& d, const at::Tensor& live) {
    disagreement += d.masked_select(live.to(d.device())).to(at::kDouble).nan_to_num(0.0, 1e30, 1e30).sum().item<double>();
  }
  void report(Metrics& m, const at::Tensor& returns) const {
    if (states == 0) return;
    if (disagreement > 0) m["disagreement"] = disagreement / states;
    m["outside_support"] = outside / states;
    m["value_min"] = value_min;
    m["value_max"] = value_max;
    if (returns.defined()) {
      m["fitted_return_min"] = returns.min().item<double>();
      m["fitted_return_max"] = returns.max().item<double>();
    }
  }
};

struct Imagined {
  at::Tensor value;   // [B] Σ_h alive_h · v(o_h, a_h) / H
  at::Tensor finite;  // [B] bool: every imagined state and value of the trajectory is a number
};

// A step with the optimizer's own moments at the dreaming learning rate.
bool step_shared(FlatAdamW& optimizer, double lr, double max_grad_norm) {
  const double before = optimizer.lr();
  optimizer.set_lr(lr);
  const bool stepped = optimizer.step_if_finite(max_grad_norm);
  optimizer.set_lr(before);
  return stepped;
}

}  // namespace

struct Dreamer::State {
  DreamingConfig config;
  std::shared_ptr<const Physics> physics;
  std::shared_ptr<WorldModel> own_world;
  at::Generator generator;
  FlatAdamW::Moments moments;  // own_optimizer_state's (undefined until the first update)

  Support support_of(const UpdateContext& context, const at::Tensor& states) const {
    Support s;
    s.data_low = context.support_low.defined() ? context.support_low : std::get<0>(states.min(0));
    s.data_high = context.support_high.defined() ? context.support_high : std::get<0>(states.max(0));
    s.data_low = s.data_low.to(states.options());
    s.data_high = s.data_high.to(states.options());
    if (config.support_margin) {
      const at::Tensor width = (s.data_high - s.data_low).clamp_min(1e-3) * config.support_margin->value;
      s.low = s.data_low - width;
      s.high = s.data_high + width;
    }
    return s;
  }

  Imagined imagine(const Dreamable& agent, WorldModel& world, at::Tensor x, const Support& support, Diagnostics& seen) {
    const std::int64_t H = config.horizon;
    at::Tensor total = torch::zeros({x.size(0)}, torch::TensorOptions().dtype(at::kFloat).device(x.device()));
    at::Tensor alive = torch::ones_like(total);
    at::Tensor finite = torch::ones({x.size(0)}, torch::TensorOptions().dtype(at::kBool).device(x.device()));
    for (std::int64_t h = 0; h < H; ++h) {
      const Dreamable::Choice choice = agent.choose(x, config.action_noise, world.takes_actor_jet(), generator);
      const Actor* inside = choice.inside.get();
      std::optional<ActorWithConstantDerivatives> constant_derivatives;
      if (config.stop_actor_derivatives) inside = &constant_derivatives.emplace(*inside);
      const Prediction predicted = world.predict(x, choice.input.to(x.scalar_type()), inside);
      const at::Tensor x_next = predicted.next.to(x.scalar_type());
      const at::Tensor critic_action = config.clip_critic_action && choice.applied.defined() ? choice.applied : choice.action;
      const at::Tensor v = agent.value(x_next, critic_action);
      {
        torch::NoGradGuard no_grad;
        finite = finite.logical_and(x_next.isfinite().all(1).to(finite.device())).logical_and(v.isfinite().to(finite.device()));
        const at::Tensor live = alive.to(at::kBool).logical_and(finite.to(alive.device()));
        seen.see(x_next.detach(), v.detach(), live, support);
        if (support.low.defined()) {  // a state outside the support ends what counts of the trajectory
          const at::Tensor in_support = (x_next >= support.low).logical_and(x_next <= support.high).all(1);
          alive = alive * in_support.to(alive.dtype());
        }
        if (predicted.disagreement.defined()) {
          seen.see_disagreement(predicted.disagreement.detach(), live);
          if (config.max_disagreement) {  // so does a step the members disagree on
            const at::Tensor agreed = predicted.disagreement.detach().le(config.max_disagreement->value);
            alive = alive * agreed.to(alive.device()).to(alive.dtype());
          }
        }
      }
      // Masked by selection, not by a product: alive · NaN would be NaN.
      const at::Tensor counted = alive.to(at::kBool).logical_and(finite.to(alive.device()));
      total = total + at::where(counted, v, at::zeros_like(v));
      {
        torch::NoGradGuard no_grad;
        at::Tensor cont;
        if (!config.borrow_termination) cont = world.continues(x_next).to(at::kFloat) >= 0.5;
        else if (physics) cont = physics->terminated(x_next).logical_not();
        else throw std::invalid_argument("Dreaming: `borrow_termination` needs the real environment's physics");
        alive = alive * cont.to(at::kFloat).to(alive.device()) * finite.to(alive.dtype());
      }
      x = at::where(alive.unsqueeze(1).to(at::kBool), x_next, x_next.detach().nan_to_num());
    }
    return {total / static_cast<double>(H), finite};
  }
};

Dreamer::Dreamer(const DreamingConfig& c, BuildContext& ctx)
    : state_(std::make_unique<State>(State{c, ctx.physics, nullptr, at::make_generator<at::CPUGeneratorImpl>(ctx.seed), {}})) {
  if (!c.world_model.empty()) {
    BuildContext child = ctx.child("world_model");
    state_->own_world = c.world_model.build(child);
  }
}

Dreamer::~Dreamer() = default;
Dreamer::Dreamer(Dreamer&&) noexcept = default;

const DreamingConfig& Dreamer::config() const { return state_->config; }

Metrics Dreamer::update(const Dreamable& agent, const DreamStarts& b, const UpdateContext& context) {
  State& s = *state_;
  const DreamingConfig& config = s.config;
  WorldModel* world = context.world_model ? context.world_model : s.own_world.get();
  if (!world) throw std::invalid_argument("Dreaming needs a world model: run it inside Dyna or give it `world_model:`");
  if (!b.states.defined()) throw std::invalid_argument("Dreaming needs the generalised states of a physical environment");
  // Nothing to dream (no iterations asked, another batch's turn, a distrusted model): no values
  // to report either (a mean over no iterations would be NaN, which the runner stops on).
  if (config.num_sgd_iters == 0 || (context.imagined && !config.from_imagined) || (!context.model_trusted && !config.when_model_distrusted))
    return {{"skipped_updates", 1.0}};
  if (config.stop_actor_derivatives && !world->takes_actor_jet())
    throw std::invalid_argument("Dreaming's `stop_actor_derivatives` needs a world model that takes the actor's derivatives "
                                "(LNNc in full mode with closed-form derivatives); this one takes none, so it would change nothing");
  const std::int64_t N = b.states.size(0);
  const std::int64_t M = config.batch_size.value == 0 ? N : std::min<std::int64_t>(config.batch_size.value, N);
  const Support support = s.support_of(context, b.states);
  Diagnostics seen;
  // π at the start states before this update (the trust region's centre).
  const std::unique_ptr<Dreamable::Snapshot> before = config.kl_coef > 0 ? agent.snapshot(b.observations) : nullptr;
  FlatAdamW& optimizer = agent.actor_optimizer();
  // The owner scales the optimizer's rate by its trust in the model; an own rate scales alike.
  const double lr = config.lr ? config.lr->value * context.trust : optimizer.lr();
  if (config.own_optimizer_state && !s.moments.exp_avg.defined()) s.moments = optimizer.fresh_moments();
  FlatAdamW::Moments* own = config.own_optimizer_state ? &s.moments : nullptr;
  double first = NAN, last = NAN, loss_sum = 0, kl_sum = 0;
  std::int64_t dropped = 0, skipped = 0;
  Progress progress("dreaming", config.num_sgd_iters, "iterations");
  for (std::int64_t it = 0; it < config.num_sgd_iters; ++it) {
    throw_if_interrupted();
    const at::Tensor rows = M == N ? at::Tensor() : at::randperm(N, s.generator, at::kLong).narrow(0, 0, M);
    optimizer.zero_grad();
    double value_sum = 0;
    for (std::int64_t start = 0; start < M; start += config.chunk_size) {
      const std::int64_t size = std::min<std::int64_t>(config.chunk_size, M - start);
      at::Tensor chunk = rows.defined() ? rows.narrow(0, start, size).to(b.states.device())
                                        : at::arange(start, start + size, at::TensorOptions().dtype(at::kLong).device(b.states.device()));
      at::Tensor x = b.states.index_select(0, chunk);
      Imagined im = s.imagine(agent, *world, x, support, seen);
      // A diverged trajectory's graph holds non-finite numbers that a zero mask does not keep
      // out of the backward pass (0 · NaN), so the chunk is imagined again without it.
      for (int attempt = 0; attempt < 2 && !im.finite.all().item<bool>(); ++attempt) {
        const at::Tensor keep = im.finite.nonzero().squeeze(1);
        dropped += x.size(0) - keep.size(0);
        x = x.index_select(0, keep.to(x.device()));
        chunk = chunk.index_select(0, keep.to(chunk.device()));
        im = x.size(0) > 0 ? s.imagine(agent, *world, x, support, seen) : Imagined{};
        if (x.size(0) == 0) break;
      }
      if (!im.value.defined()) continue;
      const at::Tensor v = at::where(im.finite.to(im.value.device()), im.value, at::zeros_like(im.value));
      at::Tensor loss = -v.sum() / static_cast<double>(M);
      if (before) {
        const at::Tensor kl = before->kl(chunk, b.observations.index_select(0, chunk.to(b.observations.device()))).sum() / static_cast<double>(M);
        kl_sum += kl.item<double>();
        loss = loss + config.kl_coef.value * kl;
      }
      loss.backward();
      value_sum += v.sum().item<double>();
    }
    const bool stepped = own ? optimizer.step_if_finite(config.max_grad_norm, *own, lr) : step_shared(optimizer, lr, config.max_grad_norm);
    if (!stepped) ++skipped;
    const double mean_value = value_sum / static_cast<double>(M);
    if (it == 0) first = mean_value;
    last = mean_value;
    loss_sum += -mean_value;
    progress.advance(it + 1);
  }
  agent.clear_critic_gradients();
  const double iters = std::max<double>(1.0, static_cast<double>(config.num_sgd_iters.value));
  Metrics m{{"loss", loss_sum / iters}, {"value_first", first}, {"value_last", last}, {"kl", kl_sum / iters},
            {"diverged_trajectories", static_cast<double>(dropped)}, {"skipped_steps", static_cast<double>(skipped)}};
  seen.report(m, b.fitted_returns);
  return m;
}

void Dreamer::save(TensorMap& out, const std::string& prefix) const {
  out[prefix + "generator"] = state_->generator.get_state();
  const FlatAdamW::Moments& moments = state_->moments;
  if (moments.exp_avg.defined()) {
    out[prefix + "moments.exp_avg"] = moments.exp_avg.cpu().clone();
    out[prefix + "moments.exp_avg_sq"] = moments.exp_avg_sq.cpu().clone();
    out[prefix + "moments.steps"] = at::scalar_tensor(moments.steps, at::kLong);
  }
  if (state_->own_world) state_->own_world->save(out, prefix + "world_model.");
}

void Dreamer::load(const TensorMap& in, const std::string& prefix) {
  state_->generator.set_state(require(in, prefix + "generator"));
  if (auto it = in.find(prefix + "moments.exp_avg"); it != in.end()) {
    state_->moments.exp_avg = it->second.clone();
    state_->moments.exp_avg_sq = require(in, prefix + "moments.exp_avg_sq").clone();
    state_->moments.steps = require(in, prefix + "moments.steps").item<std::int64_t>();
  }
  if (state_->own_world) state_->own_world->load(in, prefix + "world_model.");
}

}  // namespace athletes
