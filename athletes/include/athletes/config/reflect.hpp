#pragma once
// Field names of plain aggregates without listing them: Boost.PFR (1.81) supplies the fields, and
// the names are read from __PRETTY_FUNCTION__ of a template instantiated with a pointer to each
// field of a never-defined object -- the C++20 technique Boost.PFR 1.84 uses for its field names.
#include <array>
#include <boost/pfr.hpp>
#include <cstddef>
#include <string_view>
#include <type_traits>
#include <utility>

namespace athletes::reflect {
namespace detail {

template <class T>
struct wrapper {
  const T value;
};
// Declared, never defined: only its members' addresses are used, in constant expressions.
template <class T>
extern const wrapper<T> fake_object;

template <class T>
struct pointer_holder {
  const T* pointer;
};

template <class T, std::size_t I>
consteval auto field_pointer() {
  using Field = std::remove_cvref_t<decltype(boost::pfr::detail::sequence_tuple::get<I>(
      boost::pfr::detail::tie_as_tuple(fake_object<T>.value)))>;
  return pointer_holder<Field>{&boost::pfr::detail::sequence_tuple::get<I>(
      boost::pfr::detail::tie_as_tuple(fake_object<T>.value))};
}

template <auto Pointer>
consteval std::string_view pretty_name() {
  // GCC prints "... [with auto Pointer = pointer_holder<int>{(& fake_object<S>.wrapper<S>::value.S::field)}; ...]",
  // clang "... [Pointer = pointer_holder<int>{&fake_object.value.field}]".
  std::string_view s = __PRETTY_FUNCTION__;
  auto end = s.rfind(")}");
  if (end == std::string_view::npos) end = s.rfind("}]");
  const auto sep = s.find_last_of(":.", end - 1);
  return s.substr(sep + 1, end - sep - 1);
}

template <class T, std::size_t... I>
consteval auto field_names_impl(std::index_sequence<I...>) {
  return std::array<std::string_view, sizeof...(I)>{pretty_name<field_pointer<T, I>()>()...};
}

}  // namespace detail

template <class T>
inline constexpr std::size_t field_count = boost::pfr::tuple_size_v<T>;

/// The names of T's fields, in declaration order.
template <class T>
inline constexpr auto field_names = detail::field_names_impl<T>(std::make_index_sequence<field_count<T>>{});

/// Calls f(name, field) for every field of `value`.
template <class T, class F>
void for_each_field(T& value, F&& f) {
  constexpr auto& names = field_names<std::remove_const_t<T>>;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f(names[I], boost::pfr::get<I>(value)), ...);
  }(std::make_index_sequence<field_count<std::remove_const_t<T>>>{});
}

}  // namespace athletes::reflect
