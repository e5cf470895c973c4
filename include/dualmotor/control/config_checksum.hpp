// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A checksum of a lift configuration (issue 13, case 25): CRC-32 over every field of the field
/// lists (visit_fields), in order, so that a configuration that was corrupted in storage or
/// edited without re-deriving its checksum is refused before the controller runs on it. Floating
/// values enter as IEEE single-precision bit patterns (-0 counts as +0, every NaN as one NaN:
/// digits beyond float precision are not covered), integers and enums
/// as 64-bit two's complement, booleans as one byte. Configuration time only: never in a step.

#include <cstdint>
#include <cstring>
#include <type_traits>

#include "dualmotor/control/lift_model.hpp"

namespace dualmotor {

namespace detail {

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of `n` bytes, continuing `crc`.
constexpr std::uint32_t crc32_update(std::uint32_t crc, const unsigned char* p,
                                     std::size_t n) noexcept {
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// Visits the field lists recursively and folds every leaf into the CRC.
template <typename Owner>
struct ChecksumVisitor {
  const Owner* obj;
  std::uint32_t* crc;

  template <typename M>
  void operator()(const char*, M Owner::*member, const char*, const char*) const noexcept {
    fold(obj->*member, *crc);
  }

  template <typename T>
  static void fold(const T& v, std::uint32_t& crc) noexcept {
    if constexpr (std::is_same_v<T, bool>) {
      const unsigned char b = v ? 1 : 0;
      crc = crc32_update(crc, &b, 1);
    } else if constexpr (std::is_floating_point_v<T>) {
      float f = static_cast<float>(v);
      if (f == 0.0f) f = 0.0f;           // -0 -> +0
      std::uint32_t bits = 0x7FC00000u;  // one NaN
      if (f == f) std::memcpy(&bits, &f, sizeof bits);
      unsigned char b[4];
      for (int i = 0; i < 4; ++i) b[i] = static_cast<unsigned char>(bits >> (8 * i));
      crc = crc32_update(crc, b, 4);
    } else if constexpr (std::is_enum_v<T> || std::is_integral_v<T>) {
      const auto u = static_cast<std::uint64_t>(static_cast<long long>(v));
      unsigned char b[8];
      for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(u >> (8 * i));
      crc = crc32_update(crc, b, 8);
    } else {
      T::visit_fields(ChecksumVisitor<T>{&v, &crc});
    }
  }
};

}  // namespace detail

/// CRC-32 of every field of `cfg` (see the file comment). Not real-time (visits every field).
template <typename S>
std::uint32_t config_checksum(const LiftConfig<S>& cfg) noexcept {
  std::uint32_t crc = 0;
  detail::ChecksumVisitor<LiftConfig<S>>::fold(cfg, crc);
  return crc;
}

/// Appends an issue to `v` when `config_checksum(cfg)` differs from `expected` (the value the
/// configuration was released with: a robot file's or a firmware image's record).
template <typename S>
void check_config_checksum(const LiftConfig<S>& cfg, std::uint32_t expected,
                           Validation& v) noexcept {
  const std::uint32_t got = config_checksum(cfg);
  if (got == expected) return;
  v.add(Issue{"lift", "checksum", static_cast<double>(got), static_cast<double>(expected),
              static_cast<double>(expected), false, false,
              "the configuration's CRC-32 differs from the one it was released with"});
}

}  // namespace dualmotor
