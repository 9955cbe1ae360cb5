#include "athletes/plugin.hpp"
#include "commands.hpp"

namespace athletes::cli {

namespace {
bool is_override(const std::string& a) {
  return a.find('=') != std::string::npos || (!a.empty() && a[0] == '~');
}
}  // namespace

void split_config_and_overrides(const std::vector<std::string>& args, std::string& config,
                                std::vector<std::string>& overrides) {
  for (const auto& a : args) {
    if (config.empty() && overrides.empty() && !is_override(a)) config = a;
    else overrides.push_back(a);
  }
}

void load_global_plugins(const GlobalOptions& global) {
  for (const auto& p : global.plugins) load_plugin(p);
}

}  // namespace athletes::cli
