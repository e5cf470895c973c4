// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Validation results: every configuration problem as data, never as an exception.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>

namespace dualmotor {

namespace detail {

/// `T` in a non-deduced context (range bounds take the value's type).
template <typename T>
struct SameType {
  using type = T;  ///< the type itself
};
/// `T` in a non-deduced context.
template <typename T>
using Same = typename SameType<T>::type;

/// `v` as a double (exact, no conversion needed).
inline double widen(double v) noexcept { return v; }

/// An integer as a double, exact for |v| < 2^53, built from its bits with integer operations
/// (no soft-float helper on a single-precision FPU).
inline double widen_int(long long v) noexcept {
  if (v == 0) return 0.0;
  const bool neg = v < 0;
  unsigned long long m =
      neg ? 0ull - static_cast<unsigned long long>(v) : static_cast<unsigned long long>(v);
  int e = 63;
  while ((m >> e) == 0ull) --e;  // highest set bit
  const unsigned long long frac =
      e >= 52 ? (m >> (e - 52)) & ((1ull << 52) - 1ull) : (m << (52 - e)) & ((1ull << 52) - 1ull);
  const unsigned long long bits =
      (neg ? (1ull << 63) : 0ull) | (static_cast<unsigned long long>(e + 1023) << 52) | frac;
  double d;
  static_assert(sizeof d == sizeof bits, "double must be 64 bits");
  __builtin_memcpy(&d, &bits, sizeof d);
  return d;
}

/// `v` as a double, exactly, by rebuilding the bit pattern with integer operations: the same
/// value as `static_cast<double>(v)` without the double soft-float helper that the conversion
/// costs on a single-precision FPU (the firmware's symbol check forbids it).
inline double widen(float v) noexcept {
  static_assert(sizeof(float) == 4 && sizeof(double) == 8 &&
                    std::numeric_limits<float>::is_iec559 && std::numeric_limits<double>::is_iec559,
                "IEEE-754 binary32 and binary64 expected");
  std::uint32_t f = 0;
  std::memcpy(&f, &v, sizeof f);
  const std::uint64_t sign = static_cast<std::uint64_t>(f >> 31) << 63;
  std::uint32_t exp = (f >> 23) & 0xFFu;
  std::uint64_t man = f & 0x7FFFFFu;
  std::uint64_t bits = 0;
  if (exp == 0xFFu) {  // inf, nan
    bits = sign | (0x7FFull << 52) | (man << 29);
  } else if (exp == 0u && man == 0u) {  // +-0
    bits = sign;
  } else {
    int e = static_cast<int>(exp);
    if (e == 0) {  // subnormal float: normalise (every float is normal as a double)
      e = 1;
      while ((man & 0x800000u) == 0u) {
        man <<= 1;
        --e;
      }
      man &= 0x7FFFFFu;
    }
    bits = sign | (static_cast<std::uint64_t>(e - 127 + 1023) << 52) | (man << 29);
  }
  double d = 0.0;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

}  // namespace detail

/// One configuration problem: `section.field = value` lies outside the valid range.
///
/// The range is an interval with open or closed ends; `note` (optional, static text) explains a
/// constraint that involves other fields (e.g. "must be below em1.peak_torque").
struct Issue {
  const char* section = "";    ///< block or struct the field belongs to, e.g. "actuator"
  const char* field = "";      ///< field name, e.g. "R1" or "em1.inertia"
  double value = 0.0;          ///< offending value (may be non-finite)
  double lo = 0.0;             ///< lower end of the valid range
  double hi = 0.0;             ///< upper end of the valid range
  bool lo_open = false;        ///< lower end excluded
  bool hi_open = false;        ///< upper end excluded
  const char* note = nullptr;  ///< extra explanation, static storage, may be null

  /// Writes "section.field = value is outside the valid range [lo, hi) (note)" into `buf`.
  /// @return the number of characters that the full message needs (like `snprintf`).
  /// @rt_safe
  int format(char* buf, std::size_t size) const noexcept {
    char lo_s[32];
    char hi_s[32];
    format_bound(lo, lo_s, sizeof lo_s);
    format_bound(hi, hi_s, sizeof hi_s);
    const char* sep = (section != nullptr && section[0] != '\0') ? "." : "";
    return std::snprintf(buf, size, "%s%s%s = %.6g is outside the valid range %c%s, %s%c%s%s%s",
                         section != nullptr ? section : "", sep, field, value, lo_open ? '(' : '[',
                         lo_s, hi_s, hi_open ? ')' : ']', note != nullptr ? " (" : "",
                         note != nullptr ? note : "", note != nullptr ? ")" : "");
  }

 private:
  static void format_bound(double b, char* out, std::size_t n) noexcept {
    if (std::isinf(b)) {
      std::snprintf(out, n, "%s", b > 0 ? "inf" : "-inf");
    } else {
      std::snprintf(out, n, "%.6g", b);
    }
  }
};

/// The result of `validate()`: a fixed-capacity list of every problem found (no heap).
///
/// Checks record an Issue when the value is outside the range *or* not finite.
class Validation {
 public:
  static constexpr std::size_t kCapacity = 32;  ///< issues kept; further ones are counted only

  /// True when no problem was found.
  bool ok() const noexcept { return count_ == 0 && dropped_ == 0; }
  /// Same as ok().
  explicit operator bool() const noexcept { return ok(); }
  /// Number of issues stored (at most kCapacity).
  std::size_t size() const noexcept { return count_; }
  /// Issues found beyond the capacity (reported, not stored).
  std::size_t dropped() const noexcept { return dropped_; }
  /// Issue `i` (precondition: i < size()).
  const Issue& operator[](std::size_t i) const noexcept { return issues_[i]; }
  /// First stored issue (range-for support).
  const Issue* begin() const noexcept { return issues_.data(); }
  /// One past the last stored issue.
  const Issue* end() const noexcept { return issues_.data() + count_; }

  /// Records an issue unconditionally.
  void add(const Issue& issue) noexcept {
    if (count_ < kCapacity) {
      issues_[count_++] = issue;
    } else {
      ++dropped_;
    }
  }

  /// Checks `lo <= value <= hi` (ends excluded when `*_open`) and finiteness, comparing in the
  /// value's own floating-point type (the bounds are converted to it, at compile time for
  /// constants: a float configuration needs no double arithmetic).
  template <typename T, std::enable_if_t<std::is_floating_point<T>::value, int> = 0>
  void range(const char* section, const char* field, T value, detail::Same<T> lo,
             detail::Same<T> hi, bool lo_open = false, bool hi_open = false,
             const char* note = nullptr) noexcept {
    const bool finite = std::isfinite(value);
    const bool above = lo_open ? value > lo : value >= lo;
    const bool below = hi_open ? value < hi : value <= hi;
    if (!finite || !above || !below) {
      add(Issue{section, field, detail::widen(value), detail::widen(lo), detail::widen(hi), lo_open,
                hi_open, note});
    }
  }
  /// Checks `lo <= value <= hi` for an integer `value`, in integers (the bounds are integral
  /// constants; no floating-point arithmetic at run time).
  template <typename T, std::enable_if_t<std::is_integral<T>::value, int> = 0>
  void range(const char* section, const char* field, T value, long long lo, long long hi,
             bool lo_open = false, bool hi_open = false, const char* note = nullptr) noexcept {
    const long long v = static_cast<long long>(value);
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    if (!above || !below) {
      add(Issue{section, field, detail::widen_int(v), detail::widen_int(lo), detail::widen_int(hi),
                lo_open, hi_open, note});
    }
  }
  /// 0 < value <= kMaxMagnitude (finite).
  template <typename T>
  void positive(const char* section, const char* field, T value,
                const char* note = nullptr) noexcept {
    range(section, field, value, 0.0, kMaxMagnitude, true, false, note);
  }
  /// 0 <= value <= kMaxMagnitude (finite).
  template <typename T>
  void non_negative(const char* section, const char* field, T value,
                    const char* note = nullptr) noexcept {
    range(section, field, value, 0.0, kMaxMagnitude, false, false, note);
  }
  /// |value| <= kMaxMagnitude (finite).
  template <typename T>
  void finite(const char* section, const char* field, T value,
              const char* note = nullptr) noexcept {
    range(section, field, value, -kMaxMagnitude, kMaxMagnitude, false, false, note);
  }
  /// Appends every issue of `other`.
  void merge(const Validation& other) noexcept {
    for (const Issue& i : other) add(i);
    dropped_ += other.dropped_;
  }

  /// Writes all messages, one per line, into `buf`; returns the length needed.
  int format(char* buf, std::size_t size) const noexcept {
    std::size_t used = 0;
    int total = 0;
    for (std::size_t k = 0; k < count_; ++k) {
      const std::size_t room = used < size ? size - used : 0;
      const int n = issues_[k].format(room > 0 ? buf + used : nullptr, room);
      if (n < 0) return n;
      total += n;
      used += static_cast<std::size_t>(n);
      if (k + 1 < count_) {
        if (used + 1 < size) {
          buf[used] = '\n';
          buf[used + 1] = '\0';
        }
        ++used;
        ++total;
      }
    }
    if (count_ == 0 && size > 0) buf[0] = '\0';
    return total;
  }

  /// Infinity, for open-ended ranges.
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  /// The bound of positive(), non_negative() and finite() (issue 13): no configured quantity of
  /// this library reaches 1e9 in SI units, and a few of them multiplied stay far from the float
  /// range, so that a field without a tighter physical range still cannot overflow a derived
  /// quantity. Fields whose guard depends on them get a physical range of their own.
  static constexpr double kMaxMagnitude = 1e9;

 private:
  std::array<Issue, kCapacity> issues_{};
  std::size_t count_ = 0;
  std::size_t dropped_ = 0;
};

}  // namespace dualmotor
