// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Field lists: every bound struct (the Config structs, the inputs and outputs such as
/// Measurements, Command, PidOutput, the status structs such as LiftStatus and SafetyFault, and
/// the simulator's scenario and result structs) has one static `visit_fields(v)`, written in the
/// struct next to its members, that calls `v(name, member pointer, unit, doc)` once per data
/// member, in declaration order. The lists drive the Python bindings (every attribute and its
/// docstring), the robot description files (JSON), the validation paths of their errors and
/// docs/parameters.md; tests/test_robot_io.cpp checks that every data member is listed. They
/// are compile-time only: nothing here runs in a control step.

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
