// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A fixed-size text line with integer and fixed-point formatting: the firmware's replacement
/// for printf (which would pull in newlib's formatted I/O, its heap use and double arithmetic).

#include <cstddef>
#include <cstdint>

namespace dualmotor::fw {

/// A NUL-terminated line of at most kCapacity - 1 characters (longer output is cut).
class Line {
 public:
  static constexpr std::size_t kCapacity = 192;  ///< buffer size including the NUL

  /// Appends `s`.
  Line& operator<<(const char* s) noexcept {
    while (s != nullptr && *s != '\0') put(*s++);
    return *this;
  }
  /// Appends `v` in decimal.
  Line& operator<<(std::uint64_t v) noexcept {
    char d[20];
    int n = 0;
    do {
      d[n++] = static_cast<char>('0' + static_cast<int>(v % 10u));
      v /= 10u;
    } while (v != 0u);
    while (n > 0) put(d[--n]);
    return *this;
  }
  /// Appends `v` in decimal.
  Line& operator<<(std::int64_t v) noexcept {
    if (v < 0) {
      put('-');
      return *this << (~static_cast<std::uint64_t>(v) + 1u);
    }
    return *this << static_cast<std::uint64_t>(v);
  }
  /// Appends `v` in decimal.
  Line& operator<<(std::uint32_t v) noexcept { return *this << static_cast<std::uint64_t>(v); }
  /// Appends `v` in decimal.
  Line& operator<<(int v) noexcept { return *this << static_cast<std::int64_t>(v); }
  /// Appends `v` with `decimals` digits after the point (float arithmetic only; |v| < 2e9).
  Line& fixed(float v, int decimals) noexcept {
    if (!(v == v)) return *this << "nan";
    if (v < 0.0F) {
      put('-');
      v = -v;
    }
    std::uint32_t scale = 1;
    for (int i = 0; i < decimals; ++i) scale *= 10u;
    const float scaled = v * static_cast<float>(scale) + 0.5F;
    if (scaled >= 4.0e9F) return *this << "inf";
    const auto u = static_cast<std::uint32_t>(scaled);
    *this << (u / scale);
    if (decimals > 0) {
      put('.');
      std::uint32_t frac = u % scale;
      for (std::uint32_t d = scale / 10u; d > 0u; d /= 10u) {
        put(static_cast<char>('0' + static_cast<int>(frac / d)));
        frac %= d;
      }
    }
    return *this;
  }
  /// The text.
  const char* c_str() const noexcept { return buf_; }
  /// Number of characters.
  std::size_t size() const noexcept { return n_; }
  /// Empties the line.
  void clear() noexcept {
    n_ = 0;
    buf_[0] = '\0';
  }

 private:
  void put(char c) noexcept {
    if (n_ + 1u >= kCapacity) return;
    buf_[n_++] = c;
    buf_[n_] = '\0';
  }
  char buf_[kCapacity] = {};
  std::size_t n_ = 0;
};

}  // namespace dualmotor::fw
