#include "athletes/tools/imagined_episodes.hpp"

#include <ATen/ATen.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "athletes/agent.hpp"
#include "athletes/environment.hpp"
#include "athletes/physics.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

namespace {

double mean_of(const at::Tensor& values) { return values.to(at::kDouble).mean().item<double>(); }

// RMS over the rows in `mask` and every entry of a state difference, angles wrapped; NaN where
// no row is left (every episode ended).
double state_rms(const at::Tensor& difference, const at::Tensor& mask, const Coordinates& coordinates) {
  if (!mask.any().item<bool>()) return NAN;
  return wrap_angles(difference.index({mask}), coordinates).pow(2).mean().sqrt().item<double>();
}

// Each row's RMS error over its state's entries.
at::Tensor row_rms(const at::Tensor& difference, const Coordinates& coordinates) {
  return wrap_angles(difference, coordinates).pow(2).mean(1).sqrt();
}

double rms(const at::Tensor& difference, const at::Tensor& mask) {
  if (!mask.any().item<bool>()) return NAN;
  return difference.index({mask}).pow(2).mean().sqrt().item<double>();
}

// The physical input [K, U] float64 of the agent's deterministic action in each state, seeing
// what the environment would show it there.
at::Tensor deterministic_input(const Physics& physics, const EnvironmentSpec& spec, Agent& agent, const at::Tensor& x) {
  const at::Tensor obs = spec.layout == ObservationLayout::gymnasium ? physics.observe(x).to(at::kFloat) : x.to(at::kFloat);
  return physical_input(spec, agent.act_deterministic(obs)).to(at::kCPU, at::kDouble).reshape({x.size(0), -1});
}

}  // namespace

std::vector<ImaginedEpisodeStep> compare_imagined_episodes(const WorldModel& model, const Physics& physics,
                                                           const EnvironmentSpec& spec, Agent& agent,
                                                           const at::Tensor& starts, std::int64_t horizon,
                                                           const StateRange& range) {
  at::NoGradGuard no_grad;
  const Coordinates& coordinates = spec.coordinates;
  const std::int64_t N = static_cast<std::int64_t>(coordinates.size());
  if (N == 0) throw std::invalid_argument(spec.id + " has no generalised coordinates: its episodes cannot be imagined");
  if (starts.dim() != 2 || starts.size(1) != 2 * N)
    throw std::invalid_argument(spec.id + ": start states must be [K, " + std::to_string(2 * N) + "], got " + c10::str(starts.sizes()));
  if (horizon < 1) throw std::invalid_argument("the horizon must be at least one step");
  const std::int64_t K = starts.size(0);
  const Actor* actor = agent.actor();
  auto act = [&](const at::Tensor& x) { return deterministic_input(physics, spec, agent, x); };
  auto host = [](const at::Tensor& t) { return t.to(at::kCPU, at::kDouble); };

  const at::Tensor x0 = starts.to(at::kCPU, at::kDouble).contiguous();
  const at::Tensor q0 = x0.narrow(1, 0, N), v0 = x0.narrow(1, N, N);
  at::Tensor x = x0.clone(), open = x0.clone(), imagined = x0.clone();
  at::Tensor real_alive = at::ones({K}, at::kBool), model_alive = at::ones({K}, at::kBool);
  at::Tensor diverged = at::zeros({K}, at::kBool), open_finite = at::ones({K}, at::kBool);
  at::Tensor left = at::zeros({K}, at::kBool);
  // The entry each imagined episode first left the range through, and whether below its low end.
  at::Tensor exit_entry = at::full({K}, -1, at::kLong), exit_below = at::zeros({K}, at::kBool);
  const bool ranged = range.low.defined();
  if (ranged && (range.low.numel() != 2 * N || range.high.numel() != 2 * N))
    throw std::invalid_argument(spec.id + ": a state range needs " + std::to_string(2 * N) + " entries");
  const at::Tensor low = ranged ? range.low.to(at::kCPU, at::kDouble).reshape({1, 2 * N}) : at::Tensor();
  const at::Tensor high = ranged ? range.high.to(at::kCPU, at::kDouble).reshape({1, 2 * N}) : at::Tensor();
  at::Tensor real_return = at::zeros({K}, at::kDouble), model_return = at::zeros({K}, at::kDouble);

  std::vector<ImaginedEpisodeStep> steps;
  steps.reserve(static_cast<std::size_t>(horizon));
  for (std::int64_t t = 1; t <= horizon; ++t) {
    ImaginedEpisodeStep s;
    // The simulator, and the model fed the same inputs (open loop).
    const at::Tensor u = act(x);
    const at::Tensor x_next = host(physics.step(x, u));
    const at::Tensor reward = host(physics.reward(x, u, x_next)).reshape({K});
    const at::Tensor terminated = physics.terminated(x_next).to(at::kCPU).reshape({K});
    const at::Tensor open_next = host(model.dynamics(open, u, actor));
    // The policy acting on the model's own states (closed loop): what Dyna plans in.
    const at::Tensor u_imagined = act(imagined);
    const Prediction predicted = model.predict(imagined, u_imagined, actor);
    const at::Tensor imagined_next = host(predicted.next);
    const at::Tensor finite = imagined_next.isfinite().all(1);
    const at::Tensor imagined_reward = host(model.reward(imagined, u_imagined, imagined_next)).reshape({K}).nan_to_num(0.0, 0.0, 0.0);
    const at::Tensor imagined_continues = host(model.continues(imagined_next)).reshape({K}) >= 0.5;
    // The heads on the real transition.
    const at::Tensor forced_reward = host(model.reward(x, u, x_next)).reshape({K});
    const at::Tensor forced_ends = host(model.continues(x_next)).reshape({K}) < 0.5;

    open_finite = open_finite.logical_and(open_next.isfinite().all(1));  // a diverged row stays out of the errors
    s.open_loop_error = state_rms(open_next - x_next, real_alive.logical_and(open_finite), coordinates);
    const at::Tensor both = real_alive.logical_and(model_alive).logical_and(finite);
    s.closed_loop_error = state_rms(imagined_next - x_next, both, coordinates);
    const at::Tensor constant_velocity = at::cat({q0 + static_cast<double>(t) * spec.dt * v0, v0}, 1);
    if (both.any().item<bool>()) {
      const at::Tensor imagined_rows = row_rms(imagined_next - x_next, coordinates).index({both});
      s.closed_loop_median = imagined_rows.median().item<double>();
      s.closed_loop_lost = mean_of(imagined_rows > row_rms(constant_velocity - x_next, coordinates).index({both}));
    } else {
      s.closed_loop_median = s.closed_loop_lost = NAN;
    }
    s.constant_velocity_error = state_rms(constant_velocity - x_next, real_alive, coordinates);
    s.disagreement = predicted.disagreement.defined() && model_alive.any().item<bool>()
                         ? host(predicted.disagreement).reshape({K}).index({model_alive}).median().item<double>()
                         : NAN;
    const at::Tensor margin_imagined = model.physical_margin(imagined, u_imagined, actor);
    if (margin_imagined.defined()) {
      const at::Tensor running = model_alive.logical_and(imagined.isfinite().all(1));
      s.unphysical = running.any().item<bool>() ? mean_of((host(margin_imagined).reshape({K}) <= 0).index({running})) : NAN;
      s.unphysical_real = mean_of((host(model.physical_margin(x, u, actor)).reshape({K}) <= 0).index({real_alive}));
    } else {
      s.unphysical = s.unphysical_real = NAN;
    }
    s.reward_error = rms(forced_reward - reward, real_alive);
    s.continue_error = real_alive.any().item<bool>() ? mean_of(forced_ends.ne(terminated).index({real_alive})) : NAN;

    real_return += at::where(real_alive, reward, at::zeros_like(reward));
    model_return += at::where(model_alive.logical_and(finite), imagined_reward, at::zeros_like(imagined_reward));
    diverged = diverged.logical_or(model_alive.logical_and(finite.logical_not()));
    if (ranged) {
      const at::Tensor outside = (imagined_next < low).logical_or(imagined_next > high);
      // Only episodes still running (not ended by the continue head): the exits planning meets.
      const at::Tensor leaving = outside.any(1).logical_and(finite).logical_and(left.logical_not()).logical_and(model_alive).logical_and(imagined_continues);
      const at::Tensor entry = furthest_outside(imagined_next, low, high);
      exit_entry = at::where(leaving, entry, exit_entry);
      exit_below = at::where(leaving, (imagined_next < low).gather(1, entry.unsqueeze(1)).squeeze(1), exit_below);
      left = left.logical_or(finite.logical_not()).logical_or(outside.any(1));
      s.left_below.resize(static_cast<std::size_t>(2 * N));
      s.left_above.resize(static_cast<std::size_t>(2 * N));
      for (std::int64_t e = 0; e < 2 * N; ++e) {
        const at::Tensor through = exit_entry == e;
        s.left_below[static_cast<std::size_t>(e)] = mean_of(through.logical_and(exit_below));
        s.left_above[static_cast<std::size_t>(e)] = mean_of(through.logical_and(exit_below.logical_not()));
      }
    }
    real_alive = real_alive.logical_and(terminated.logical_not());
    model_alive = model_alive.logical_and(finite).logical_and(imagined_continues);
    s.fallen_running = mean_of(model_alive.logical_and(physics.terminated(imagined_next).to(at::kCPU).reshape({K})));
    s.real_alive = mean_of(real_alive);
    s.model_alive = mean_of(model_alive);
    s.diverged = mean_of(diverged);
    s.left_range = ranged ? mean_of(left) : NAN;
    s.real_return = mean_of(real_return);
    s.model_return = mean_of(model_return);
    s.return_error = mean_of((model_return - real_return).abs());
    steps.push_back(s);

    x = x_next;
    open = at::where(open_finite.unsqueeze(1), open_next, open);
    imagined = at::where(finite.unsqueeze(1), imagined_next, imagined);
  }
  return steps;
}

ActionJacobianAgreement compare_action_jacobians(const WorldModel& model, const Physics& physics, const EnvironmentSpec& spec,
                                                 Agent& agent, const at::Tensor& states) {
  at::NoGradGuard no_grad;
  const at::Tensor x = states.to(at::kCPU, at::kDouble).contiguous();
  at::Tensor u = deterministic_input(physics, spec, agent, x);
  const std::int64_t U = u.size(1);
  std::vector<double> step(static_cast<std::size_t>(U), 0.01);
  const Space& box = spec.action_space;
  if (!box.is_discrete() && static_cast<std::int64_t>(box.low.size()) == U) {
    for (std::int64_t j = 0; j < U; ++j) {
      const double low = box.low[static_cast<std::size_t>(j)], high = box.high[static_cast<std::size_t>(j)];
      if (!std::isfinite(low) || !std::isfinite(high)) continue;
      const double h = 0.01 * (high - low) / 2;
      step[static_cast<std::size_t>(j)] = h;
      u.select(1, j).clamp_(low + 2 * h, high - 2 * h);  // both sides of the difference inside the box
    }
  }
  const Actor* actor = agent.actor();
  std::vector<at::Tensor> sim_columns, model_columns;
  for (std::int64_t j = 0; j < U; ++j) {
    const double h = step[static_cast<std::size_t>(j)];
    at::Tensor up = u.clone(), down = u.clone();
    up.select(1, j) += h;
    down.select(1, j) -= h;
    sim_columns.push_back((physics.step(x, up).to(at::kCPU, at::kDouble) - physics.step(x, down).to(at::kCPU, at::kDouble)) / (2 * h));
    model_columns.push_back((model.dynamics(x, up, actor).to(at::kCPU, at::kDouble) - model.dynamics(x, down, actor).to(at::kCPU, at::kDouble)) /
                            (2 * h));
  }
  const at::Tensor J_sim = at::cat(sim_columns, 1), J_model = at::cat(model_columns, 1);  // [K, 2N·U]
  const at::Tensor sim_norm = J_sim.norm(2, 1), model_norm = J_model.norm(2, 1);
  const at::Tensor usable = sim_norm.isfinite().logical_and(sim_norm > 0).logical_and(J_model.isfinite().all(1));
  ActionJacobianAgreement a;
  a.states = usable.sum().item<std::int64_t>();
  if (a.states == 0) {
    a.relative_error = a.cosine = NAN;
    return a;
  }
  a.relative_error = ((J_model - J_sim).norm(2, 1) / sim_norm).index({usable}).median().item<double>();
  a.cosine = ((J_model * J_sim).sum(1) / (sim_norm * model_norm).clamp_min(1e-300)).index({usable}).median().item<double>();
  return a;
}

}  // namespace athletes
