#pragma once
// Strict decoding of config trees into reflected aggregates, and encoding back.
// Every failure is a ConfigError with the value's mark, its dotted key path and what was expected.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "athletes/config/error.hpp"
#include "athletes/config/node.hpp"
#include "athletes/config/reflect.hpp"
#include "athletes/config/types.hpp"

namespace athletes::config {

/// A type that decodes and encodes itself (component specs do: they consult the registry).
template <class T>
concept SelfCoding = requires(const Node& n, const std::string& p, const T& t) {
  { T::from_node(n, p) } -> std::same_as<T>;
  { t.to_node() } -> std::same_as<Node>;
  { T::type_description() } -> std::convertible_to<std::string>;
};

template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};
template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};

template <class T>
concept Reflected = std::is_aggregate_v<T> && std::is_class_v<T> && !is_vector<T>::value &&
                    !is_bounded<T>::value && !is_required<T>::value && !SelfCoding<T>;

std::string join_path(const std::string& path, std::string_view key);
std::string index_path(const std::string& path, std::size_t index);

// Scalar primitives (config/codec.cpp).
bool decode_bool(const Node& n, const std::string& path);
std::int64_t decode_int(const Node& n, const std::string& path, std::int64_t lo, std::int64_t hi,
                        std::string_view what);
std::uint64_t decode_uint(const Node& n, const std::string& path, std::uint64_t hi, std::string_view what);
double decode_double(const Node& n, const std::string& path, double max_magnitude, std::string_view what);
std::string decode_string(const Node& n, const std::string& path);
std::size_t decode_enum(const Node& n, const std::string& path, const std::vector<std::string>& names);
[[noreturn]] void fail_range(const Node& n, const std::string& path, const std::string& value,
                             const std::string& lo, const std::string& hi);
void expect_map(const Node& n, const std::string& path, std::string_view what);
[[noreturn]] void fail_unknown_key(const Node::Entry& e, const std::string& path, std::string_view owner,
                                   const std::vector<std::string>& known);
[[noreturn]] void fail_retired_key(const Node::Entry& e, const std::string& path, const std::string& why);
[[noreturn]] void fail_missing_key(const Node& n, const std::string& path, std::string_view key);
std::string format_double(double v);

template <class T>
std::string type_name();

template <class E>
std::vector<std::string> enum_name_list() {
  std::vector<std::string> out;
  for (auto n : enum_names(E{})) out.emplace_back(n);
  return out;
}

template <class T>
void decode(const Node& n, T& out, const std::string& path, std::string_view owner = {});

template <Reflected T>
void decode_struct(const Node& n, T& out, const std::string& path, std::string_view owner) {
  if (n.is_null()) {
    // Every field keeps its default; required ones are still missing.
  } else {
    expect_map(n, path, owner.empty() ? std::string_view("a mapping") : owner);
  }
  constexpr auto& names = reflect::field_names<T>;
  std::vector<bool> seen(names.size(), false);
  if (n.is_map()) {
    for (const auto& e : n.entries()) {
      bool matched = false;
      std::size_t index = 0;
      reflect::for_each_field(out, [&](std::string_view name, auto& field) {
        if (!matched && name == e.key) {
          collecting([&] { decode(e.value, field, join_path(path, name)); });
          matched = true;
          seen[index] = true;
        }
        ++index;
      });
      if (!matched) {
        collecting([&] {
          // A key the component no longer takes, with where it went (`static retired(key)`).
          if constexpr (requires(std::string_view k) { { T::retired(k) } -> std::same_as<std::optional<std::string>>; }) {
            if (auto why = T::retired(e.key)) fail_retired_key(e, path, *why);
          }
          fail_unknown_key(e, path, owner, std::vector<std::string>(names.begin(), names.end()));
        });
      }
    }
  }
  std::size_t index = 0;
  reflect::for_each_field(out, [&](std::string_view name, auto& field) {
    using F = std::remove_cvref_t<decltype(field)>;
    if constexpr (is_required<F>::value) {
      if (!seen[index]) collecting([&] { fail_missing_key(n, path, name); });
    }
    ++index;
  });
}

template <class T>
void decode(const Node& n, T& out, const std::string& path, std::string_view owner) {
  if constexpr (std::is_same_v<T, bool>) {
    out = decode_bool(n, path);
  } else if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
    out = static_cast<T>(decode_int(n, path, std::numeric_limits<T>::min(), std::numeric_limits<T>::max(),
                                    type_name<T>()));
  } else if constexpr (std::is_integral_v<T>) {
    out = static_cast<T>(decode_uint(n, path, std::numeric_limits<T>::max(), type_name<T>()));
  } else if constexpr (std::is_floating_point_v<T>) {
    out = static_cast<T>(decode_double(n, path, std::numeric_limits<T>::max(), type_name<T>()));
  } else if constexpr (std::is_same_v<T, std::string>) {
    out = decode_string(n, path);
  } else if constexpr (NamedEnum<T>) {
    out = static_cast<T>(decode_enum(n, path, enum_name_list<T>()));
  } else if constexpr (is_bounded<T>::value) {
    using V = decltype(out.value);
    V v{};
    decode(n, v, path);
    if (v < T::lo || v > T::hi) {
      auto show = [](V x) {
        if constexpr (std::is_floating_point_v<V>) return format_double(x);
        else return std::to_string(x);
      };
      fail_range(n, path, show(v), show(T::lo), show(T::hi));
    }
    out.value = v;
  } else if constexpr (is_required<T>::value) {
    decode(n, out.value, path);
    out.present = true;
  } else if constexpr (is_optional<T>::value) {
    if (n.is_null()) {
      out.reset();
    } else {
      typename T::value_type v{};
      decode(n, v, path);
      out = std::move(v);
    }
  } else if constexpr (is_vector<T>::value) {
    if (!n.is_sequence())
      throw ConfigError(n.mark(), path, "expected a list of " + type_name<typename T::value_type>() + ", got " +
                                            std::string(n.kind_name()));
    T result;
    result.reserve(n.items().size());
    for (std::size_t i = 0; i < n.items().size(); ++i) {
      typename T::value_type v{};
      decode(n.items()[i], v, index_path(path, i));
      result.push_back(std::move(v));
    }
    out = std::move(result);
  } else if constexpr (SelfCoding<T>) {
    out = T::from_node(n, path);
  } else if constexpr (Reflected<T>) {
    decode_struct(n, out, path, owner);
  } else {
    static_assert(sizeof(T) == 0, "this field type cannot be read from a config");
  }
}

template <class T>
Node encode(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return Node::scalar(v ? "true" : "false");
  } else if constexpr (std::is_integral_v<T>) {
    return Node::scalar(std::to_string(v));
  } else if constexpr (std::is_floating_point_v<T>) {
    return Node::scalar(format_double(static_cast<double>(v)));
  } else if constexpr (std::is_same_v<T, std::string>) {
    return Node::scalar(v, {}, true);
  } else if constexpr (NamedEnum<T>) {
    return Node::scalar(std::string(name_of(v)));
  } else if constexpr (is_bounded<T>::value || is_required<T>::value) {
    return encode(v.value);
  } else if constexpr (is_optional<T>::value) {
    return v ? encode(*v) : Node{};
  } else if constexpr (is_vector<T>::value) {
    Node seq = Node::sequence();
    for (const auto& x : v) seq.push_back(encode(x));
    return seq;
  } else if constexpr (SelfCoding<T>) {
    return v.to_node();
  } else if constexpr (Reflected<T>) {
    Node map = Node::map();
    reflect::for_each_field(v, [&](std::string_view name, const auto& field) {
      map.set(std::string(name), encode(field));
    });
    return map;
  } else {
    static_assert(sizeof(T) == 0, "this field type cannot be written to a config");
  }
}

template <class T>
std::string type_name() {
  if constexpr (std::is_same_v<T, bool>) return "bool";
  else if constexpr (std::is_integral_v<T>) {
    return std::string(std::is_signed_v<T> ? "int" : "uint") + std::to_string(8 * sizeof(T));
  } else if constexpr (std::is_same_v<T, float>) return "float32";
  else if constexpr (std::is_floating_point_v<T>) return "float64";
  else if constexpr (std::is_same_v<T, std::string>) return "string";
  else if constexpr (NamedEnum<T>) return "one of {" + join(enum_name_list<T>(), ", ") + "}";
  else if constexpr (is_bounded<T>::value) {
    using V = decltype(T{}.value);
    auto show = [](V x) {
      if constexpr (std::is_floating_point_v<V>) return format_double(x);
      else return std::to_string(x);
    };
    return type_name<V>() + " in [" + show(T::lo) + ", " + show(T::hi) + "]";
  } else if constexpr (is_required<T>::value) return type_name<decltype(T{}.value)>() + " (required)";
  else if constexpr (is_optional<T>::value) return "optional " + type_name<typename T::value_type>();
  else if constexpr (is_vector<T>::value) return "list of " + type_name<typename T::value_type>();
  else if constexpr (SelfCoding<T>) return T::type_description();
  else return "mapping";
}

/// One line of a component's help page.
struct FieldInfo {
  std::string name;
  std::string type;
  std::string default_value;  // as YAML, on one line
};

std::string one_line_yaml(const Node& n);

/// Every field of T with its type and default; a nested struct's fields under dotted names
/// (`borrow.reward`), so that a help page shows what can be set.
template <Reflected T>
std::vector<FieldInfo> describe(const T& defaults = T{}, const std::string& prefix = "") {
  std::vector<FieldInfo> out;
  reflect::for_each_field(defaults, [&](std::string_view name, const auto& field) {
    using F = std::remove_cvref_t<decltype(field)>;
    const std::string full = prefix + std::string(name);
    if constexpr (Reflected<F>) {
      for (auto& f : describe<F>(field, full + ".")) out.push_back(std::move(f));
    } else {
      std::string def = is_required<F>::value ? std::string("(required)") : one_line_yaml(encode(field));
      out.push_back({full, type_name<F>(), def});
    }
  });
  return out;
}

}  // namespace athletes::config
