#pragma once
// Pendulum: the batched environment of the model in pendulum_dynamics.hpp, its spec and its Physics.
#include "environments/classic/classic_environment.hpp"
#include "environments/classic/pendulum_dynamics.hpp"

namespace athletes::classic::pendulum {

struct Model : Dynamics {
  static EnvironmentSpec spec(ObservationLayout layout);
  static std::shared_ptr<const Physics> physics();
  static RenderInfo render_info();  // Gymnasium's picture size and render_fps
  static std::unique_ptr<StateRenderer> renderer(RenderSize size);  // in *_render.cpp
};

using Pendulum = ClassicEnvironment<Model>;

}  // namespace athletes::classic::pendulum
