// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Allocation-free ASCII helpers for the device drivers: an integer and fixed-point float
/// formatter, a strict ASCII -> float parser, a byte escaper for error messages and a bounded
/// text builder for Status messages. Single precision only and no printf family: the same code
/// runs on the Cortex-M4F firmware (no double arithmetic, no heap, no exceptions).

#include <cstddef>
#include <cstdint>
#include <limits>

#include "dualmotor/hw/transport.hpp"

namespace dualmotor::hw::ascii {

/// Outcome of parse_float().
enum class ParseCode : std::uint8_t {
  kOk = 0,
  kEmpty = 1,       ///< no characters
  kGarbled = 2,     ///< not a number in the strict grammar (stray byte, two points, ...)
  kNonFinite = 3,   ///< `nan`, `inf`, `infinity` (any case, any sign)
  kOutOfRange = 4,  ///< finite text whose value overflows (or underflows) a float
  kTooLong = 5,     ///< more characters than kMaxNumberLength
};

/// Longest number token parse_float() accepts [characters].
inline constexpr std::size_t kMaxNumberLength = 32;

/// True for a blank or a tab. @rt_safe
constexpr bool is_blank(char c) noexcept { return c == ' ' || c == '\t'; }

/// True for '0'..'9'. @rt_safe
constexpr bool is_digit(char c) noexcept { return c >= '0' && c <= '9'; }

/// True when `v` is neither NaN nor infinite (float only, no `cmath`). @rt_safe
constexpr bool is_finite(float v) noexcept {
  return v == v && v <= std::numeric_limits<float>::max() &&
         v >= -std::numeric_limits<float>::max();
}

namespace detail {

/// 10^k as float for k in [0, 38] (entries above 10^10 are the nearest float).
constexpr float pow10f(int k) noexcept {
  constexpr float table[] = {1e0f,  1e1f,  1e2f,  1e3f,  1e4f,  1e5f,  1e6f,  1e7f,  1e8f,  1e9f,
                             1e10f, 1e11f, 1e12f, 1e13f, 1e14f, 1e15f, 1e16f, 1e17f, 1e18f, 1e19f,
                             1e20f, 1e21f, 1e22f, 1e23f, 1e24f, 1e25f, 1e26f, 1e27f, 1e28f, 1e29f,
                             1e30f, 1e31f, 1e32f, 1e33f, 1e34f, 1e35f, 1e36f, 1e37f, 1e38f};
  return (k >= 0 && k <= 38) ? table[k] : 0.0f;
}

/// Lower-case ASCII.
constexpr char lower(char c) noexcept { return (c >= 'A' && c <= 'Z') ? char(c - 'A' + 'a') : c; }

/// True when s[0..n) equals the lower-case word `w` ignoring case.
constexpr bool equals_word(const char* s, std::size_t n, const char* w) noexcept {
  std::size_t i = 0;
  for (; i < n && w[i] != '\0'; ++i) {
    if (lower(s[i]) != w[i]) return false;
  }
  return i == n && w[i] == '\0';
}

}  // namespace detail

/// Writes the decimal digits of `v` to `out` (no NUL). @return characters written, 0 when
/// `cap` is too small. @rt_safe
inline std::size_t format_uint(char* out, std::size_t cap, std::uint64_t v) noexcept {
  char tmp[20];
  std::size_t n = 0;
  do {
    tmp[n++] = char('0' + (v % 10u));
    v /= 10u;
  } while (v != 0u);
  if (n > cap) return 0;
  for (std::size_t i = 0; i < n; ++i) out[i] = tmp[n - 1 - i];
  return n;
}

/// Writes `v` in decimal with a '-' when negative. @return characters written, 0 when `cap`
/// is too small. @rt_safe
inline std::size_t format_int(char* out, std::size_t cap, std::int64_t v) noexcept {
  if (v >= 0) return format_uint(out, cap, static_cast<std::uint64_t>(v));
  if (cap < 2) return 0;
  // Negate in unsigned arithmetic so that INT64_MIN works.
  const std::uint64_t mag = std::uint64_t(0) - static_cast<std::uint64_t>(v);
  const std::size_t n = format_uint(out + 1, cap - 1, mag);
  if (n == 0) return 0;
  out[0] = '-';
  return n + 1;
}

/// Largest magnitude format_fixed() writes (larger values are refused).
inline constexpr float kMaxFormatMagnitude = 1e12f;

/// Writes `v` rounded to `decimals` digits after the point (0..9), in float arithmetic.
/// With `trim`, trailing zeros (and a bare point) are removed: 0.5 -> "0.5", 2.0 -> "2".
/// Negative values that round to zero are written without a sign. @return characters
/// written; 0 when `v` is not finite, |v| > kMaxFormatMagnitude, `decimals` > 9 or `cap` is
/// too small — the caller must refuse the command then, never send a partial number.
/// @rt_safe
inline std::size_t format_fixed(char* out, std::size_t cap, float v, int decimals,
                                bool trim = true) noexcept {
  if (!is_finite(v) || decimals < 0 || decimals > 9) return 0;
  const bool negative = v < 0.0f;
  const float mag = negative ? -v : v;
  if (mag > kMaxFormatMagnitude) return 0;
  // Split into integer and fraction first so that the scaled fraction stays small.
  const std::uint64_t ip = static_cast<std::uint64_t>(mag);
  const float frac = mag - static_cast<float>(ip);
  const std::uint64_t scale = static_cast<std::uint64_t>(detail::pow10f(decimals));
  std::uint64_t fp = static_cast<std::uint64_t>(frac * static_cast<float>(scale) + 0.5f);
  std::uint64_t ipart = ip;
  if (fp >= scale) {  // rounding carried into the integer part
    fp -= scale;
    ipart += 1u;
  }
  char digits[10];
  int nd = decimals;
  for (int i = decimals - 1; i >= 0; --i) {
    digits[i] = char('0' + (fp % 10u));
    fp /= 10u;
  }
  if (trim) {
    while (nd > 0 && digits[nd - 1] == '0') --nd;
  }
  const bool write_sign = negative && (ipart != 0u || nd > 0);
  std::size_t n = 0;
  if (write_sign) {
    if (cap < 1) return 0;
    out[n++] = '-';
  }
  const std::size_t ni = format_uint(out + n, cap - n, ipart);
  if (ni == 0) return 0;
  n += ni;
  if (nd > 0) {
    if (n + 1 + static_cast<std::size_t>(nd) > cap) return 0;
    out[n++] = '.';
    for (int i = 0; i < nd; ++i) out[n++] = digits[i];
  }
  return n;
}

/// Parses s[0..n) as a float in the strict grammar `[+-] digits [. digits] [(e|E) [+-]
/// digits]` (at least one digit before or after the point; no blanks, no hex, no trailing
/// bytes). `nan`/`inf` are reported as kNonFinite, values beyond the float range (or below
/// the smallest normal float, except zero) as kOutOfRange. `out` is written only on kOk.
/// Float arithmetic only: the result is within a few ulp of the correctly rounded value.
/// @rt_safe
inline ParseCode parse_float(const char* s, std::size_t n, float& out) noexcept {
  if (n == 0) return ParseCode::kEmpty;
  if (n > kMaxNumberLength) return ParseCode::kTooLong;
  std::size_t i = 0;
  bool negative = false;
  if (s[i] == '+' || s[i] == '-') {
    negative = s[i] == '-';
    ++i;
  }
  {
    const char* w = s + i;
    const std::size_t wn = n - i;
    if (detail::equals_word(w, wn, "nan") || detail::equals_word(w, wn, "inf") ||
        detail::equals_word(w, wn, "infinity")) {
      return ParseCode::kNonFinite;
    }
  }
  std::uint64_t mant = 0;  // the first 18 significant digits
  int sig = 0;             // significant digits kept in mant
  int exp10 = 0;           // decimal exponent correction for dropped / fractional digits
  int digits = 0;
  bool seen_nonzero = false;
  for (; i < n && is_digit(s[i]); ++i, ++digits) {
    const int d = s[i] - '0';
    if (d != 0) seen_nonzero = true;
    if (!seen_nonzero) continue;
    if (sig < 18) {
      mant = mant * 10u + static_cast<std::uint64_t>(d);
      ++sig;
    } else {
      ++exp10;
    }
  }
  if (i < n && s[i] == '.') {
    ++i;
    for (; i < n && is_digit(s[i]); ++i, ++digits) {
      const int d = s[i] - '0';
      if (d != 0) seen_nonzero = true;
      if (!seen_nonzero) {
        --exp10;
        continue;
      }
      if (sig < 18) {
        mant = mant * 10u + static_cast<std::uint64_t>(d);
        ++sig;
        --exp10;
      }
    }
  }
  if (digits == 0) return ParseCode::kGarbled;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    bool eneg = false;
    if (i < n && (s[i] == '+' || s[i] == '-')) {
      eneg = s[i] == '-';
      ++i;
    }
    int e = 0;
    int edigits = 0;
    for (; i < n && is_digit(s[i]); ++i, ++edigits) {
      if (e < 10000) e = e * 10 + (s[i] - '0');
    }
    if (edigits == 0) return ParseCode::kGarbled;
    exp10 += eneg ? -e : e;
  }
  if (i != n) return ParseCode::kGarbled;
  if (mant == 0u) {
    out = negative ? -0.0f : 0.0f;
    return ParseCode::kOk;
  }
  // Decimal exponent of the leading digit: value = 0.d1d2... * 10^(lead).
  const int lead = exp10 + sig;
  if (lead > 39) return ParseCode::kOutOfRange;
  if (lead < -37) return ParseCode::kOutOfRange;
  float v = static_cast<float>(mant);
  int e = exp10;
  while (e > 0) {
    const int k = e > 38 ? 38 : e;
    v *= detail::pow10f(k);
    e -= k;
  }
  while (e < 0) {
    const int k = -e > 38 ? 38 : -e;
    v /= detail::pow10f(k);
    e += k;
  }
  if (!is_finite(v)) return ParseCode::kOutOfRange;
  if (v < std::numeric_limits<float>::min()) return ParseCode::kOutOfRange;
  out = negative ? -v : v;
  return ParseCode::kOk;
}

/// Parses s[0..n) as a decimal unsigned integer (digits only, at most 9). @return false on
/// anything else. @rt_safe
inline bool parse_uint(const char* s, std::size_t n, std::uint32_t& out) noexcept {
  if (n == 0 || n > 9) return false;
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_digit(s[i])) return false;
    v = v * 10u + static_cast<std::uint32_t>(s[i] - '0');
  }
  out = v;
  return true;
}

/// Name of a ParseCode ("ok", "garbled", ...).
constexpr const char* to_string(ParseCode c) noexcept {
  switch (c) {
    case ParseCode::kOk:
      return "ok";
    case ParseCode::kEmpty:
      return "empty";
    case ParseCode::kGarbled:
      return "garbled";
    case ParseCode::kNonFinite:
      return "non-finite";
    case ParseCode::kOutOfRange:
      return "out of range";
    case ParseCode::kTooLong:
      return "too long";
  }
  return "?";
}

/// A bounded text builder over a caller's buffer (always NUL-terminated; silently truncates).
class TextBuilder {
 public:
  /// Builds into buf[0..cap) (cap >= 1).
  TextBuilder(char* buf, std::size_t cap) noexcept : buf_(buf), cap_(cap) {
    if (cap_ > 0) buf_[0] = '\0';
  }
  /// Appends a NUL-terminated string.
  TextBuilder& str(const char* s) noexcept {
    if (s == nullptr) return *this;
    while (*s != '\0') put(*s++);
    return *this;
  }
  /// Appends one character.
  TextBuilder& put(char c) noexcept {
    if (len_ + 1 < cap_) {
      buf_[len_++] = c;
      buf_[len_] = '\0';
    } else {
      truncated_ = true;
    }
    return *this;
  }
  /// Appends an integer in decimal.
  TextBuilder& num(std::int64_t v) noexcept {
    char tmp[24];
    const std::size_t n = format_int(tmp, sizeof tmp, v);
    for (std::size_t i = 0; i < n; ++i) put(tmp[i]);
    return *this;
  }
  /// Appends a float with `decimals` digits (trailing zeros trimmed); "nan"/"inf" spelled out.
  TextBuilder& num(float v, int decimals) noexcept {
    if (v != v) return str("nan");
    if (!is_finite(v)) return str(v > 0.0f ? "inf" : "-inf");
    char tmp[32];
    const std::size_t n = format_fixed(tmp, sizeof tmp, v, decimals);
    if (n == 0) return str(v > 0.0f ? ">1e12" : "<-1e12");
    for (std::size_t i = 0; i < n; ++i) put(tmp[i]);
    return *this;
  }
  /// Appends bytes quoted and escaped (`"`, `\\`, \\r \\n \\t \\0, other non-printables as
  /// \\xHH), at most `max_bytes` input bytes, then `...` when there were more.
  TextBuilder& quoted(const std::uint8_t* p, std::size_t n, std::size_t max_bytes = 32) noexcept {
    static constexpr char kHex[] = "0123456789abcdef";
    put('"');
    const std::size_t m = n < max_bytes ? n : max_bytes;
    for (std::size_t i = 0; i < m; ++i) {
      const std::uint8_t c = p[i];
      switch (c) {
        case '\r':
          str("\\r");
          break;
        case '\n':
          str("\\n");
          break;
        case '\t':
          str("\\t");
          break;
        case '\0':
          str("\\0");
          break;
        case '"':
          str("\\\"");
          break;
        case '\\':
          str("\\\\");
          break;
        default:
          if (c >= 0x20 && c < 0x7f) {
            put(static_cast<char>(c));
          } else {
            put('\\').put('x').put(kHex[c >> 4]).put(kHex[c & 0xf]);
          }
      }
    }
    put('"');
    if (n > m) str("...");
    return *this;
  }
  /// Same for chars.
  TextBuilder& quoted(const char* p, std::size_t n, std::size_t max_bytes = 32) noexcept {
    return quoted(reinterpret_cast<const std::uint8_t*>(p), n, max_bytes);
  }
  /// Characters written so far (without the NUL).
  std::size_t size() const noexcept { return len_; }
  /// True when something did not fit.
  bool truncated() const noexcept { return truncated_; }

 private:
  char* buf_;
  std::size_t cap_;
  std::size_t len_ = 0;
  bool truncated_ = false;
};

/// A Status with code `c` whose message is built by `build(TextBuilder&)` (no heap).
template <typename F>
Status make_status(Code c, F&& build) noexcept {
  Status s;
  s.code = c;
  TextBuilder b(s.message, Status::kMessageSize);
  build(b);
  return s;
}

}  // namespace dualmotor::hw::ascii
