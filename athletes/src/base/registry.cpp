#include "athletes/registry.hpp"

namespace athletes {

ATHLETES_DEFINE_KIND(Agent);
ATHLETES_DEFINE_KIND(Environment);
ATHLETES_DEFINE_KIND(WorldModel);
ATHLETES_DEFINE_KIND(Runner);

std::map<std::string, KindListing>& kind_catalog() {
  static auto* catalog = new std::map<std::string, KindListing>();
  return *catalog;
}

std::vector<std::string>& registration_errors() {
  static auto* errors = new std::vector<std::string>();
  return *errors;
}

std::string& current_registration_origin() {
  static auto* origin = new std::string();
  return *origin;
}

}  // namespace athletes
