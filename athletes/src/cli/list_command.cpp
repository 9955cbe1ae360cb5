// athletes list [KIND]: every registered component with its config fields (its help page).
#include <iomanip>
#include <iostream>

#include "athletes/registry.hpp"
#include "commands.hpp"

namespace athletes::cli {
namespace {

void print_kind(std::ostream& out, const std::string& kind, const KindListing& listing, const std::string& filter_name) {
  const auto names = listing.names();
  out << kind << " (" << names.size() << ")\n";
  for (const auto& name : names) {
    if (!filter_name.empty() && filter_name != name) continue;
    out << "  " << name << "\n";
    auto fields = listing.describe(name);
    std::size_t w = 0;
    for (const auto& f : fields) w = std::max(w, f.name.size());
    for (const auto& f : fields)
      out << "      " << std::left << std::setw(static_cast<int>(w)) << f.name << "  " << f.type << "  = " << f.default_value << "\n";
  }
}

std::string known_kinds() {
  std::vector<std::string> names;
  for (const auto& [k, l] : kind_catalog()) names.push_back(k);
  return config::join(names);
}

}  // namespace

Command add_list(CLI::App& app, GlobalOptions&) {
  auto* sub = app.add_subcommand("list", "List registered components with their config fields, types and defaults");
  auto kind = std::make_shared<std::string>();
  auto name_filter = std::make_shared<std::string>();
  sub->add_option("kind", *kind, "A component kind: " + known_kinds());
  sub->add_option("name", *name_filter, "Only this component");
  return {sub, [kind, name_filter] {
            auto& out = std::cout;
            const std::string& k = *kind;
            const auto& catalog = kind_catalog();
            if (!k.empty() && !catalog.count(k)) {
              std::cerr << "athletes list: unknown kind '" << k << "' (known: " << known_kinds() << ")\n";
              return int(kBadInput);
            }
            for (const auto& [name, listing] : catalog)
              if (k.empty() || k == name) print_kind(out, name, listing, *name_filter);
            return int(kOk);
          }};
}

}  // namespace athletes::cli
