#include "athletes/registry.hpp"

namespace athletes {

template <class Kind>
Registry<Kind>& registry() {
  static auto* instance = new Registry<Kind>();  // never freed: components may register from plugins
  return *instance;
}

template Registry<Agent>& registry<Agent>();
template Registry<Environment>& registry<Environment>();
template Registry<WorldModel>& registry<WorldModel>();
template Registry<Updater>& registry<Updater>();
template Registry<Runner>& registry<Runner>();

std::vector<std::string>& registration_errors() {
  static auto* errors = new std::vector<std::string>();
  return *errors;
}

std::string& current_registration_origin() {
  static auto* origin = new std::string();
  return *origin;
}

}  // namespace athletes
