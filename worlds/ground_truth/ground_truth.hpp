#pragma once
// The environment's own equations as a world model (§4.2.1): isolates an agent from model error.
#include <memory>

#include "athletes/build_context.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

class Physics;

class GroundTruth final : public WorldModel {
 public:
  struct Config {};
  GroundTruth(const Config& config, BuildContext& ctx);
  explicit GroundTruth(std::shared_ptr<const Physics> physics);

  at::Tensor dynamics(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override;
  at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const override;
  at::Tensor continues(const at::Tensor& x_next) const override;
  Metrics update(const TransitionBuffer& data, const Actor* actor) override { return {}; }
  void save(TensorMap&, const std::string&) const override {}
  void load(const TensorMap&, const std::string&) override {}

 private:
  std::shared_ptr<const Physics> physics_;
};

}  // namespace athletes
