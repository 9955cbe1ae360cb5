#include "athletes/plugin.hpp"

#include <dlfcn.h>

#include <map>

#include "athletes/registry.hpp"

namespace athletes {
std::vector<std::string> all_component_names() {
  std::vector<std::string> out;
  for (const auto& [kind, listing] : kind_catalog())
    for (const auto& n : listing.names()) out.push_back(kind + "/" + n);
  return out;
}

std::vector<std::string> load_plugin(const std::filesystem::path& file) {
  static std::map<std::string, std::vector<std::string>> loaded;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw PluginError("plugin '" + file.string() + "': no such file");
  const std::string key = std::filesystem::canonical(file, ec).string();
  if (auto it = loaded.find(key); it != loaded.end()) return it->second;

  const auto before = all_component_names();
  const auto errors_before = registration_errors().size();
  current_registration_origin() = "plugin " + file.string();
  // A path with a slash is never searched for by dlopen: only the file the user named loads.
  void* handle = dlopen(std::filesystem::absolute(file).c_str(), RTLD_NOW | RTLD_LOCAL);
  current_registration_origin().clear();
  if (!handle) throw PluginError("plugin '" + file.string() + "' cannot be loaded: " + dlerror());
  // The handle is never closed: the registry keeps pointers into the plugin's code.
  if (registration_errors().size() > errors_before) {
    std::string msg = "plugin '" + file.string() + "': " + registration_errors().back();
    registration_errors().resize(errors_before);
    throw PluginError(msg);
  }
  std::vector<std::string> added;
  for (const auto& n : all_component_names()) {
    bool old = false;
    for (const auto& b : before) old = old || b == n;
    if (!old) added.push_back(n);
  }
  loaded[key] = added;
  return added;
}

}  // namespace athletes
