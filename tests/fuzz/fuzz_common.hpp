// SPDX-License-Identifier: MIT
// Shared helpers of the libFuzzer harnesses: an invariant check that aborts with a message
// (libFuzzer records the input that made it fail) and a little byte reader.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace dualmotor::fuzz {

/// Aborts (a crash for libFuzzer, which saves the input) when `ok` is false.
inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
    std::abort();
  }
}

/// Reads little-endian values from the fuzzer's bytes; past the end it yields zeros.
class Bytes {
 public:
  Bytes(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  /// True while unread bytes remain.
  bool more() const { return i_ < n_; }
  /// Bytes not read yet.
  std::size_t left() const { return n_ - i_; }
  /// One byte (0 past the end).
  std::uint8_t u8() { return i_ < n_ ? p_[i_++] : std::uint8_t{0}; }
  /// Two bytes, little-endian.
  std::uint16_t u16() {
    const std::uint16_t lo = u8();
    return static_cast<std::uint16_t>(lo | (static_cast<std::uint16_t>(u8()) << 8));
  }
  /// A signed 16-bit value scaled to [-1, 1).
  double unit() { return static_cast<double>(static_cast<std::int16_t>(u16())) / 32768.0; }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t i_ = 0;
};

}  // namespace dualmotor::fuzz
