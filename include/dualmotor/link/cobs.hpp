// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Consistent Overhead Byte Stuffing (COBS): turns any byte string into one without 0x00, so
/// that 0x00 can delimit frames on a byte stream. Overhead: one byte per started block of 254
/// input bytes. Fixed buffers supplied by the caller; no heap; noexcept.

#include <cstddef>
#include <cstdint>

namespace dualmotor::link {

/// Largest COBS encoding of `n` input bytes (without the 0x00 delimiter).
constexpr std::size_t cobs_max_encoded_size(std::size_t n) noexcept { return n + n / 254u + 1u; }

/// COBS-encodes `n` bytes at `in` into `out` (capacity `cap`), without a delimiter.
/// @return the number of bytes written, or 0 when `cap` is too small (an encoding is never
/// empty: the empty input encodes to {0x01}). @rt_safe
constexpr std::size_t cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out,
                                  std::size_t cap) noexcept {
  if (cap == 0u) return 0u;
  std::size_t code_pos = 0;  // where the current block's code byte goes
  std::size_t o = 1;         // next output position
  std::uint8_t code = 1;     // 1 + number of non-zero bytes in the current block
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0u) {
      out[code_pos] = code;
      code_pos = o++;
      code = 1;
      if (code_pos >= cap) return 0u;
      continue;
    }
    if (o >= cap) return 0u;
    out[o++] = in[i];
    ++code;
    if (code == 0xFFu && i + 1u < n) {  // a full block of 254 bytes, and more input follows
      out[code_pos] = code;
      code_pos = o++;
      code = 1;
      if (code_pos >= cap) return 0u;
    }
  }
  out[code_pos] = code;
  return o;
}

/// Result of cobs_decode().
enum class CobsResult : std::uint8_t {
  kOk = 0,         ///< decoded
  kZeroByte = 1,   ///< the input contains 0x00 (a delimiter inside a frame)
  kTruncated = 2,  ///< a code byte announces more bytes than the input holds
  kTooLong = 3,    ///< the decoded data does not fit into the output buffer
  kEmpty = 4,      ///< the input is empty (no code byte)
};

/// COBS-decodes `n` bytes at `in` (without the delimiter) into `out` (capacity `cap`);
/// `size` receives the decoded length (valid with kOk only). @rt_safe
constexpr CobsResult cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out,
                                 std::size_t cap, std::size_t& size) noexcept {
  size = 0;
  if (n == 0u) return CobsResult::kEmpty;
  std::size_t i = 0;
  std::size_t o = 0;
  while (i < n) {
    const std::uint8_t code = in[i++];
    if (code == 0u) return CobsResult::kZeroByte;
    const std::size_t run = static_cast<std::size_t>(code) - 1u;
    if (run > n - i) return CobsResult::kTruncated;
    for (std::size_t k = 0; k < run; ++k) {
      const std::uint8_t b = in[i++];
      if (b == 0u) return CobsResult::kZeroByte;
      if (o >= cap) return CobsResult::kTooLong;
      out[o++] = b;
    }
    if (code != 0xFFu && i < n) {  // the block ended with a zero (except the last block)
      if (o >= cap) return CobsResult::kTooLong;
      out[o++] = 0u;
    }
  }
  size = o;
  return CobsResult::kOk;
}

}  // namespace dualmotor::link
