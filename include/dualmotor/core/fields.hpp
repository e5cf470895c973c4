// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Field lists: every Config struct has one static `visit_fields(v)` that calls
/// `v(name, member pointer, unit, doc)` once per field, in declaration order. The list drives
/// the Python bindings, the robot description files (JSON), the validation paths of their
/// errors and docs/parameters.md. It is compile-time only: nothing here runs in a control step.

#include <cstddef>
#include <type_traits>
#include <utility>

namespace dualmotor {

namespace detail {
/// A visitor that accepts any field (used to detect a field list).
struct FieldProbe {
  /// Accepts one field and does nothing.
  template <typename T, typename M>
  void operator()(const char* /*name*/, M T::* /*member*/, const char* /*unit*/,
                  const char* /*doc*/) const noexcept {}
};
}  // namespace detail

/// True when `T` has a field list (a static `visit_fields(visitor)`).
template <typename T, typename = void>
struct has_fields : std::false_type {};

/// True when `T` has a field list (a static `visit_fields(visitor)`).
template <typename T>
struct has_fields<T, std::void_t<decltype(T::visit_fields(std::declval<detail::FieldProbe&>()))>>
    : std::true_type {};

/// `has_fields<T>::value`.
template <typename T>
inline constexpr bool has_fields_v = has_fields<T>::value;

/// Number of entries in `T`'s field list.
template <typename T>
std::size_t field_count() noexcept {
  std::size_t n = 0;
  T::visit_fields([&n](const char*, auto, const char*, const char*) { ++n; });
  return n;
}

}  // namespace dualmotor
