#include "athletes/config/compose.hpp"

#include <cstdlib>
#include <set>

#include "athletes/config/codec.hpp"
#include "athletes/config/error.hpp"
#include "athletes/config/yaml.hpp"

namespace fs = std::filesystem;

namespace athletes::config {
namespace {

Mark command_line_mark(const std::string& text) {
  return Mark{std::make_shared<const std::string>("<command line: " + text + ">"), 0, 0};
}

fs::path with_yaml(const std::string& name) {
  fs::path p(name);
  if (p.extension() != ".yaml" && p.extension() != ".yml") p += ".yaml";
  return p;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

struct Override {
  enum class Op { Set, Add, ForceAdd, Delete } op;
  std::string key;
  std::string value;
  bool has_value = false;
  std::string text;
};

Override parse_override(const std::string& text) {
  Override o{Override::Op::Set, "", "", false, text};
  std::string s = text;
  if (s.rfind("++", 0) == 0) {
    o.op = Override::Op::ForceAdd;
    s = s.substr(2);
  } else if (!s.empty() && s[0] == '+') {
    o.op = Override::Op::Add;
    s = s.substr(1);
  } else if (!s.empty() && s[0] == '~') {
    o.op = Override::Op::Delete;
    s = s.substr(1);
  }
  auto eq = s.find('=');
  if (eq == std::string::npos) {
    if (o.op != Override::Op::Delete)
      throw ConfigError(command_line_mark(text), "", "an override is key=value, +key=value, ++key=value or ~key");
    o.key = s;
  } else {
    o.key = s.substr(0, eq);
    o.value = s.substr(eq + 1);
    o.has_value = true;
  }
  if (o.key.empty()) throw ConfigError(command_line_mark(text), "", "the override names no key");
  return o;
}

Node parse_value(const Override& o) {
  std::string v = o.value;
  bool blank = v.find_first_not_of(" \t") == std::string::npos;
  if (blank) return Node::scalar("", command_line_mark(o.text), true);
  Node n = parse_yaml_value(v, "<command line: " + o.text + ">");
  return n;
}

// Looks up the parent of the last path element; creates maps on the way when `create`.
Node* walk(Node& tree, const std::vector<std::string>& parts, bool create, const Override& o) {
  Node* cur = &tree;
  std::string path;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    const auto& k = parts[i];
    Node* next = nullptr;
    if (cur->is_sequence()) {
      char* end = nullptr;
      unsigned long idx = std::strtoul(k.c_str(), &end, 10);
      if (end && *end == 0 && idx < cur->items().size()) next = &cur->items()[idx];
    } else {
      next = cur->find(k);
      if (!next && create) next = &cur->set(k, Node::map(command_line_mark(o.text)));
      // An unset optional (a null left by the defaults) becomes a mapping of this override's
      // keys: its errors then point at the command line, not at a built-in default.
      else if (next && create && next->is_null()) next->set_mark(command_line_mark(o.text));
    }
    path = join_path(path, k);
    if (!next) {
      std::vector<std::string> known;
      for (const auto& e : cur->entries()) known.push_back(e.key);
      std::string hint = did_you_mean(k, known);
      throw ConfigError(command_line_mark(o.text), path,
                        "no such key in the config" + (hint.empty() ? std::string() : "; " + hint));
    }
    cur = next;
  }
  return cur;
}

// Whether `key` (dotted, list items by index) names a node of `tree`, without creating any.
bool holds(const Node& tree, const std::string& key) {
  const Node* cur = &tree;
  for (const auto& k : split(key, '.')) {
    if (k.empty()) return false;
    if (cur->is_sequence()) {
      char* end = nullptr;
      const unsigned long idx = std::strtoul(k.c_str(), &end, 10);
      if (!end || *end != 0 || idx >= cur->items().size()) return false;
      cur = &cur->items()[idx];
    } else if (cur->is_map()) {
      cur = cur->find(k);
      if (!cur) return false;
    } else {
      return false;
    }
  }
  return true;
}

void fail_missing(const Node& parent, const std::string& key, const std::string& path, const Override& o) {
  std::vector<std::string> known;
  for (const auto& e : parent.entries()) known.push_back(e.key);
  std::string hint = did_you_mean(key, known);
  throw ConfigError(command_line_mark(o.text), path,
                    "no such key in the config" + (hint.empty() ? std::string() : "; " + hint) +
                        (o.op == Override::Op::Set ? " (use +" + path + "=... to add a key)" : ""));
}

void apply(Node& tree, const Override& o) {
  auto parts = split(o.key, '.');
  for (const auto& p : parts)
    if (p.empty()) throw ConfigError(command_line_mark(o.text), o.key, "empty key segment in the override");
  Node* parent = walk(tree, parts, o.op == Override::Op::Add || o.op == Override::Op::ForceAdd, o);
  const std::string& last = parts.back();
  Node* existing = nullptr;
  std::size_t index = 0;
  if (parent->is_sequence()) {
    char* end = nullptr;
    index = std::strtoul(last.c_str(), &end, 10);
    if (end && *end == 0 && index < parent->items().size()) existing = &parent->items()[index];
    if (!existing) throw ConfigError(command_line_mark(o.text), o.key, "list index out of range");
  } else if (parent->is_map() || parent->is_null()) {
    existing = parent->find(last);
  } else {
    throw ConfigError(command_line_mark(o.text), o.key, "the parent key holds a scalar, not a mapping");
  }
  switch (o.op) {
    case Override::Op::Set:
      if (!existing) fail_missing(*parent, last, o.key, o);
      *existing = parse_value(o);
      break;
    case Override::Op::Add:
      if (existing)
        throw ConfigError(command_line_mark(o.text), o.key,
                          "the key exists already (set it with " + o.key + "=..., or use ++" + o.key + "=...)");
      parent->set(last, parse_value(o), command_line_mark(o.text));
      break;
    case Override::Op::ForceAdd:
      if (existing) *existing = parse_value(o);
      else parent->set(last, parse_value(o), command_line_mark(o.text));
      break;
    case Override::Op::Delete:
      if (!existing) fail_missing(*parent, last, o.key, o);
      if (parent->is_sequence()) parent->items().erase(parent->items().begin() + static_cast<long>(index));
      else parent->erase(last);
      break;
  }
}

std::vector<std::string> options_of_group(const std::vector<fs::path>& roots, const std::string& group) {
  std::set<std::string> out;
  for (const auto& r : roots) {
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(r / group, ec))
      if (f.path().extension() == ".yaml") out.insert(f.path().stem().string());
  }
  return {out.begin(), out.end()};
}

fs::path find_in_roots(const std::vector<fs::path>& roots, const fs::path& rel) {
  for (const auto& r : roots) {
    std::error_code ec;
    if (fs::is_regular_file(r / rel, ec)) return r / rel;
  }
  return {};
}

struct GroupChoice {
  std::string group;
  std::string option;  // empty: removed
  std::string text;
  bool used = false;
};

struct Composer {
  std::vector<fs::path> roots;
  std::vector<GroupChoice> choices;  // group overrides from the command line
  std::vector<std::string> chosen;
  int depth = 0;

  Node wrap_in_package(const std::string& group, Node body) {
    auto parts = split(group, '/');
    for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
      Node m = Node::map(body.mark());
      m.set(*it, std::move(body));
      body = std::move(m);
    }
    return body;
  }

  Node load_group(const std::string& group, const std::string& option, const Mark& at, const std::string& path) {
    fs::path file = find_in_roots(roots, fs::path(group) / with_yaml(option));
    if (file.empty()) {
      auto options = options_of_group(roots, group);
      std::string hint = did_you_mean(option, options);
      throw ConfigError(at, path,
                        "no config '" + option + "' in group '" + group + "'" + (hint.empty() ? "" : "; " + hint) +
                            " (available: " + (options.empty() ? std::string("none") : join(options)) + ")");
    }
    chosen.push_back(group + "=" + option);
    return wrap_in_package(group, load(file));
  }

  Node load(const fs::path& file) {
    if (++depth > 32) throw ConfigError(Mark{std::make_shared<const std::string>(file.string()), 0, 0}, "defaults",
                                        "defaults nest more than 32 files deep (a cycle?)");
    Node self = parse_yaml_file(file);
    if (!self.is_map())
      throw ConfigError(self.mark(), "", "expected a mapping of keys at the top of the config, got " +
                                              std::string(self.kind_name()));
    Node defaults;
    if (const Node* d = self.find("defaults")) {
      defaults = *d;
      self.erase("defaults");
    }
    if (!defaults.is_null() && !defaults.is_sequence())
      throw ConfigError(defaults.mark(), "defaults", "expected a list of config-group entries, got " +
                                                          std::string(defaults.kind_name()));
    Node result = Node::map(self.mark());
    bool self_merged = false;
    std::set<std::string> groups_here;
    for (std::size_t i = 0; i < defaults.items().size(); ++i) {
      const Node& entry = defaults.items()[i];
      const std::string path = index_path("defaults", i);
      if (entry.is_scalar()) {
        if (entry.text() == "_self_") {
          merge_into(result, self);
          self_merged = true;
          continue;
        }
        // A plain name: another config file, relative to this one or a root.
        fs::path rel = with_yaml(entry.text());
        fs::path f = fs::is_regular_file(file.parent_path() / rel) ? file.parent_path() / rel : find_in_roots(roots, rel);
        if (f.empty()) throw ConfigError(entry.mark(), path, "no config file '" + rel.string() + "' found");
        merge_into(result, load(f));
        continue;
      }
      if (!entry.is_map() || entry.entries().size() != 1)
        throw ConfigError(entry.mark(), path, "expected `group: option`, `_self_` or a config name");
      const auto& e = entry.entries().front();
      std::string option;
      if (!e.value.is_null()) {
        if (!e.value.is_scalar()) throw ConfigError(e.value.mark(), path, "expected an option name of group '" + e.key + "'");
        option = e.value.text();
      }
      groups_here.insert(e.key);
      for (auto& c : choices)
        if (c.group == e.key) {
          option = c.option;
          c.used = true;
        }
      if (option.empty() || option == "null") continue;
      merge_into(result, load_group(e.key, option, e.value.mark(), path));
    }
    if (depth == 1) {
      // `+group=option` adds groups that no defaults list named.
      for (auto& c : choices)
        if (!c.used && !c.option.empty() && c.text[0] == '+') {
          merge_into(result, load_group(c.group, c.option, command_line_mark(c.text), c.group));
          c.used = true;
        }
    }
    if (!self_merged) merge_into(result, self);
    --depth;
    return result;
  }
};

bool is_group_name(const std::vector<fs::path>& roots, const std::string& key) {
  if (key.find('.') != std::string::npos || key.empty()) return false;
  for (const auto& r : roots) {
    std::error_code ec;
    if (fs::is_directory(r / key, ec)) return true;
  }
  return false;
}

}  // namespace

std::vector<fs::path> config_search_path(const fs::path& near) {
  std::vector<fs::path> out;
  auto add = [&](const fs::path& p) {
    std::error_code ec;
    if (p.empty() || !fs::is_directory(p, ec)) return;
    fs::path c = fs::weakly_canonical(p, ec);
    for (const auto& o : out)
      if (o == c) return;
    out.push_back(c);
  };
  if (const char* env = std::getenv("ATHLETES_CONFIG_PATH"))
    for (const auto& p : split(env, ':')) add(p);
  if (!near.empty()) {
    std::error_code ec;
    for (fs::path d = fs::absolute(near, ec).parent_path(); !d.empty(); d = d.parent_path()) {
      if (d.filename() == "configs") {
        add(d);
        break;
      }
      if (d == d.parent_path()) break;
    }
  }
  add(fs::current_path() / "configs");
#ifdef ATHLETES_INSTALL_CONFIG_DIR
  add(ATHLETES_INSTALL_CONFIG_DIR);
#endif
#ifdef ATHLETES_SOURCE_CONFIG_DIR
  add(ATHLETES_SOURCE_CONFIG_DIR);
#endif
  return out;
}

void apply_override(Node& tree, const std::string& override_text) { apply(tree, parse_override(override_text)); }

ComposeResult compose(const std::string& config, const std::vector<std::string>& overrides,
                      const std::function<void(Node&)>& complete) {
  ComposeResult result;
  std::error_code ec;
  fs::path primary;
  if (fs::is_regular_file(config, ec)) {
    primary = config;
  } else {
    primary = find_in_roots(config_search_path(), with_yaml(config));
    if (primary.empty())
      throw ConfigError(Mark{std::make_shared<const std::string>(config), 0, 0}, "",
                        "no such config file, and no config of that name in the search path");
  }
  Composer composer{config_search_path(primary)};
  std::vector<Override> values;
  for (const auto& text : overrides) {
    Override o = parse_override(text);
    const bool group_form = o.op != Override::Op::ForceAdd && is_group_name(composer.roots, o.key) &&
                            (o.op == Override::Op::Delete || o.has_value) &&
                            (o.op == Override::Op::Delete ||
                             !find_in_roots(composer.roots, fs::path(o.key) / with_yaml(o.value)).empty());
    if (group_form) composer.choices.push_back({o.key, o.op == Override::Op::Delete ? "" : o.value, text});
    else values.push_back(o);
  }
  result.tree = composer.load(primary);
  for (const auto& c : composer.choices)
    if (!c.used) {
      if (c.option.empty()) {
        // `~group` for a group no defaults list names: delete the key itself.
        values.push_back(parse_override(c.text));
      } else {
        throw ConfigError(command_line_mark(c.text), c.group,
                          "no defaults entry for group '" + c.group + "' to swap (use +" + c.group + "=" + c.option +
                              " to add it)");
      }
    }
  // Overrides of `plugins` come first: completing the tree loads the plugins it names. So do
  // deletions of keys the files wrote: completing checks every key against its component, and a
  // key that a swapped group's component lacks (`agent/world_model=mlp
  // ~agent.world_model.integrator`) must be gone by then. The other overrides come after, so that
  // they can set keys only the completion fills in (the components' defaults).
  auto early = [&](const Override& o) {
    return o.key == "plugins" || o.key.rfind("plugins.", 0) == 0 || (o.op == Override::Op::Delete && holds(result.tree, o.key));
  };
  std::vector<bool> applied(values.size(), false);
  for (std::size_t i = 0; i < values.size(); ++i)
    if (early(values[i])) apply(result.tree, values[i]), applied[i] = true;
  if (complete) complete(result.tree);
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!applied[i]) apply(result.tree, values[i]);
  result.primary = primary;
  result.chosen = composer.chosen;
  return result;
}

}  // namespace athletes::config
