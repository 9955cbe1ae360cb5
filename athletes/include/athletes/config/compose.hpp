#pragma once
// Hydra-like composition: a config may start with a `defaults:` list of config-group entries
// (`- env: cartpole` loads <root>/env/cartpole.yaml into `env`), merged in order with the file
// itself last unless `_self_` is listed; then command-line overrides:
//   a.b.c=value   set an existing key (value parsed as YAML)
//   +a.b=value    add a key that does not exist (`++a.b=value` adds or sets)
//   ~a.b          delete a key
//   group=option  swap a defaults entry (`+group=option` adds one, `~group` removes one)
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "athletes/config/node.hpp"

namespace athletes::config {

struct ComposeResult {
  Node tree;                        // the fully resolved tree, without `defaults`
  std::filesystem::path primary;    // the file that was loaded
  std::vector<std::string> chosen;  // "env=cartpole", ... the defaults that were used
};

/// Directories searched for config groups and named configs, in order: $ATHLETES_CONFIG_PATH,
/// the nearest ancestor folder named `configs` of `near` (if given), ./configs, the installed and
/// the source tree's configs.
std::vector<std::filesystem::path> config_search_path(const std::filesystem::path& near = {});

/// `config` is a file path or a name relative to a search root (`ppo/cartpole`, `.yaml` optional).
/// `complete`, if given, runs between the defaults and the value overrides: it may fill in the
/// defaults of the schema so that `key=value` can set a key the files do not mention. Deletions
/// of keys the files hold (and overrides of `plugins`) are applied before it, so that `~key`
/// removes a key the component of a swapped group would refuse.
ComposeResult compose(const std::string& config, const std::vector<std::string>& overrides,
                      const std::function<void(Node&)>& complete = {});

/// Applies one `key=value`, `+key=value`, `++key=value` or `~key` to a tree (groups excluded).
void apply_override(Node& tree, const std::string& override_text);

}  // namespace athletes::config
