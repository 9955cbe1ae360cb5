#include "environments/mujoco/mujoco_model.hpp"

#include <mujoco/mujoco.h>

#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "athletes/log.hpp"

namespace athletes::mujoco {
namespace {

[[noreturn]] void throw_mujoco_error(const char* message) {
  // MuJoCo's default handler calls exit(); a C++ exception unwinds through its (unwind-table
  // carrying) C frames back to the caller, which reports it like any other error.
  throw std::runtime_error(std::string("MuJoCo: ") + message);
}

void log_mujoco_warning(const char* message) {
  // MuJoCo's default handler writes MUJOCO_LOG.TXT into the working directory.
  logger()->warn("MuJoCo: {}", message);
}

}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = log_mujoco_warning;
  });
}

std::shared_ptr<const Model> load_model(const std::string& asset_or_path) {
  install_mujoco_handlers();
  char error[1024] = {0};
  mjModel* model = nullptr;
  const std::string_view xml = embedded_asset(asset_or_path);
  if (!xml.empty()) {
    // The virtual file system is a 2 MB struct: on the heap.
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    if (mj_makeEmptyFileVFS(vfs.get(), asset_or_path.c_str(), static_cast<int>(xml.size())) != 0)
      throw std::runtime_error("MuJoCo: cannot stage " + asset_or_path + " in its virtual file system");
    const int index = mj_findFileVFS(vfs.get(), asset_or_path.c_str());
    std::memcpy(vfs->filedata[index], xml.data(), xml.size());
    model = mj_loadXML(asset_or_path.c_str(), vfs.get(), error, sizeof error);
    mj_deleteVFS(vfs.get());
  } else {
    if (!std::filesystem::exists(asset_or_path))
      throw std::runtime_error("MuJoCo model '" + asset_or_path + "' is neither a shipped asset nor a file");
    model = mj_loadXML(asset_or_path.c_str(), nullptr, error, sizeof error);
  }
  if (!model) throw std::runtime_error("MuJoCo cannot load " + asset_or_path + ": " + error);
  return std::shared_ptr<const Model>(model, [](const Model* m) { mj_deleteModel(const_cast<mjModel*>(m)); });
}

void DataDeleter::operator()(Data* d) const { mj_deleteData(d); }

DataPtr make_data(const Model& model) {
  DataPtr d(mj_makeData(&model));
  if (!d) throw std::runtime_error("MuJoCo: cannot allocate simulation data");
  return d;
}

std::vector<std::string> scalar_joint_names(const Model& m) {
  std::vector<std::string> names;
  for (int j = 0; j < m.njnt; ++j) {
    if (m.jnt_type[j] != mjJNT_HINGE && m.jnt_type[j] != mjJNT_SLIDE)
      throw std::runtime_error("MuJoCo model has a free or ball joint: its state is not (q, q̇) of scalar joints");
    const char* name = mj_id2name(&m, mjOBJ_JOINT, j);
    names.push_back(name ? name : "joint" + std::to_string(j));
  }
  return names;
}

}  // namespace athletes::mujoco
