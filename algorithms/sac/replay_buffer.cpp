#include "algorithms/sac/replay_buffer.hpp"

#include <torch/torch.h>

#include <stdexcept>

#include "athletes/rollout.hpp"

namespace athletes {

ReplayBuffer::ReplayBuffer(std::int64_t capacity, std::int64_t observation_width, std::int64_t action_width,
                           std::int64_t state_width)
    : capacity_(capacity) {
  if (capacity <= 0) throw std::invalid_argument("a replay buffer needs a positive capacity");
  const auto f32 = torch::TensorOptions().dtype(at::kFloat);
  observations_ = torch::zeros({capacity, observation_width}, f32);
  actions_ = torch::zeros({capacity, action_width}, f32);
  rewards_ = torch::zeros({capacity}, f32);
  next_observations_ = torch::zeros({capacity, observation_width}, f32);
  terminated_ = torch::zeros({capacity}, f32);
  if (state_width > 0) states_ = torch::zeros({capacity, state_width}, torch::TensorOptions().dtype(at::kDouble));
}

void ReplayBuffer::append(const Rollout& r) {
  const std::int64_t T = r.size(), B = r.envs();
  if (T == 0) return;
  auto rows = [&](const at::Tensor& t, std::int64_t width) {
    return t.narrow(0, 0, T).reshape({T * B, width}).to(at::kCPU, at::kFloat);
  };
  const std::int64_t obs = observations_.size(1), act = actions_.size(1);
  const at::Tensor o = rows(r.observations, obs), a = rows(r.actions, act), o2 = rows(r.next_observations, obs);
  const at::Tensor rew = rows(r.rewards, 1).squeeze(1), term = rows(r.terminated, 1).squeeze(1);
  at::Tensor x;
  if (states_.defined()) {
    if (!r.states.defined()) throw std::invalid_argument("a replay buffer that keeps states was given a rollout without them");
    x = r.states.narrow(0, 0, T).reshape({T * B, states_.size(1)}).to(at::kCPU, at::kDouble);
  }
  // Into the ring in at most two contiguous pieces; of more rows than it holds, the newest.
  const std::int64_t n = T * B;
  for (std::int64_t from = std::max<std::int64_t>(0, n - capacity_); from < n;) {
    const std::int64_t take = std::min(n - from, capacity_ - next_);
    observations_.narrow(0, next_, take).copy_(o.narrow(0, from, take));
    actions_.narrow(0, next_, take).copy_(a.narrow(0, from, take));
    rewards_.narrow(0, next_, take).copy_(rew.narrow(0, from, take));
    next_observations_.narrow(0, next_, take).copy_(o2.narrow(0, from, take));
    terminated_.narrow(0, next_, take).copy_(term.narrow(0, from, take));
    if (x.defined()) states_.narrow(0, next_, take).copy_(x.narrow(0, from, take));
    next_ = (next_ + take) % capacity_;
    size_ = std::min(capacity_, size_ + take);
    from += take;
  }
}

ReplayBatch ReplayBuffer::sample(std::int64_t size, at::Generator& generator) const {
  if (size_ == 0) throw std::logic_error("sampling an empty replay buffer");
  const at::Tensor i = at::randint(size_, {size}, generator, torch::TensorOptions().dtype(at::kLong));
  return {observations_.index_select(0, i), actions_.index_select(0, i), rewards_.index_select(0, i),
          next_observations_.index_select(0, i), terminated_.index_select(0, i),
          states_.defined() ? states_.index_select(0, i) : at::Tensor()};
}

void ReplayBuffer::save(TensorMap& out, const std::string& prefix) const {
  // The filled rows only (a checkpoint of a young run stays small), with the ring's position.
  out[prefix + "observations"] = observations_.narrow(0, 0, size_).clone();
  out[prefix + "actions"] = actions_.narrow(0, 0, size_).clone();
  out[prefix + "rewards"] = rewards_.narrow(0, 0, size_).clone();
  out[prefix + "next_observations"] = next_observations_.narrow(0, 0, size_).clone();
  out[prefix + "terminated"] = terminated_.narrow(0, 0, size_).clone();
  if (states_.defined()) out[prefix + "states"] = states_.narrow(0, 0, size_).clone();
  out[prefix + "next"] = at::scalar_tensor(next_, at::kLong);
}

void ReplayBuffer::load(const TensorMap& in, const std::string& prefix) {
  const at::Tensor o = require(in, prefix + "observations");
  const std::int64_t n = o.size(0);
  if (n > capacity_ || o.size(1) != observations_.size(1))
    throw std::runtime_error("the checkpoint's replay buffer (" + std::to_string(n) + " rows of " + std::to_string(o.size(1)) +
                             ") does not fit this one (capacity " + std::to_string(capacity_) + ", " +
                             std::to_string(observations_.size(1)) + " observations)");
  observations_.narrow(0, 0, n).copy_(o);
  actions_.narrow(0, 0, n).copy_(require(in, prefix + "actions"));
  rewards_.narrow(0, 0, n).copy_(require(in, prefix + "rewards"));
  next_observations_.narrow(0, 0, n).copy_(require(in, prefix + "next_observations"));
  terminated_.narrow(0, 0, n).copy_(require(in, prefix + "terminated"));
  if (states_.defined()) states_.narrow(0, 0, n).copy_(require(in, prefix + "states"));
  size_ = n;
  next_ = require(in, prefix + "next").item<std::int64_t>();
}

}  // namespace athletes
