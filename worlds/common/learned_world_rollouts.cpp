// The multi-step (rollout) loss of a learned world model's fit (training.rollout_steps): the
// model rolled out on its own predictions along the recorded episodes, as update() takes it.
#include <torch/torch.h>

#include "athletes/state_range.hpp"
#include "athletes/transition_buffer.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/common/transition_chains.hpp"

namespace athletes {

LearnedWorld::RolloutData LearnedWorld::rollout_data(const Transitions& all) const {
  const StateRange range = widened_range(at::cat({all.x, all.x_next}).to(at::kCPU, at::kDouble), training_.rollout_range_margin);
  return {all, successor_rows(all), range.low.to(options_), range.high.to(options_)};
}

at::Tensor LearnedWorld::autograd_rollout_loss(const RolloutData& data, at::Tensor starts, const Actor* actor,
                                               TrainingDiagnostics& diagnostics, Metrics& extra, std::int64_t& non_finite_rows) const {
  const ForwardMode mode{true, &generator_, &diagnostics};
  const std::int64_t horizon = training_.rollout_steps;
  // A second pass runs without the rollouts that met a non-finite prediction: dropping their rows
  // from a graph that holds them would still carry 0 · NaN into the parameters' gradients.
  for (int pass = 0; pass < 2 && starts.numel() > 0; ++pass) {
    diagnostics.penalty = at::Tensor();
    at::Tensor rows = starts;                        // each running rollout's current row of the data
    at::Tensor origin = at::arange(starts.numel());  // and its index among the starts
    at::Tensor x = data.all.x.index_select(0, rows.to(data.all.x.device())).to(options_);
    std::vector<at::Tensor> errors;  // per step [running, 2N]
    at::Tensor failed;
    for (std::int64_t k = 0; k < horizon; ++k) {
      const Transitions step = data.all.rows(rows).to(options_);
      const at::Tensor predicted = predict(x, step.u.reshape({step.size(), u_dim_}), actor, mode);
      const at::Tensor error = state_difference(predicted, step.x_next) / delta_scale_;
      const at::Tensor finite = error.detach().isfinite().all(1).cpu();
      if (!finite.all().item<bool>()) {
        failed = origin.masked_select(finite.logical_not());
        break;
      }
      errors.push_back(error);
      if (k + 1 == horizon) break;
      // On along the episode where it goes on and the state is still within the data's range.
      const at::Tensor inside = predicted.detach().ge(data.low).logical_and(predicted.detach().le(data.high)).all(1).cpu();
      const at::Tensor following = data.successors.index_select(0, rows);
      const at::Tensor going = following.ge(0).logical_and(inside).nonzero().squeeze(1);
      if (going.numel() == 0) break;
      rows = following.index_select(0, going);
      origin = origin.index_select(0, going);
      x = predicted.index_select(0, going.to(predicted.device()));
      if (training_.rollout_gradient == RolloutGradient::per_step) x = x.detach();
    }
    if (!failed.defined()) {
      const at::Tensor error = at::cat(errors);
      extra["rollout_length"] = static_cast<double>(error.size(0)) / static_cast<double>(starts.numel());
      const at::Tensor loss = training_.huber_delta
                                  ? at::huber_loss(error, at::zeros_like(error), at::Reduction::Mean, *training_.huber_delta)
                                  : error.pow(2).mean();
      const at::Tensor more = extra_loss(data.all.rows(starts), diagnostics, extra);
      return more.defined() ? loss + more : loss;
    }
    non_finite_rows += failed.numel();
    at::Tensor keep = at::ones({starts.numel()}, at::kBool);
    keep.index_fill_(0, failed, false);
    starts = starts.masked_select(keep);
  }
  return {};
}

std::optional<double> LearnedWorld::rollout_loss(const Transitions& data, const at::Tensor& starts, const Actor* actor) {
  if (!fitted_ && training_.normalize) {
    fit_normalization(data.to(options_));
    fitted_ = true;
  }
  TrainingDiagnostics diagnostics;
  Metrics extra;
  std::int64_t non_finite = 0;
  const at::Tensor loss = autograd_rollout_loss(rollout_data(data), starts.to(at::kLong).cpu(), actor, diagnostics, extra, non_finite);
  if (!loss.defined()) return std::nullopt;
  return loss.item<double>();
}

}  // namespace athletes
