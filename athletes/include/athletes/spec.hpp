#pragma once
// A nested component in a config: `type:` names a registered component, the other keys are its
// config. Decoding checks the whole subtree at load time, so a bad config fails before anything runs.
#include <memory>
#include <string>

#include "athletes/registry.hpp"

namespace athletes {

template <class Kind>
class Spec {
 public:
  Spec() = default;
  /// A default component, configured with its defaults.
  Spec(const char* type) : type_(type) {}  // NOLINT: `Spec<Agent> agent = "PPO";` reads well
  Spec(std::string type, std::shared_ptr<const void> config) : type_(std::move(type)), config_(std::move(config)) {}

  const std::string& type() const { return type_; }
  bool empty() const { return type_.empty(); }

  /// The decoded config of the named component (decoded from defaults on first use).
  const void* config() const {
    if (!config_ && !type_.empty()) config_ = registry<Kind>().get(type_).decode(config::Node{}, "");
    return config_.get();
  }
  template <class C>
  const C& config_as() const {
    return *static_cast<const C*>(config());
  }

  std::unique_ptr<Kind> build(BuildContext& ctx) const {
    if (type_.empty()) throw std::runtime_error(std::string("no ") + KindName<Kind>::value + " was configured");
    return registry<Kind>().get(type_).create(config(), ctx);
  }

  static Spec from_node(const config::Node& n, const std::string& path) {
    if (n.is_null()) return Spec();  // absent: the owner decides whether that is allowed
    if (n.is_scalar()) {  // `agent: PPO` is short for `agent: {type: PPO}`
      return make(n.text(), n, config::Node{}, path);
    }
    if (!n.is_map())
      throw config::ConfigError(n.mark(), path,
                                std::string("expected a ") + KindName<Kind>::value +
                                    " (a mapping with `type:` or a component name), got " +
                                    std::string(n.kind_name()));
    const config::Node* type = n.find("type");
    if (!type) throw config::ConfigError(n.mark(), path, "missing key 'type' naming the " +
                                                              std::string(KindName<Kind>::value));
    if (!type->is_scalar())
      throw config::ConfigError(type->mark(), config::join_path(path, "type"),
                                "expected a component name, got " + std::string(type->kind_name()));
    config::Node rest = n;
    rest.erase("type");
    return make(type->text(), *type, rest, path);
  }

  config::Node to_node() const {
    if (type_.empty()) return config::Node{};
    config::Node n = config::Node::map();
    n.set("type", config::Node::scalar(type_));
    config::Node body = registry<Kind>().get(type_).encode(config());
    for (auto& e : body.entries()) n.set(e.key, e.value);
    return n;
  }

  static std::string type_description() { return std::string(KindName<Kind>::value) + " spec"; }

 private:
  static Spec make(const std::string& name, const config::Node& at, const config::Node& body,
                   const std::string& path) {
    const auto* entry = registry<Kind>().find(name);
    if (!entry)
      throw config::ConfigError(at.mark(), config::join_path(path, "type"),
                                registry<Kind>().unknown_message(name));
    return Spec(name, entry->decode(body, path));
  }

  std::string type_;
  mutable std::shared_ptr<const void> config_;
};

}  // namespace athletes
