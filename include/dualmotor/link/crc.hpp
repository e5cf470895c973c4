// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, no reflection, no final XOR)
/// for the host <-> MCU frame link. Table-driven; the 512-byte table is built at compile time.

#include <array>
#include <cstddef>
#include <cstdint>

namespace dualmotor::link {

/// Initial value of a CRC-16/CCITT-FALSE computation.
inline constexpr std::uint16_t kCrc16Init = 0xFFFFu;

namespace detail {

constexpr std::array<std::uint16_t, 256> make_crc16_table() noexcept {
  std::array<std::uint16_t, 256> t{};
  for (std::uint32_t i = 0; i < 256u; ++i) {
    std::uint32_t c = i << 8;
    for (int b = 0; b < 8; ++b) c = (c & 0x8000u) != 0u ? (c << 1) ^ 0x1021u : c << 1;
    t[i] = static_cast<std::uint16_t>(c & 0xFFFFu);
  }
  return t;
}

inline constexpr std::array<std::uint16_t, 256> kCrc16Table = make_crc16_table();

}  // namespace detail

/// Continues a CRC-16/CCITT-FALSE over `n` bytes at `data`, starting from `crc` (kCrc16Init for
/// a new computation; the result of a previous call to continue one). @rt_safe
constexpr std::uint16_t crc16_update(std::uint16_t crc, const std::uint8_t* data,
                                     std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    const auto idx = static_cast<std::uint8_t>((crc >> 8) ^ data[i]);
    crc = static_cast<std::uint16_t>((crc << 8) ^ detail::kCrc16Table[idx]);
  }
  return crc;
}

/// CRC-16/CCITT-FALSE of `n` bytes at `data` (check value: "123456789" -> 0x29B1). @rt_safe
constexpr std::uint16_t crc16(const std::uint8_t* data, std::size_t n) noexcept {
  return crc16_update(kCrc16Init, data, n);
}

}  // namespace dualmotor::link
