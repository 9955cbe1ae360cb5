#pragma once
#include <filesystem>
#include <string>
#include <string_view>

#include "athletes/config/node.hpp"

namespace athletes::config {

/// Parses YAML text into a Node. Malformed input (tabs, unclosed brackets, binary data, alias
/// loops, deep nesting, duplicate keys, an empty document) raises ConfigError naming the place.
Node parse_yaml(std::string_view text, const std::string& source_name);
/// One value (a command-line override): null and bare scalars are fine.
Node parse_yaml_value(std::string_view text, const std::string& source_name);
Node parse_yaml_file(const std::filesystem::path& file);

/// Emits block-style YAML that parses back to the same tree.
std::string emit_yaml(const Node& node);

}  // namespace athletes::config
