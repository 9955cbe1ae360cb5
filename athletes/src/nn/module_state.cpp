#include "athletes/nn/module_state.hpp"

#include <torch/nn/module.h>

#include <stdexcept>

namespace athletes {

void save_module(const torch::nn::Module& m, TensorMap& out, const std::string& prefix) {
  for (const auto& p : m.named_parameters()) out[prefix + p.key()] = p.value().detach().cpu().clone();
  for (const auto& b : m.named_buffers()) out[prefix + b.key()] = b.value().detach().cpu().clone();
}

void load_module(torch::nn::Module& m, const TensorMap& in, const std::string& prefix) {
  torch::NoGradGuard no_grad;
  auto copy = [&](const std::string& key, at::Tensor& into) {
    const at::Tensor& saved = require(in, prefix + key);
    if (saved.sizes() != into.sizes())
      throw std::runtime_error("checkpoint: '" + prefix + key + "' has shape " + c10::str(saved.sizes()) + ", the network " +
                               c10::str(into.sizes()));
    into.copy_(saved);
  };
  for (auto& p : m.named_parameters()) copy(p.key(), p.value());
  for (auto& b : m.named_buffers()) copy(b.key(), b.value());
}

}  // namespace athletes
