#pragma once
// A torch::nn::Module's parameters and buffers as named tensors, with the module hierarchy in
// the keys (`actor.net.0.weight`): what checkpoints hold of every network.
#include <string>

#include "athletes/tensor_map.hpp"

namespace torch::nn {
class Module;
}

namespace athletes {

void save_module(const torch::nn::Module& module, TensorMap& out, const std::string& prefix);
/// Copies every parameter and buffer back in place (optimizers keep pointing at them); a missing
/// key or a shape that differs is an error naming the key.
void load_module(torch::nn::Module& module, const TensorMap& in, const std::string& prefix);

}  // namespace athletes
