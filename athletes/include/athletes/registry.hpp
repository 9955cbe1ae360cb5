#pragma once
// One typed registry per component kind. A component registers with one line in its .cpp:
//   ATHLETES_REGISTER(Agent, PPO, "PPO");
// The registry is a function-local static that is never freed (no static-order problems), and
// lookups of unknown names list the known ones with a did-you-mean.
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "athletes/config/codec.hpp"

namespace athletes {

class Agent;
class Environment;
class WorldModel;
class Runner;
struct BuildContext;

/// The name of a component kind (`athletes list KIND`). A kind is declared beside its interface
/// with ATHLETES_DECLARE_KIND(Interface) and defined in one .cpp with ATHLETES_DEFINE_KIND(Interface).
template <class Kind>
struct KindName;

/// Every kind whose registry exists, by name: for listings and plugin reports.
struct KindListing {
  std::function<std::vector<std::string>()> names;
  std::function<std::vector<config::FieldInfo>(const std::string& name)> describe;
};
std::map<std::string, KindListing>& kind_catalog();

/// Raised for an unknown component name, with the known names and a suggestion.
class UnknownComponent : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class DuplicateComponent : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <class Kind>
class Registry {
 public:
  struct Entry {
    std::string name;
    std::string origin;  // source file or plugin that registered it
    std::function<std::shared_ptr<const void>(const config::Node&, const std::string& path)> decode;
    std::function<config::Node(const void* config)> encode;
    std::function<std::unique_ptr<Kind>(const void* config, BuildContext& ctx)> create;
    std::function<std::vector<config::FieldInfo>()> describe;
  };

  static constexpr const char* kind() { return KindName<Kind>::value; }

  Registry() {
    kind_catalog()[kind()] = {[this] { return names(); }, [this](const std::string& n) { return get(n).describe(); }};
  }

  /// Throws DuplicateComponent when the name is taken.
  void add(Entry entry) {
    auto [it, inserted] = entries_.emplace(entry.name, entry);
    if (!inserted)
      throw DuplicateComponent(std::string(kind()) + " '" + entry.name + "' is registered twice: by " +
                               it->second.origin + " and by " + entry.origin);
  }
  bool remove(const std::string& name) { return entries_.erase(name) > 0; }
  const Entry* find(const std::string& name) const {
    auto it = entries_.find(name);
    return it == entries_.end() ? nullptr : &it->second;
  }
  /// Throws UnknownComponent naming the known components.
  const Entry& get(const std::string& name) const {
    if (auto* e = find(name)) return *e;
    throw UnknownComponent(unknown_message(name));
  }
  std::string unknown_message(const std::string& name) const {
    auto known = names();
    std::string msg = "unknown " + std::string(kind()) + " '" + name + "'";
    auto hint = config::did_you_mean(name, known);
    if (!hint.empty()) msg += "; " + hint;
    msg += " (known: " + (known.empty() ? std::string("none") : config::join(known)) + ")";
    return msg;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& [n, e] : entries_) out.push_back(n);
    return out;
  }

 private:
  std::map<std::string, Entry> entries_;
};

/// The process-wide registry of a kind: instantiated once, in the library that defines the kind
/// (ATHLETES_DEFINE_KIND), so plugins and the library share it.
template <class Kind>
Registry<Kind>& registry() {
  static auto* instance = new Registry<Kind>();  // never freed: components may register from plugins
  return *instance;
}

#define ATHLETES_DECLARE_KIND(Interface)                                                 \
  template <>                                                                            \
  struct KindName<Interface> {                                                           \
    static constexpr const char* value = #Interface;                                     \
  };                                                                                     \
  extern template ::athletes::Registry<Interface>& registry<Interface>()
#define ATHLETES_DEFINE_KIND(Interface) template ::athletes::Registry<Interface>& registry<Interface>()

ATHLETES_DECLARE_KIND(Agent);
ATHLETES_DECLARE_KIND(Environment);
ATHLETES_DECLARE_KIND(WorldModel);
ATHLETES_DECLARE_KIND(Runner);

/// Problems found while components registered themselves during static initialisation
/// (a duplicate name): reported by the command before anything runs.
std::vector<std::string>& registration_errors();

/// Where the registrars of a plugin being loaded should say they come from.
std::string& current_registration_origin();

template <class Kind, class Component>
struct Registrar {
  using Config = typename Component::Config;
  Registrar(const char* name, const char* file) {
    typename Registry<Kind>::Entry e;
    e.name = name;
    e.origin = current_registration_origin().empty() ? std::string(file) : current_registration_origin();
    const std::string owner = std::string(name) + " config";
    e.decode = [owner](const config::Node& n, const std::string& path) -> std::shared_ptr<const void> {
      auto cfg = std::make_shared<Config>();
      config::decode(n, *cfg, path, owner);
      if constexpr (requires(const Config& c) { c.invalid(); }) {
        if (const auto bad = cfg->invalid()) {
          const config::Node* at = n.is_map() ? n.find(bad->key) : nullptr;
          throw config::ConfigError(at ? at->mark() : n.mark(), config::join_path(path, bad->key), bad->problem);
        }
      }
      return cfg;
    };
    e.encode = [](const void* cfg) { return config::encode(*static_cast<const Config*>(cfg)); };
    e.create = [](const void* cfg, BuildContext& ctx) -> std::unique_ptr<Kind> {
      return std::make_unique<Component>(*static_cast<const Config*>(cfg), ctx);
    };
    e.describe = [] { return config::describe<Config>(); };
    try {
      registry<Kind>().add(std::move(e));
    } catch (const DuplicateComponent& err) {
      registration_errors().push_back(err.what());
    }
  }
};

#define ATHLETES_CONCAT_INNER(a, b) a##b
#define ATHLETES_CONCAT(a, b) ATHLETES_CONCAT_INNER(a, b)
/// Registers `Component` (which has a nested `Config` and a constructor (const Config&, BuildContext&))
/// as a `Kind` named `Name`.
#define ATHLETES_REGISTER(Kind, Component, Name)                                       \
  static const ::athletes::Registrar<::athletes::Kind, Component> ATHLETES_CONCAT( \
      athletes_registrar_, __COUNTER__)(Name, __FILE__)

}  // namespace athletes
