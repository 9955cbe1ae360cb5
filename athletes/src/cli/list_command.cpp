// athletes list [KIND]: every registered component with its config fields (its help page).
#include <iomanip>
#include <iostream>

#include "athletes/registry.hpp"
#include "commands.hpp"

namespace athletes::cli {
namespace {

template <class Kind>
void print_kind(std::ostream& out, const std::string& filter_name) {
  const auto& reg = registry<Kind>();
  out << KindName<Kind>::value << " (" << reg.names().size() << ")\n";
  for (const auto& name : reg.names()) {
    if (!filter_name.empty() && filter_name != name) continue;
    const auto& e = reg.get(name);
    out << "  " << name << "\n";
    auto fields = e.describe();
    std::size_t w = 0;
    for (const auto& f : fields) w = std::max(w, f.name.size());
    for (const auto& f : fields)
      out << "      " << std::left << std::setw(static_cast<int>(w)) << f.name << "  " << f.type
          << "  = " << f.default_value << "\n";
  }
}

const std::vector<std::string> kKinds = {"Agent", "Environment", "WorldModel", "Updater", "Runner"};

}  // namespace

Command add_list(CLI::App& app, GlobalOptions&) {
  auto* sub = app.add_subcommand("list", "List registered components with their config fields, types and defaults");
  auto kind = std::make_shared<std::string>();
  auto name = std::make_shared<std::string>();
  sub->add_option("kind", *kind, "Agent, Environment, WorldModel, Updater or Runner");
  sub->add_option("name", *name, "Only this component");
  return {sub, [kind, name] {
            auto& out = std::cout;
            const std::string& k = *kind;
            if (!k.empty() && std::find(kKinds.begin(), kKinds.end(), k) == kKinds.end()) {
              std::cerr << "athletes list: unknown kind '" << k << "' (known: Agent, Environment, WorldModel, Updater, Runner)\n";
              return int(kBadInput);
            }
            if (k.empty() || k == "Agent") print_kind<Agent>(out, *name);
            if (k.empty() || k == "Environment") print_kind<Environment>(out, *name);
            if (k.empty() || k == "WorldModel") print_kind<WorldModel>(out, *name);
            if (k.empty() || k == "Updater") print_kind<Updater>(out, *name);
            if (k.empty() || k == "Runner") print_kind<Runner>(out, *name);
            return int(kOk);
          }};
}

}  // namespace athletes::cli
