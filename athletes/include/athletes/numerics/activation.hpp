#pragma once
#include "athletes/config/types.hpp"

namespace athletes {
/// The pointwise nonlinearity between the layers of a network (torch's defaults: LeakyReLU slope
/// 0.01, ELU α = 1, Softplus β = 1 with threshold 20).
ATHLETES_ENUM(Activation, tanh, relu, leaky_relu, softplus, elu)
}  // namespace athletes
