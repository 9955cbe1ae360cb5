#pragma once
// Loading MJCF models and making their simulation data, without MuJoCo's headers: the types are
// forward-declared so that components including this header do not need libmujoco's.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

struct mjModel_;
struct mjData_;

namespace athletes::mujoco {

using Model = mjModel_;
using Data = mjData_;

/// The MJCF files shipped in environments/mujoco/assets/, compiled into the library by name
/// ("hopper.xml"); empty when there is none of that name.
std::string_view embedded_asset(std::string_view name);
std::vector<std::string> embedded_asset_names();

/// Compiles an MJCF model: a shipped asset by name, or else an XML file at that path. MuJoCo's
/// errors become std::runtime_error naming the model (MuJoCo would otherwise exit the process).
std::shared_ptr<const Model> load_model(const std::string& asset_or_path);

struct DataDeleter {
  void operator()(Data* d) const;
};
using DataPtr = std::unique_ptr<Data, DataDeleter>;
DataPtr make_data(const Model& model);

/// Routes MuJoCo's error and warning callbacks to exceptions and the log (once per process).
void install_mujoco_handlers();

/// The joint names of a model in qpos order (every joint one scalar: hinge or slide).
std::vector<std::string> scalar_joint_names(const Model& model);

}  // namespace athletes::mujoco
