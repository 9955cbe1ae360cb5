#pragma once
// CartPole: the batched environment of the model in cartpole_dynamics.hpp, its spec and its Physics.
#include "environments/classic/classic_environment.hpp"
#include "environments/classic/cartpole_dynamics.hpp"

namespace athletes::classic::cartpole {

struct Model : Dynamics {
  static EnvironmentSpec spec(ObservationLayout layout);
  static std::shared_ptr<const Physics> physics();
  static RenderInfo render_info();  // Gymnasium's picture size and render_fps
  static std::unique_ptr<StateRenderer> renderer(RenderSize size);  // in *_render.cpp
};

using CartPole = ClassicEnvironment<Model>;

}  // namespace athletes::classic::cartpole
