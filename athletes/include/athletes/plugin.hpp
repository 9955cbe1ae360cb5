#pragma once
// Shared libraries that register components: `plugins: [path/libmine.so]` or `--plugin PATH`.
// Only paths the user gave are loaded; nothing is searched for.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace athletes {

class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads a plugin once (a second call with the same file is a no-op) and returns the names of
/// the components it registered. Throws PluginError if it cannot be loaded or registers a
/// component whose name is taken.
std::vector<std::string> load_plugin(const std::filesystem::path& file);

/// Every component name of every kind, "Kind/Name".
std::vector<std::string> all_component_names();

}  // namespace athletes
