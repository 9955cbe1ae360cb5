#include "worlds/common/learned_world.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>
#include <stdexcept>

#include "athletes/numerics/allocator.hpp"
#include "athletes/interrupt.hpp"
#include "athletes/nn/module_state.hpp"
#include "athletes/progress.hpp"
#include "athletes/transition_buffer.hpp"

namespace athletes {
namespace {
constexpr std::int64_t kReleaseEverySteps = 10;  // SGD steps of one fit between checks of the free memory kept
}  // namespace

void Standardizer::fit(const at::Tensor& f, const std::vector<bool>& bounded) {
  torch::NoGradGuard no_grad;
  mean = f.mean(0);
  inv_std = 1.0 / f.std(0).clamp_min(1e-3);
  if (bounded.empty()) return;
  std::vector<std::uint8_t> flags(bounded.begin(), bounded.end());
  const at::Tensor keep = at::tensor(flags, at::kByte).to(at::kBool).to(f.device());
  mean = at::where(keep, at::zeros_like(mean), mean);
  inv_std = at::where(keep, at::ones_like(inv_std), inv_std);
}

LearnedWorld::LearnedWorld(const WorldTraining& training, BuildContext& ctx, bool raw_angles, std::int64_t degree)
    : training_(training), ctx_(ctx), generator_(at::make_generator<at::CPUGeneratorImpl>(ctx.seed)) {
  if (!ctx.env) throw std::invalid_argument("a world model needs the environment it models (build it inside an agent)");
  spec_ = *ctx.env;
  physics_ = ctx.physics;
  if (spec_.coordinates.size() == 0)
    throw std::invalid_argument(spec_.id + " has no generalised coordinates: a world model cannot be fitted to it");
  encoding_ = StateEncoding(spec_.coordinates, raw_angles, degree, training.drop_invariant_coordinates);
  n_ = static_cast<std::int64_t>(spec_.coordinates.size());
  u_dim_ = spec_.action_space.is_discrete() ? 1 : spec_.action_space.flat_size();
  dt_ = spec_.dt;
  options_ = at::TensorOptions()
                 .dtype(training.precision == Precision::float64 ? at::kDouble : at::kFloat)
                 .device(ctx.device);
  std::vector<bool> mask = StateEncoding::angle_mask(spec_.coordinates);
  std::vector<std::uint8_t> bytes(mask.begin(), mask.end());
  angle_mask_ = at::tensor(bytes, at::kByte).to(at::kBool).to(ctx.device);
  net_ = std::make_shared<ParameterTree>("dynamics");
  heads_ = std::make_shared<ParameterTree>("heads");
  head_encoding_ = training.head_features == HeadFeatures::base ? StateEncoding(spec_.coordinates, false, 1, training.drop_invariant_coordinates)
                                                                    : encoding_;
  const std::int64_t F = head_encoding_.size(), I = static_cast<std::int64_t>(head_encoding_.invariant.size());
  if (I > 0) invariant_columns_ = at::tensor(head_encoding_.invariant, at::kLong).to(ctx.device);
  reward_head_ = Mlp(*heads_, "reward", 2 * F + u_dim_ + I, training.reward_hidden, 1, Activation::relu, generator_);
  continue_head_ = Mlp(*heads_, "continue", F, training.reward_hidden, 1, Activation::relu, generator_);
  u_scale_ = at::ones({u_dim_}, options_);
  delta_scale_ = at::ones({2 * n_}, options_);
}

namespace {

std::vector<std::int64_t> widths_of(const Mlp& m) {
  std::vector<std::int64_t> w{m.layers.front().W.size(1)};
  for (const Dense& d : m.layers) w.push_back(d.W.size(0));
  return w;
}

}  // namespace

void LearnedWorld::finish_construction() {
  net_->to(options_.device(), options_.dtype().toScalarType());
  heads_->to(options_.device(), options_.dtype().toScalarType());
  optimizer_ = std::make_unique<FlatAdamW>(net_->in_order(), training_.lr, training_.weight_decay);
  head_optimizer_ = std::make_unique<FlatAdamW>(heads_->in_order(), training_.lr_reward, training_.weight_decay);
  if (training_.host_kernels && head_optimizer_->on_host()) {
    reward_host_ = std::make_unique<HostMlp>(widths_of(reward_head_), reward_head_.activation);
    continue_host_ = std::make_unique<HostMlp>(widths_of(continue_head_), continue_head_.activation);
    if (reward_host_->parameter_count() + continue_host_->parameter_count() != head_optimizer_->size())
      throw std::logic_error(spec_.id + ": the heads' parameters are not the layout HostMlp computes");
    head_gradient_.resize(static_cast<std::size_t>(head_optimizer_->size()));
  }
}

at::Tensor LearnedWorld::state_difference(const at::Tensor& a, const at::Tensor& b) const {
  const at::Tensor d = a - b;
  return at::where(angle_mask_, ops::wrap_angle(d), d);
}

void LearnedWorld::fit_normalization(const Transitions& all) {
  torch::NoGradGuard no_grad;
  features_.fit(encoding_.features(all.x), training_.standardize_bounded_features ? std::vector<bool>{} : encoding_.bounded_features());
  if (heads_have_own_features())
    head_standardizer_.fit(head_encoding_.features(all.x),
                           training_.standardize_bounded_features ? std::vector<bool>{} : head_encoding_.bounded_features());
  u_scale_ = all.u.std(0).clamp_min(1e-3);
  if (all.size() < 2) u_scale_ = at::ones_like(u_scale_);
  delta_scale_ = state_difference(all.x_next, all.x).std(0).clamp_min(1e-6);
}

at::Tensor LearnedWorld::dynamics(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const {
  return predict(x.to(options_), u.to(options_).reshape({x.size(0), u_dim_}), actor, ForwardMode{});
}

bool LearnedWorld::heads_have_own_features() const {
  return head_encoding_.raw_angles != encoding_.raw_angles || head_encoding_.degree != encoding_.degree;
}

at::Tensor LearnedWorld::head_features(const at::Tensor& x) const {
  return heads_have_own_features() ? head_standardizer_(head_encoding_.features(x)) : features_(encoding_.features(x));
}

at::Tensor LearnedWorld::invariant_change(const at::Tensor& x, const at::Tensor& x_next) const {
  // The change of a coordinate the features leave out, on the scale of its one-step changes.
  return (x_next.index_select(1, invariant_columns_) - x.index_select(1, invariant_columns_)) /
         delta_scale_.index_select(0, invariant_columns_);
}

at::Tensor LearnedWorld::head_input(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const {
  if (heads_on_host(x)) {
    const std::int64_t B = x.size(0), F = head_encoding_.size();
    const std::int64_t I = invariant_columns_.defined() ? invariant_columns_.numel() : 0;
    at::Tensor input = at::empty({B, 2 * F + u_dim_ + I}, x.options());
    host_features(x, input, 0);
    input.narrow(1, F, u_dim_).copy_(u / u_scale_);
    host_features(x_next, input, F + u_dim_);
    if (I > 0) input.narrow(1, 2 * F + u_dim_, I).copy_(invariant_change(x, x_next));
    return input;
  }
  if (invariant_columns_.defined()) return at::cat({head_features(x), u / u_scale_, head_features(x_next), invariant_change(x, x_next)}, 1);
  return at::cat({head_features(x), u / u_scale_, head_features(x_next)}, 1);
}

at::Tensor LearnedWorld::reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const {
  const auto xs = x.to(options_), us = u.to(options_).reshape({x.size(0), u_dim_}), xn = x_next.to(options_);
  const at::Tensor input = head_input(xs, us, xn);
  if (heads_on_host(input)) return host_head(*reward_host_, 0, input);
  return reward_head_(input).squeeze(1);
}

at::Tensor LearnedWorld::continues(const at::Tensor& x_next) const {
  const at::Tensor xn = x_next.to(options_);
  if (heads_on_host(xn)) {
    return host_head(*continue_host_, reward_host_->parameter_count(), host_features(xn)).sigmoid_();
  }
  const at::Tensor input = head_features(xn);
  return at::sigmoid(continue_head_(input)).squeeze(1);
}

at::Tensor LearnedWorld::one_step_error(const Transitions& data, const Actor* actor) const {
  torch::NoGradGuard no_grad;
  const Transitions d = data.to(options_);
  return state_difference(predict(d.x, d.u.reshape({d.size(), u_dim_}), actor, ForwardMode{}), d.x_next).pow(2).mean(0);
}

at::Tensor LearnedWorld::autograd_dynamics_loss(Transitions& batch, const Actor* actor, TrainingDiagnostics& diagnostics,
                                                Metrics& extra, std::int64_t& non_finite_rows) const {
  const ForwardMode mode{true, &generator_, &diagnostics};
  // The penalty joins the loss of the forward pass it came from only: a skipped step's or a
  // discarded pass's (with its non-finite rows) would bring their NaN into this gradient. The
  // statistics' sums go on accumulating for the metrics.
  diagnostics.penalty = at::Tensor();
  at::Tensor pred = predict(batch.x, batch.u, actor, mode);
  at::Tensor error = state_difference(pred, batch.x_next) / delta_scale_;
  // Non-finite predictions (a singular mass matrix, an overflow) are counted and left out: the
  // step is recomputed on the finite rows, so no NaN reaches the gradient.
  const at::Tensor finite = error.detach().isfinite().all(1);
  const std::int64_t good = finite.sum().item<std::int64_t>();
  if (good < batch.size()) {
    non_finite_rows += batch.size() - good;
    if (good == 0) return {};
    batch = batch.rows(finite.nonzero().squeeze(1));
    diagnostics.penalty = at::Tensor();
    pred = predict(batch.x, batch.u, actor, mode);
    error = state_difference(pred, batch.x_next) / delta_scale_;
  }
  at::Tensor loss = training_.huber_delta ? at::huber_loss(error, at::zeros_like(error), at::Reduction::Mean, *training_.huber_delta)
                                          : error.pow(2).mean();
  at::Tensor more = extra_loss(batch, diagnostics, extra);
  return more.defined() ? loss + more : loss;
}

std::int64_t LearnedWorld::flat_offset(const at::Tensor& parameter) const {
  std::int64_t offset = 0;
  for (const auto& p : net_->in_order()) {
    if (p.unsafeGetTensorImpl() == parameter.unsafeGetTensorImpl()) return offset;
    offset += p.numel();
  }
  throw std::logic_error(spec_.id + ": a parameter that is not among the world model's dynamics parameters");
}

std::optional<std::pair<double, at::Tensor>> LearnedWorld::dynamics_gradient(const Transitions& data, const Actor* actor,
                                                                             bool on_host, bool row_table) {
  if (!fitted_ && training_.normalize) {
    fit_normalization(data.to(options_));
    fitted_ = true;
  }
  Transitions batch = data.to(options_);
  batch.u = batch.u.reshape({batch.size(), u_dim_});
  if (on_host) {
    if (!fits_on_host() || !options_.device().is_cpu()) return std::nullopt;
    at::Tensor gradient = at::zeros({optimizer_->size()}, options_);
    at::Tensor rows;
    if (row_table) {
      // The table made over the batch in reverse order and gathered back, as update() gathers
      // each batch's rows from the table of all the data.
      const at::Tensor reverse = at::arange(batch.size() - 1, -1, -1, at::kLong);
      const at::Tensor table = host_fit_rows(batch.rows(reverse), actor);
      if (table.defined()) rows = table.index_select(0, reverse);
    }
    const auto step = host_dynamics_step(batch, actor, gradient, rows);
    if (!step) return std::nullopt;
    return std::make_pair(step->loss, gradient);
  }
  TrainingDiagnostics diagnostics;
  Metrics extra;
  std::int64_t non_finite = 0;
  const at::Tensor loss = autograd_dynamics_loss(batch, actor, diagnostics, extra, non_finite);
  if (!loss.defined()) return std::nullopt;
  optimizer_->zero_grad();
  loss.backward();
  std::vector<at::Tensor> grads;
  for (const auto& p : net_->in_order())
    grads.push_back(p.grad().defined() ? p.grad().reshape({-1}) : at::zeros({p.numel()}, p.options()));
  return std::make_pair(loss.item<double>(), at::cat(grads));
}

Metrics LearnedWorld::update(const TransitionBuffer& data, const Actor* actor) {
  if (data.size() == 0) return {};
  if (!fitted_ && training_.normalize) {
    fit_normalization(data.all().to(options_));
    fitted_ = true;
  }
  // SINDy-like models fit their dynamics in closed form here; the loop then trains the heads only.
  const std::optional<Metrics> closed_form = fit_dynamics(data.all().to(options_));
  termination_weight_ = continuation_weight_ = 1.0;
  if (training_.balance_continues) {
    const double n = static_cast<double>(data.size());
    const double ended = (data.all().continues < 0.5).sum().item<double>();
    if (ended > 0 && ended < n) {
      termination_weight_ = 0.5 * n / ended;
      continuation_weight_ = 0.5 * n / (n - ended);
    }
  }
  double dynamics_loss = 0, reward_loss = 0, continue_loss = 0, grad_norm = 0;
  std::int64_t non_finite_rows = 0, skipped = 0, steps = 0;
  Metrics extra_sum;
  // Kept across a skipped step: what its forward passes reported joins the next step's.
  TrainingDiagnostics diagnostics;
  // The host kernels take the step where the model has them (CPU float32 parameters).
  at::Tensor host_gradient;
  at::Tensor row_table;  // what the host steps share, one row per stored transition
  const bool rollouts = !closed_form && training_.rollout_steps > 1;
  std::optional<RolloutData> chains;
  if (rollouts) chains.emplace(rollout_data(data.all()));
  if (!closed_form && !rollouts && training_.host_kernels && optimizer_->on_host() && fits_on_host()) {
    host_gradient = at::zeros({optimizer_->size()}, at::kFloat);
    row_table = host_fit_rows(data.all().to(options_), actor);
  }
  Progress progress("world-model fit", training_.num_sgd_iters, "SGD steps");
  for (std::int64_t it = 0; it < training_.num_sgd_iters; ++it) {
    throw_if_interrupted();
    progress.advance(it);
    // The freed pages jemalloc keeps (athletes/numerics/allocator.hpp) are reused only by what fits them:
    // a fit of thousands of steps (bench/world_accuracy's 3000) grew without bound — an RK4
    // LNNc by ~2.4 MB a step, Acrobot's full-mode fit to 23.8 GB. Runners bound them between
    // iterations; a long fit checks every so many steps too.
    if (it > 0 && it % kReleaseEverySteps == 0) release_free_memory();
    // As TransitionBuffer::sample, keeping the rows drawn.
    const at::Tensor rows = at::randint(data.size(), {training_.batch_size}, generator_, at::kLong);
    Transitions batch = data.all().rows(rows).to(options_);
    batch.u = batch.u.reshape({batch.size(), u_dim_});
    std::optional<HostStep> host;
    if (host_gradient.defined()) {
      host_gradient.zero_();
      host = host_dynamics_step(batch, actor, host_gradient, row_table.defined() ? row_table.index_select(0, rows) : at::Tensor());
    }
    if (host) {
      const double norm = host_gradient.norm().item<double>();
      if (std::isfinite(norm)) {
        optimizer_->step_host(host_gradient.data_ptr<float>(), training_.max_grad_norm);
        grad_norm += norm;
        dynamics_loss += host->loss;
        ++steps;
        for (const auto& [k, v] : host->metrics) extra_sum[k] += v;
      } else {
        ++skipped;
      }
    } else if (!closed_form) {
      Metrics extra;
      at::Tensor loss = rollouts ? autograd_rollout_loss(*chains, rows, actor, diagnostics, extra, non_finite_rows)
                                 : autograd_dynamics_loss(batch, actor, diagnostics, extra, non_finite_rows);
      if (!loss.defined()) {
        ++skipped;
        continue;
      }
      diagnostics = {};
      for (const auto& [k, v] : extra) extra_sum[k] += v;
      optimizer_->zero_grad();
      loss.backward();
      double norm = 0;
      if (optimizer_->step_if_finite(training_.max_grad_norm, &norm)) {
        grad_norm += norm;
        dynamics_loss += loss.item<double>();
        ++steps;
      } else {
        ++skipped;
      }
    }
    if ((training_.learn_reward || training_.learn_continue) && reward_host_) {
      host_heads_step(batch, reward_loss, continue_loss);
    } else if (training_.learn_reward || training_.learn_continue) {
      at::Tensor head_loss = at::zeros({}, options_);
      if (training_.learn_reward) {
        auto r = reward_head_(head_input(batch.x, batch.u, batch.x_next)).squeeze(1);
        auto l = torch::mse_loss(r, batch.reward);
        reward_loss += l.item<double>();
        head_loss = head_loss + l;
      }
      if (training_.learn_continue) {
        const at::Tensor o = continue_head_(head_features(batch.x_next)).squeeze(1), y = batch.continues;
        const at::Tensor w = at::where(y < 0.5, at::full_like(y, termination_weight_), at::full_like(y, continuation_weight_));
        const at::Tensor per_row = training_.continue_loss == ContinueLoss::cross_entropy ? at::softplus(o) - y * o
                                                                                             : (at::sigmoid(o) - y).pow(2);
        auto l = (w * per_row).mean();
        continue_loss += l.item<double>();
        head_loss = head_loss + l;
      }
      head_optimizer_->zero_grad();
      head_loss.backward();
      head_optimizer_->step_if_finite(training_.max_grad_norm);
    }
  }
  ++updates_;
  const double iters = std::max<double>(1.0, static_cast<double>(training_.num_sgd_iters.value));
  const double s = std::max<double>(1.0, static_cast<double>(steps));
  Metrics m = closed_form ? *closed_form
                          : Metrics{{"dynamics_loss", dynamics_loss / s},
                                    {"grad_norm", grad_norm / s},
                                    {"non_finite_rows", static_cast<double>(non_finite_rows)},
                                    {"skipped_steps", static_cast<double>(skipped)}};
  m["buffer_size"] = static_cast<double>(data.size());
  if (training_.learn_reward) m["reward_loss"] = reward_loss / iters;
  if (training_.learn_continue) m["continue_loss"] = continue_loss / iters;
  for (const auto& [k, v] : extra_sum) m[k] = v / iters;
  return m;
}

void LearnedWorld::save(TensorMap& out, const std::string& prefix) const {
  save_module(*net_, out, prefix + "dynamics.");
  save_module(*heads_, out, prefix + "heads.");
  optimizer_->save(out, prefix + "optimizer.");
  head_optimizer_->save(out, prefix + "head_optimizer.");
  out[prefix + "generator"] = generator_.get_state();
  out[prefix + "counters"] = at::tensor({updates_, static_cast<std::int64_t>(fitted_)}, at::kLong);
  if (fitted_) {
    out[prefix + "norm.feature_mean"] = features_.mean.cpu();
    out[prefix + "norm.feature_inv_std"] = features_.inv_std.cpu();
    if (heads_have_own_features()) {
      out[prefix + "norm.head_feature_mean"] = head_standardizer_.mean.cpu();
      out[prefix + "norm.head_feature_inv_std"] = head_standardizer_.inv_std.cpu();
    }
  }
  out[prefix + "norm.u_scale"] = u_scale_.cpu();
  out[prefix + "norm.delta_scale"] = delta_scale_.cpu();
}

void LearnedWorld::load(const TensorMap& in, const std::string& prefix) {
  load_module(*net_, in, prefix + "dynamics.");
  load_module(*heads_, in, prefix + "heads.");
  optimizer_->load(in, prefix + "optimizer.");
  head_optimizer_->load(in, prefix + "head_optimizer.");
  generator_.set_state(require(in, prefix + "generator"));
  auto c = require(in, prefix + "counters");
  updates_ = c[0].item<std::int64_t>();
  fitted_ = c[1].item<std::int64_t>() != 0;
  if (fitted_) {
    features_.mean = require(in, prefix + "norm.feature_mean").to(options_);
    features_.inv_std = require(in, prefix + "norm.feature_inv_std").to(options_);
    if (heads_have_own_features()) {
      head_standardizer_.mean = require(in, prefix + "norm.head_feature_mean").to(options_);
      head_standardizer_.inv_std = require(in, prefix + "norm.head_feature_inv_std").to(options_);
    }
  }
  u_scale_ = require(in, prefix + "norm.u_scale").to(options_);
  delta_scale_ = require(in, prefix + "norm.delta_scale").to(options_);
}

}  // namespace athletes
