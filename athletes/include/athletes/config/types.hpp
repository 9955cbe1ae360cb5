#pragma once
// Field types that carry validation in their type, so a Config stays a plain aggregate.
#include <array>
#include <string_view>
#include <type_traits>

namespace athletes::config {

/// A number that must lie in [Lo, Hi]; decoding outside fails with the range in the message.
template <class T, auto Lo, auto Hi>
struct Bounded {
  static_assert(std::is_arithmetic_v<T>);
  T value{};
  constexpr Bounded() = default;
  constexpr Bounded(T v) : value(v) {}  // NOLINT: implicit on purpose, a Bounded<int> is an int
  constexpr operator T() const { return value; }
  static constexpr T lo = static_cast<T>(Lo);
  static constexpr T hi = static_cast<T>(Hi);
};

/// A value the config must give: there is no default.
template <class T>
struct Required {
  T value{};
  bool present = false;
  const T& operator*() const { return value; }
  const T* operator->() const { return &value; }
};

template <class T>
struct is_bounded : std::false_type {};
template <class T, auto Lo, auto Hi>
struct is_bounded<Bounded<T, Lo, Hi>> : std::true_type {};

template <class T>
struct is_required : std::false_type {};
template <class T>
struct is_required<Required<T>> : std::true_type {};

namespace detail {
template <std::size_t N>
constexpr std::array<std::string_view, N> split_enum_names(std::string_view all) {
  std::array<std::string_view, N> out{};
  std::size_t k = 0;
  while (!all.empty() && k < N) {
    auto comma = all.find(',');
    auto word = all.substr(0, comma);
    while (!word.empty() && word.front() == ' ') word.remove_prefix(1);
    while (!word.empty() && word.back() == ' ') word.remove_suffix(1);
    out[k++] = word;
    if (comma == std::string_view::npos) break;
    all.remove_prefix(comma + 1);
  }
  return out;
}
template <class... T>
constexpr std::size_t count_args(T...) {
  return sizeof...(T);
}
}  // namespace detail

/// An enum decoded and printed by name: ATHLETES_ENUM(Integrator, euler, semi_implicit_euler, rk4)
#define ATHLETES_ENUM(Name, ...)                                                                   \
  enum class Name { __VA_ARGS__ };                                                                 \
  [[maybe_unused]] constexpr auto enum_names(Name) {                                               \
    enum Name##_counter { __VA_ARGS__ };                                                           \
    return ::athletes::config::detail::split_enum_names<::athletes::config::detail::count_args(   \
        __VA_ARGS__)>(#__VA_ARGS__);                                                               \
  }

template <class E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) { enum_names(e); };

template <NamedEnum E>
constexpr std::string_view name_of(E e) {
  return enum_names(E{})[static_cast<std::size_t>(e)];
}

}  // namespace athletes::config
