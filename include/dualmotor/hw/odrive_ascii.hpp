// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// ODrive ASCII protocol (firmware 0.5.x, with a 0.4.x option) over a ByteStream: byte-exact
/// command formatting with the optional `*checksum`, strict reply parsing with a typed error
/// for every way a reply can go wrong, a split-phase driver (period k sends, period k+1 reads),
/// a link-budget calculator and the watchdog-versus-brake ordering check.
///
/// Wire units are turns, turns/s and N m (0.4.x: counts, counts/s and A); the API is SI
/// (rad, rad/s, N m) and converts. A bad value is never returned as 0: every parse either
/// yields a finite, in-range value or an Error naming the offending bytes.
/// See docs/hardware.md for the device configuration.

#include <array>
#include <cstddef>
#include <cstdint>

#include "dualmotor/core/time.hpp"
#include "dualmotor/hw/ascii.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::hw::odrive {

/// Longest command line this driver formats, including checksum and '\n' [bytes].
inline constexpr std::size_t kMaxCommandLine = 64;
/// The firmware's receive line buffer; longer lines are discarded by the device [bytes].
inline constexpr std::size_t kDeviceMaxLine = 256;
/// The firmware cuts replies to this many bytes, line end included [bytes].
inline constexpr std::size_t kMaxReply = 64;
/// The firmware cuts an `r` reply value to this many characters (char response[10]).
inline constexpr std::size_t kPropertyReplyChars = 9;
/// Axis error bit WATCHDOG_TIMER_EXPIRED.
inline constexpr std::uint32_t kAxisErrorWatchdogExpired = 0x800u;
/// AXIS_STATE_IDLE.
inline constexpr std::uint32_t kAxisStateIdle = 1u;
/// AXIS_STATE_CLOSED_LOOP_CONTROL.
inline constexpr std::uint32_t kAxisStateClosedLoop = 8u;
/// 2 pi in float.
inline constexpr float kTwoPi = 6.28318530717958647692f;

/// Firmware generation (units of `c`, `p`, `v` and `f`).
enum class Generation : std::uint8_t {
  kFw05 = 0,  ///< 0.5.x: torque in N m, turns, turns/s
  kFw04 = 1,  ///< 0.4.x: current in A (torque / torque_constant), counts, counts/s
};

/// Everything that can go wrong with a command or a reply.
enum class Error : std::uint8_t {
  kNone = 0,
  kNoReply = 1,          ///< nothing arrived by the deadline (missing or late reply)
  kNoLineEnd = 2,        ///< bytes arrived but no line end by the deadline (truncated)
  kMissingField = 3,     ///< the line ended before all fields (empty line, one number of two)
  kGarbled = 4,          ///< bytes that are not a reply (stray byte, NUL, extra field, ...)
  kOverlong = 5,         ///< a line longer than the device can send (kMaxReply)
  kUnknownCommand = 6,   ///< device replied `unknown command`
  kInvalidProperty = 7,  ///< device replied `invalid property`
  kInvalidFormat = 8,    ///< device replied `invalid command format`
  kInvalidMotor = 9,     ///< device replied `invalid motor ...`
  kNotImplemented = 10,  ///< device replied `not implemented`
  kNonFinite = 11,       ///< a `nan`/`inf` number in a reply
  kOutOfRange = 12,      ///< a number beyond float range or the configured limits
  kBadChecksum = 13,     ///< a reply whose `*checksum` is missing or wrong
  kRefused = 14,         ///< a command refused before formatting (non-finite, out of range)
  kTransport = 15,       ///< the ByteStream failed (its message is kept)
  kNotOpen = 16,         ///< the driver or its stream is not open
  kLateReply = 17,       ///< bytes arrived in a period that asked for nothing (a late reply)
};

/// Name of an Error ("no_reply", "garbled", ...).
constexpr const char* to_string(Error e) noexcept {
  switch (e) {
    case Error::kNone:
      return "none";
    case Error::kNoReply:
      return "no_reply";
    case Error::kNoLineEnd:
      return "no_line_end";
    case Error::kMissingField:
      return "missing_field";
    case Error::kGarbled:
      return "garbled";
    case Error::kOverlong:
      return "overlong";
    case Error::kUnknownCommand:
      return "unknown_command";
    case Error::kInvalidProperty:
      return "invalid_property";
    case Error::kInvalidFormat:
      return "invalid_format";
    case Error::kInvalidMotor:
      return "invalid_motor";
    case Error::kNotImplemented:
      return "not_implemented";
    case Error::kNonFinite:
      return "non_finite";
    case Error::kOutOfRange:
      return "out_of_range";
    case Error::kBadChecksum:
      return "bad_checksum";
    case Error::kRefused:
      return "refused";
    case Error::kTransport:
      return "transport";
    case Error::kNotOpen:
      return "not_open";
    case Error::kLateReply:
      return "late_reply";
  }
  return "?";
}

/// The transport Code an Error maps to.
constexpr Code to_code(Error e) noexcept {
  switch (e) {
    case Error::kNone:
      return Code::kOk;
    case Error::kNoReply:
    case Error::kNoLineEnd:
      return Code::kTimeout;
    case Error::kOverlong:
      return Code::kOverflow;
    case Error::kRefused:
      return Code::kInvalidArgument;
    case Error::kNotOpen:
      return Code::kNotOpen;
    default:
      return Code::kError;
  }
}

/// A typed error plus a Status whose message quotes the offending bytes.
struct Result {
  Error error = Error::kNone;  ///< what went wrong (kNone: success)
  Status status;               ///< code = to_code(error) and a readable message

  /// True when error is kNone.
  bool ok() const noexcept { return error == Error::kNone; }
  /// A success.
  static Result success() noexcept { return Result{}; }
};

/// A Result of kind `e`: "odrive: <what> <quoted bytes>".
inline Result make_error(Error e, const char* what, const std::uint8_t* bytes = nullptr,
                         std::size_t n = 0) noexcept {
  Result r;
  r.error = e;
  r.status = ascii::make_status(to_code(e), [&](ascii::TextBuilder& b) {
    b.str("odrive: ").str(to_string(e)).str(": ").str(what);
    if (bytes != nullptr) b.put(' ').quoted(bytes, n, 40);
  });
  return r;
}

/// Protocol parameters shared by formatting and parsing.
struct ProtocolConfig {
  Generation generation = Generation::kFw05;  ///< firmware generation
  bool checksum = false;                      ///< append `*<xor>` to commands, expect it in replies
  float torque_constant = 0.04f;              ///< motor torque constant (0.4.x `c`) [N m/A]
  float counts_per_turn = 8192.0f;            ///< encoder counts per turn (0.4.x) [1]
  int decimals = 4;                           ///< digits after the point in commands (0..6)
  float max_abs_torque = 10.0f;               ///< larger torque commands are refused [N m]
  float max_abs_position = 6000.0f;           ///< feedback beyond is kOutOfRange [rad] (955 turns)
  float max_abs_velocity = 600.0f;  ///< feedback beyond is kOutOfRange [rad/s] (95 turns/s)

  /// Checks every field; the message names the field and its valid range.
  Status validate() const noexcept {
    auto bad = [](const char* field, const char* range) {
      return ascii::make_status(Code::kInvalidArgument, [&](ascii::TextBuilder& b) {
        b.str("odrive: ").str(field).str(" must be ").str(range);
      });
    };
    if (!(torque_constant > 0.0f) || !ascii::is_finite(torque_constant))
      return bad("torque_constant", "finite and > 0 N m/A");
    if (!(counts_per_turn >= 1.0f) || !ascii::is_finite(counts_per_turn))
      return bad("counts_per_turn", "finite and >= 1");
    if (decimals < 0 || decimals > 6) return bad("decimals", "in [0, 6]");
    if (!(max_abs_torque > 0.0f) || !(max_abs_torque < 1e6f))
      return bad("max_abs_torque", "in (0, 1e6) N m");
    if (!(max_abs_position > 0.0f) || !(max_abs_position < 1e9f))
      return bad("max_abs_position", "in (0, 1e9) rad");
    if (!(max_abs_velocity > 0.0f) || !(max_abs_velocity < 1e9f))
      return bad("max_abs_velocity", "in (0, 1e9) rad/s");
    return Status::success();
  }
  /// Wire units per radian (turns or counts).
  float position_scale() const noexcept {
    return generation == Generation::kFw05 ? 1.0f / kTwoPi : counts_per_turn / kTwoPi;
  }
};

/// One formatted command line (not NUL-terminated; `size` bytes, ends with '\n').
struct Line {
  char data[kMaxCommandLine] = {};  ///< the bytes
  std::size_t size = 0;             ///< number of bytes used

  /// The bytes as uint8_t.
  const std::uint8_t* bytes() const noexcept { return reinterpret_cast<const std::uint8_t*>(data); }
};

/// XOR of all bytes of p[0..n) — the value after `*`. @rt_safe
constexpr std::uint8_t checksum(const char* p, std::size_t n) noexcept {
  std::uint8_t x = 0;
  for (std::size_t i = 0; i < n; ++i)
    x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(p[i]));
  return x;
}

namespace detail {

/// Appends to a Line; remembers overflow.
class LineWriter {
 public:
  explicit LineWriter(Line& l) noexcept : l_(l) { l_.size = 0; }
  LineWriter& put(char c) noexcept {
    if (l_.size < kMaxCommandLine) {
      l_.data[l_.size++] = c;
    } else {
      overflow_ = true;
    }
    return *this;
  }
  LineWriter& str(const char* s) noexcept {
    while (*s != '\0') put(*s++);
    return *this;
  }
  LineWriter& uint(std::uint32_t v) noexcept {
    char tmp[12];
    const std::size_t n = ascii::format_uint(tmp, sizeof tmp, v);
    for (std::size_t i = 0; i < n; ++i) put(tmp[i]);
    return *this;
  }
  bool number(float v, int decimals) noexcept {
    char tmp[24];
    const std::size_t n = ascii::format_fixed(tmp, sizeof tmp, v, decimals);
    if (n == 0) return false;
    for (std::size_t i = 0; i < n; ++i) put(tmp[i]);
    return true;
  }
  /// Appends `*<xor>` (when asked) and '\n'.
  bool finish(bool with_checksum) noexcept {
    if (with_checksum) {
      const std::uint8_t x = checksum(l_.data, l_.size);
      put('*').uint(x);
    }
    put('\n');
    return !overflow_;
  }

 private:
  Line& l_;
  bool overflow_ = false;
};

inline Result refuse(const char* what, float v) noexcept {
  Result r;
  r.error = Error::kRefused;
  r.status = ascii::make_status(Code::kInvalidArgument, [&](ascii::TextBuilder& b) {
    b.str("odrive: refused: ").str(what).str(" = ").num(v, 6);
  });
  return r;
}

inline Result overflow() noexcept {
  return make_error(Error::kRefused, "command longer than kMaxCommandLine");
}

/// Property names: printable, no blank and none of the protocol's separators.
inline bool valid_property(const char* p) noexcept {
  if (p == nullptr || *p == '\0') return false;
  for (; *p != '\0'; ++p) {
    const char c = *p;
    if (c <= ' ' || c > '~' || c == ';' || c == '*' || c == '!') return false;
  }
  return true;
}

/// "<cmd> <axis> <value>" in wire units.
inline Result axis_value(const ProtocolConfig& cfg, char cmd, std::uint8_t axis, float wire,
                         const char* what, float si, Line& out) noexcept {
  if (!ascii::is_finite(wire)) return refuse(what, si);
  LineWriter w(out);
  w.put(cmd).put(' ').uint(axis).put(' ');
  if (!w.number(wire, cfg.decimals)) return refuse(what, si);
  if (!w.finish(cfg.checksum)) return overflow();
  return Result::success();
}

/// "<cmd> <axis>".
inline Result axis_only(const ProtocolConfig& cfg, char cmd, std::uint8_t axis,
                        Line& out) noexcept {
  LineWriter w(out);
  w.put(cmd).put(' ').uint(axis);
  if (!w.finish(cfg.checksum)) return overflow();
  return Result::success();
}

}  // namespace detail

/// `c <axis> <torque>` (0.5.x: N m; 0.4.x: A = torque / torque_constant). Refuses a
/// non-finite or |torque| > max_abs_torque before any text is formed. @rt_safe
inline Result format_torque(const ProtocolConfig& cfg, std::uint8_t axis, float torque,
                            Line& out) noexcept {
  out.size = 0;
  if (!ascii::is_finite(torque) || torque > cfg.max_abs_torque || torque < -cfg.max_abs_torque)
    return detail::refuse("torque [N m]", torque);
  const float wire = cfg.generation == Generation::kFw05 ? torque : torque / cfg.torque_constant;
  return detail::axis_value(cfg, 'c', axis, wire, "torque [N m]", torque, out);
}

/// `v <axis> <velocity>` (0.5.x: turns/s; 0.4.x: counts/s) from `velocity` [rad/s]. @rt_safe
inline Result format_velocity(const ProtocolConfig& cfg, std::uint8_t axis, float velocity,
                              Line& out) noexcept {
  out.size = 0;
  if (!ascii::is_finite(velocity) || velocity > cfg.max_abs_velocity ||
      velocity < -cfg.max_abs_velocity)
    return detail::refuse("velocity [rad/s]", velocity);
  return detail::axis_value(cfg, 'v', axis, velocity * cfg.position_scale(), "velocity [rad/s]",
                            velocity, out);
}

/// `f <axis>`: request `pos vel`. Does NOT feed the watchdog. @rt_safe
inline Result format_feedback_request(const ProtocolConfig& cfg, std::uint8_t axis,
                                      Line& out) noexcept {
  return detail::axis_only(cfg, 'f', axis, out);
}

/// `u <axis>`: feed the watchdog (no reply). @rt_safe
inline Result format_watchdog_feed(const ProtocolConfig& cfg, std::uint8_t axis,
                                   Line& out) noexcept {
  return detail::axis_only(cfg, 'u', axis, out);
}

/// `sc`: clear errors (firmware >= 0.5.2). @rt_safe
inline Result format_clear_errors(const ProtocolConfig& cfg, Line& out) noexcept {
  detail::LineWriter w(out);
  w.str("sc");
  if (!w.finish(cfg.checksum)) return detail::overflow();
  return Result::success();
}

/// `r <property>`. @rt_safe
inline Result format_read(const ProtocolConfig& cfg, const char* property, Line& out) noexcept {
  out.size = 0;
  if (!detail::valid_property(property))
    return make_error(Error::kRefused, "property name must be printable without blanks");
  detail::LineWriter w(out);
  w.str("r ").str(property);
  if (!w.finish(cfg.checksum)) return detail::overflow();
  return Result::success();
}

/// `w <property> <value>` with `decimals` digits (trailing zeros trimmed). @rt_safe
inline Result format_write(const ProtocolConfig& cfg, const char* property, float value,
                           Line& out) noexcept {
  out.size = 0;
  if (!detail::valid_property(property))
    return make_error(Error::kRefused, "property name must be printable without blanks");
  if (!ascii::is_finite(value)) return detail::refuse("property value", value);
  detail::LineWriter w(out);
  w.str("w ").str(property).put(' ');
  if (!w.number(value, 6)) return detail::refuse("property value", value);
  if (!w.finish(cfg.checksum)) return detail::overflow();
  return Result::success();
}

/// `w axis<N>.<suffix> <value>` (helper for the per-axis keys below).
inline Result format_axis_write(const ProtocolConfig& cfg, std::uint8_t axis, const char* suffix,
                                float value, Line& out) noexcept {
  char name[48];
  ascii::TextBuilder b(name, sizeof name);
  b.str("axis").num(static_cast<std::int64_t>(axis)).put('.').str(suffix);
  if (b.truncated()) return detail::overflow();
  return format_write(cfg, name, value, out);
}

/// `w axis<N>.config.enable_watchdog 0|1`.
inline Result format_watchdog_enable(const ProtocolConfig& cfg, std::uint8_t axis, bool enable,
                                     Line& out) noexcept {
  return format_axis_write(cfg, axis, "config.enable_watchdog", enable ? 1.0f : 0.0f, out);
}

/// `w axis<N>.config.watchdog_timeout <timeout>` [s]; refuses timeout <= 0.
inline Result format_watchdog_timeout(const ProtocolConfig& cfg, std::uint8_t axis, float timeout,
                                      Line& out) noexcept {
  if (!(timeout > 0.0f) || !ascii::is_finite(timeout))
    return detail::refuse("watchdog_timeout [s]", timeout);
  return format_axis_write(cfg, axis, "config.watchdog_timeout", timeout, out);
}

/// `w axis<N>.requested_state <state>` (8 = closed loop, 1 = idle).
inline Result format_requested_state(const ProtocolConfig& cfg, std::uint8_t axis,
                                     std::uint32_t state, Line& out) noexcept {
  return format_axis_write(cfg, axis, "requested_state", static_cast<float>(state), out);
}

/// One axis' feedback in SI units.
struct Feedback {
  float position = 0.0f;  ///< encoder position estimate [rad]
  float velocity = 0.0f;  ///< encoder velocity estimate [rad/s]
};

namespace detail {

inline bool starts_with(const std::uint8_t* p, std::size_t n, const char* w) noexcept {
  std::size_t i = 0;
  for (; w[i] != '\0'; ++i) {
    if (i >= n || p[i] != static_cast<std::uint8_t>(w[i])) return false;
  }
  return true;
}

inline Error from_parse(ascii::ParseCode c) noexcept {
  switch (c) {
    case ascii::ParseCode::kOk:
      return Error::kNone;
    case ascii::ParseCode::kEmpty:
      return Error::kMissingField;
    case ascii::ParseCode::kNonFinite:
      return Error::kNonFinite;
    case ascii::ParseCode::kOutOfRange:
      return Error::kOutOfRange;
    case ascii::ParseCode::kGarbled:
    case ascii::ParseCode::kTooLong:
      return Error::kGarbled;
  }
  return Error::kGarbled;
}

/// Splits one raw reply (must be exactly one line ending in '\n', optional '\r' before it)
/// into its content; checks bytes, length, checksum and device error strings.
inline Result reply_content(const ProtocolConfig& cfg, const std::uint8_t* p, std::size_t n,
                            std::size_t& content) noexcept {
  if (n == 0) return make_error(Error::kNoReply, "no reply by the deadline");
  std::size_t nl = n;
  for (std::size_t i = 0; i < n; ++i) {
    if (p[i] == '\n') {
      nl = i;
      break;
    }
  }
  if (nl == n) {
    if (n > kMaxReply) return make_error(Error::kOverlong, "reply without line end", p, n);
    return make_error(Error::kNoLineEnd, "reply without line end (truncated or late)", p, n);
  }
  if (nl + 1 > kMaxReply) return make_error(Error::kOverlong, "reply line too long", p, n);
  if (nl + 1 != n) return make_error(Error::kGarbled, "bytes after the reply line", p, n);
  std::size_t len = nl;
  if (len > 0 && p[len - 1] == '\r') --len;
  for (std::size_t i = 0; i < len; ++i) {
    if (p[i] < 0x20 || p[i] > 0x7e) return make_error(Error::kGarbled, "non-printable byte", p, n);
  }
  if (cfg.checksum) {
    std::size_t star = len;
    for (std::size_t i = 0; i < len; ++i) {
      if (p[i] == '*') {
        star = i;
        break;
      }
    }
    std::uint32_t sum = 0;
    const char* cp = reinterpret_cast<const char*>(p);
    if (star == len || !ascii::parse_uint(cp + star + 1, len - star - 1, sum) ||
        sum != checksum(cp, star)) {
      return make_error(Error::kBadChecksum, "reply checksum missing or wrong", p, n);
    }
    len = star;
  }
  if (starts_with(p, len, "unknown command"))
    return make_error(Error::kUnknownCommand, "device error", p, n);
  if (starts_with(p, len, "invalid property"))
    return make_error(Error::kInvalidProperty, "device error", p, n);
  if (starts_with(p, len, "invalid command format"))
    return make_error(Error::kInvalidFormat, "device error", p, n);
  if (starts_with(p, len, "invalid motor"))
    return make_error(Error::kInvalidMotor, "device error", p, n);
  if (starts_with(p, len, "not implemented"))
    return make_error(Error::kNotImplemented, "device error", p, n);
  if (len == 0) return make_error(Error::kMissingField, "empty reply line", p, n);
  content = len;
  return Result::success();
}

}  // namespace detail

/// Parses the reply to `f <axis>`: exactly one line `<pos> <vel>\r\n` (plus `*<xor>` before
/// the line end when checksums are on) in wire units, converted to SI. Every failure is a
/// typed Error whose message quotes the bytes; `out` is written only on success. @rt_safe
inline Result parse_feedback(const ProtocolConfig& cfg, const std::uint8_t* p, std::size_t n,
                             Feedback& out) noexcept {
  std::size_t len = 0;
  Result r = detail::reply_content(cfg, p, n, len);
  if (!r.ok()) return r;
  std::size_t sp = len;
  for (std::size_t i = 0; i < len; ++i) {
    if (p[i] == ' ') {
      sp = i;
      break;
    }
  }
  if (sp == len) return make_error(Error::kMissingField, "feedback needs two numbers", p, n);
  const char* cp = reinterpret_cast<const char*>(p);
  float pos = 0.0f;
  float vel = 0.0f;
  const ascii::ParseCode c1 = ascii::parse_float(cp, sp, pos);
  if (c1 != ascii::ParseCode::kOk) {
    return make_error(detail::from_parse(c1), "bad position", p, n);
  }
  if (sp + 1 == len) return make_error(Error::kMissingField, "feedback needs two numbers", p, n);
  const ascii::ParseCode c2 = ascii::parse_float(cp + sp + 1, len - sp - 1, vel);
  if (c2 != ascii::ParseCode::kOk) {
    return make_error(detail::from_parse(c2), "bad velocity", p, n);
  }
  const float k = 1.0f / cfg.position_scale();
  const float pos_si = pos * k;
  const float vel_si = vel * k;
  if (!(pos_si <= cfg.max_abs_position && pos_si >= -cfg.max_abs_position))
    return make_error(Error::kOutOfRange, "position beyond max_abs_position", p, n);
  if (!(vel_si <= cfg.max_abs_velocity && vel_si >= -cfg.max_abs_velocity))
    return make_error(Error::kOutOfRange, "velocity beyond max_abs_velocity", p, n);
  out.position = pos_si;
  out.velocity = vel_si;
  return Result::success();
}

/// Parses the reply to `r <property>` as one number (wire units, no conversion). The firmware
/// cuts the value to kPropertyReplyChars characters: `maybe_cut` is set when the text has that
/// length, so the caller knows that digits may be missing. @rt_safe
inline Result parse_property(const ProtocolConfig& cfg, const std::uint8_t* p, std::size_t n,
                             float& out, bool& maybe_cut) noexcept {
  std::size_t len = 0;
  Result r = detail::reply_content(cfg, p, n, len);
  if (!r.ok()) return r;
  float v = 0.0f;
  const ascii::ParseCode c = ascii::parse_float(reinterpret_cast<const char*>(p), len, v);
  if (c != ascii::ParseCode::kOk) return make_error(detail::from_parse(c), "bad property", p, n);
  maybe_cut = len >= kPropertyReplyChars;
  out = v;
  return Result::success();
}

/// Integer ceil(a / b) for b > 0.
constexpr std::int64_t ceil_div(std::int64_t a, std::int64_t b) noexcept { return (a + b - 1) / b; }

/// Bytes that fit into `period` [us] at `baud` with 8N1 (10 bits per byte), rounded down.
constexpr std::uint32_t bytes_per_period(std::uint32_t baud, Tick period) noexcept {
  return static_cast<std::uint32_t>(static_cast<std::int64_t>(baud) * period /
                                    (10 * kTicksPerSecond));
}

/// Time to send `bytes` at `baud` with 8N1 [us], rounded up.
constexpr Tick byte_time(std::uint32_t bytes, std::uint32_t baud) noexcept {
  return baud == 0 ? 0 : ceil_div(static_cast<std::int64_t>(bytes) * 10 * kTicksPerSecond, baud);
}

/// Characters of the widest number `%f`-style with `decimals` digits below |v| <= max.
inline std::uint32_t number_width(float max, int decimals) noexcept {
  std::uint32_t digits = 1;
  for (float m = max; m >= 10.0f && digits < 20; m /= 10.0f) ++digits;
  return 1u + digits + (decimals > 0 ? 1u + static_cast<std::uint32_t>(decimals) : 0u);
}

/// Inputs of the link budget.
struct LinkBudgetInput {
  std::uint32_t baud = 115200;   ///< UART rate [bit/s], 8N1
  Tick period = 4000;            ///< control period [us]
  std::uint32_t axis_count = 1;  ///< axes served per period (1 or 2)
  bool explicit_feed = true;     ///< a `u <axis>` line per axis besides `c`
  Tick device_latency = 200;  ///< firmware time from `f` received to reply start [us] (unverified)
  ProtocolConfig protocol;    ///< number widths, limits, checksum
};

/// The link budget of one period.
struct LinkBudget {
  std::uint32_t capacity = 0;  ///< bytes per period each way
  std::uint32_t tx_bytes = 0;  ///< worst-case command bytes per period
  std::uint32_t rx_bytes = 0;  ///< worst-case reply bytes per period
  Tick tx_time = 0;            ///< time to send tx_bytes [us]
  Tick rx_time = 0;            ///< time to receive rx_bytes [us]
  Tick round_trip = 0;         ///< bytes up to the last `f` + device_latency + rx_time [us]
  bool fits = false;           ///< both directions and the round trip fit the period
};

/// Worst-case command bytes for one axis per period (`c`, `f` and optionally `u`).
inline std::uint32_t worst_command_bytes(const ProtocolConfig& cfg, bool explicit_feed) noexcept {
  const std::uint32_t cs = cfg.checksum ? 4u : 0u;  // "*255"
  float max_wire = cfg.max_abs_torque;
  if (cfg.generation == Generation::kFw04) max_wire /= cfg.torque_constant;
  const std::uint32_t c = 4u + number_width(max_wire, cfg.decimals) + cs + 1u;  // "c 0 " .. "\n"
  const std::uint32_t f = 3u + cs + 1u;                                         // "f 0" "\n"
  return c + f + (explicit_feed ? f : 0u);
}

/// Worst-case `f` reply bytes for one axis (`%f %f` with 6 decimals, "\r\n", checksum).
inline std::uint32_t worst_reply_bytes(const ProtocolConfig& cfg) noexcept {
  const float k = cfg.position_scale();
  const std::uint32_t cs = cfg.checksum ? 4u : 0u;
  return number_width(cfg.max_abs_position * k, 6) + 1u +
         number_width(cfg.max_abs_velocity * k, 6) + cs + 2u;
}

/// Computes the budget into `out`; refuses (kInvalidArgument, naming the numbers) when the
/// commands, the replies or the round trip do not fit the period. @rt_safe
inline Status check_link_budget(const LinkBudgetInput& in, LinkBudget& out) noexcept {
  out = LinkBudget{};
  if (in.baud == 0 || in.period <= 0 || in.axis_count == 0 || in.axis_count > 2) {
    return Status::failure(Code::kInvalidArgument,
                           "odrive: link budget needs baud > 0, period > 0, 1 or 2 axes");
  }
  out.capacity = bytes_per_period(in.baud, in.period);
  out.tx_bytes = in.axis_count * worst_command_bytes(in.protocol, in.explicit_feed);
  out.rx_bytes = in.axis_count * worst_reply_bytes(in.protocol);
  out.tx_time = byte_time(out.tx_bytes, in.baud);
  out.rx_time = byte_time(out.rx_bytes, in.baud);
  // The replies start once the last `f` is in; a trailing `u` overlaps with them. Counting
  // all replies after the last `f` is conservative for two axes (the first reply overlaps).
  const std::uint32_t feed = in.explicit_feed ? 4u + (in.protocol.checksum ? 4u : 0u) : 0u;
  out.round_trip = byte_time(out.tx_bytes - feed, in.baud) + in.device_latency + out.rx_time;
  out.fits =
      out.tx_bytes <= out.capacity && out.rx_bytes <= out.capacity && out.round_trip <= in.period;
  if (out.fits) return Status::success();
  return ascii::make_status(Code::kInvalidArgument, [&](ascii::TextBuilder& b) {
    b.str("odrive: link budget exceeded at ")
        .num(static_cast<std::int64_t>(in.baud))
        .str(" baud, period ")
        .num(static_cast<std::int64_t>(in.period))
        .str(" us: capacity ")
        .num(static_cast<std::int64_t>(out.capacity))
        .str(" B, tx ")
        .num(static_cast<std::int64_t>(out.tx_bytes))
        .str(" B, rx ")
        .num(static_cast<std::int64_t>(out.rx_bytes))
        .str(" B, round trip ")
        .num(static_cast<std::int64_t>(out.round_trip))
        .str(" us");
  });
}

/// Inputs of the watchdog-versus-brake ordering rule. All explicit, no defaults hidden.
struct WatchdogTiming {
  float watchdog_timeout = 0.1f;        ///< ODrive axisN.config.watchdog_timeout [s]
  Tick control_period = 4000;           ///< lift controller period [us]
  std::uint32_t periods_to_detect = 2;  ///< consecutive failed periods before comm loss
  Tick brake_command_latency = 20000;   ///< decision -> brake actuator receives it [us]
  Tick brake_engage_time = 0;           ///< commanded -> brake holds (0: command only) [us]
  Tick margin = 10000;                  ///< safety margin [us]
};

/// The rule: the lift controller must command the brake before the ODrive watchdog disarms
/// EM2 (a disarmed axis freewheels and the load back-drives it):
///
///     (periods_to_detect + 1) * control_period + brake_command_latency + brake_engage_time
///         + margin  <  watchdog_timeout
///
/// The `+ 1` is the worst case where the last good reply came just before the link broke.
/// The same inequality guarantees that the watchdog does not trip in normal operation, where
/// it is fed every period. @return kInvalidArgument naming both sides when violated.
inline Status check_watchdog_ordering(const WatchdogTiming& t) noexcept {
  if (!(t.watchdog_timeout > 0.0f) || !ascii::is_finite(t.watchdog_timeout) ||
      t.control_period <= 0 || t.brake_command_latency < 0 || t.brake_engage_time < 0 ||
      t.margin < 0) {
    return Status::failure(Code::kInvalidArgument,
                           "watchdog: timeout > 0, period > 0 and non-negative latencies needed");
  }
  const Tick timeout = to_ticks(t.watchdog_timeout);
  const Tick need = static_cast<Tick>(t.periods_to_detect + 1u) * t.control_period +
                    t.brake_command_latency + t.brake_engage_time + t.margin;
  if (need < timeout) return Status::success();
  return ascii::make_status(Code::kInvalidArgument, [&](ascii::TextBuilder& b) {
    b.str("watchdog: brake commanded after ")
        .num(static_cast<std::int64_t>(need))
        .str(" us (detect ")
        .num(static_cast<std::int64_t>(t.periods_to_detect + 1u))
        .str(" x ")
        .num(static_cast<std::int64_t>(t.control_period))
        .str(" us + latency + engage + margin) >= watchdog_timeout ")
        .num(static_cast<std::int64_t>(timeout))
        .str(" us");
  });
}

/// Per-axis state kept by the driver.
struct AxisState {
  Feedback feedback;                     ///< last good feedback (SI)
  Tick stamp = kNoStamp;                 ///< when `feedback` was sampled (kNoStamp: never)
  bool fresh = false;                    ///< the last receive() updated `feedback`
  std::uint32_t consecutive_errors = 0;  ///< failed periods in a row (0 after a good one)
  std::uint32_t total_errors = 0;        ///< failed periods since open()
  std::uint32_t retries = 0;             ///< missing replies tolerated by the retry policy
  std::uint32_t axis_error = 0;          ///< last `axis<N>.error` read with Request::kAxisError
  Tick error_stamp = kNoStamp;           ///< when axis_error was requested (kNoStamp: never)
  Error last_error = Error::kNone;       ///< the most recent error

  /// Back to the initial values.
  void reset() noexcept { *this = AxisState{}; }
};

/// What a period asks each axis for (one reply line per axis either way).
enum class Request : std::uint8_t {
  kFeedback = 0,   ///< `f <axis>`: position and velocity
  kAxisError = 1,  ///< `r axis<N>.error`: the axis error bits (feedback held for one period)
  kNone = 2,       ///< no request: the next receive() expects silence (after a missing reply,
                   ///< so that a late reply cannot pass for the answer to a newer request)
};

/// Per-period options of OdriveAsciiDriver::send().
struct SendOptions {
  bool feed = true;  ///< send `c` (and `u`): sets the torque, feeds the watchdog
  Request request = Request::kFeedback;  ///< what to ask each axis for
};

/// Worst-case bytes of the period that asks for the axis error instead of the feedback:
/// `c <axis> <torque>` + `r axis<N>.error` per axis, and its reply (a 9-character value).
inline void error_query_bytes(const ProtocolConfig& cfg, std::uint32_t& tx,
                              std::uint32_t& rx) noexcept {
  const std::uint32_t cs = cfg.checksum ? 4u : 0u;
  tx = worst_command_bytes(cfg, false) - (3u + cs + 1u) + 13u + cs + 1u;  // "r axis0.error\n"
  rx = static_cast<std::uint32_t>(kPropertyReplyChars) + cs + 2u;
}

/// Split-phase ODrive driver over a ByteStream: period k sends `c`, `f` (and `u`) for every
/// axis; period k+1 reads and parses the replies, then sends again. Keeps per-axis state and
/// counts consecutive errors.
///
/// Retry policy ("at most once"): a missing reply (for example a command line the device
/// dropped for a bad checksum) is tolerated once — the feedback is held with its old stamp,
/// `retries` counts it, and the next period's request is the retry. A second consecutive
/// missing reply, and any other error, is reported at once.
///
/// Inputs: torque [N m] per axis. Outputs: AxisState (position [rad], velocity [rad/s],
/// stamp [us]). Non-copyable; open()/close() explicit; nothing allocates.
class OdriveAsciiDriver {
 public:
  /// Most axes per ODrive.
  static constexpr std::size_t kMaxAxes = 2;
  /// Receive buffer for one period's replies [bytes].
  static constexpr std::size_t kRxBuffer = 2 * kMaxReply + 64;

  /// Driver configuration.
  struct Config {
    ProtocolConfig protocol;                             ///< formatting and parsing
    std::uint32_t axis_count = 1;                        ///< 1 or 2
    std::array<std::uint8_t, kMaxAxes> axes = {{0, 1}};  ///< ODrive axis numbers used
    std::uint32_t baud = 115200;                         ///< for the link budget and stamps [bit/s]
    Tick period = 4000;                                  ///< control period [us]
    Tick device_latency = 200;                           ///< see LinkBudgetInput [us]
    bool explicit_feed = true;           ///< send `u <axis>` as well (`c` also feeds)
    std::uint32_t max_silent_drops = 1;  ///< missing replies tolerated in a row
    bool check_budget = true;            ///< refuse configurations that do not fit

    /// Checks the fields, the protocol and (with check_budget) the link budget.
    Status validate() const noexcept {
      const Status p = protocol.validate();
      if (!p.ok()) return p;
      if (axis_count == 0 || axis_count > kMaxAxes)
        return Status::failure(Code::kInvalidArgument, "odrive: axis_count must be 1 or 2");
      for (std::size_t i = 0; i < axis_count; ++i) {
        if (axes[i] > 1)
          return Status::failure(Code::kInvalidArgument, "odrive: axes[i] must be 0 or 1");
      }
      if (period <= 0) return Status::failure(Code::kInvalidArgument, "odrive: period must be > 0");
      if (!check_budget) return Status::success();
      LinkBudgetInput in;
      in.baud = baud;
      in.period = period;
      in.axis_count = axis_count;
      in.explicit_feed = explicit_feed;
      in.device_latency = device_latency;
      in.protocol = protocol;
      LinkBudget b;
      return check_link_budget(in, b);
    }
  };

  /// Drives `stream` (not owned; must outlive the driver).
  explicit OdriveAsciiDriver(ByteStream& stream) noexcept : stream_(stream) {}
  OdriveAsciiDriver(const OdriveAsciiDriver&) = delete;
  OdriveAsciiDriver& operator=(const OdriveAsciiDriver&) = delete;
  ~OdriveAsciiDriver() { close(); }

  /// Validates and stores `cfg` (only while closed).
  Status configure(const Config& cfg) noexcept {
    if (open_) return Status::failure(Code::kInvalidArgument, "odrive: configure while open");
    const Status s = cfg.validate();
    if (!s.ok()) return s;
    cfg_ = cfg;
    configured_ = true;
    return Status::success();
  }
  /// Opens the stream (if needed), discards stale input and resets the axis state.
  Status open() noexcept {
    if (!configured_) return Status::failure(Code::kNotOpen, "odrive: configure() first");
    if (!stream_.is_open()) {
      const Status s = stream_.open();
      if (!s.ok()) return s;
    }
    stream_.flush_input();
    for (auto& a : axes_) a.reset();
    pending_ = false;
    open_ = true;
    return Status::success();
  }
  /// Stops using the stream (does not close it: the owner does). Idempotent.
  void close() noexcept {
    open_ = false;
    pending_ = false;
  }
  /// True between open() and close().
  bool is_open() const noexcept { return open_; }
  /// True when a send() awaits its receive().
  bool pending() const noexcept { return pending_; }

  /// Period k: discards stale input, then sends `c <axis> <torque[i]>`, `f <axis>` (and `u`)
  /// for every configured axis, all queued by `deadline`. A refused torque sends nothing.
  /// `now` stamps the feedback requested here. @rt_safe
  Result send(const std::array<float, kMaxAxes>& torque, Tick now, Tick deadline) noexcept {
    return send(torque, now, deadline, SendOptions{});
  }

  /// send() with options: `opt.feed` false sends only the requests (no `c`, no `u`: the
  /// watchdog is not fed and the torque set-point stays); `opt.request` kAxisError asks
  /// `r axis<N>.error` instead of `f` (and never sends `u`, to stay within the link budget),
  /// whose reply receive() stores in AxisState::axis_error. @rt_safe
  Result send(const std::array<float, kMaxAxes>& torque, Tick now, Tick deadline,
              const SendOptions& opt) noexcept {
    if (!open_) return make_error(Error::kNotOpen, "send() before open()");
    std::uint8_t buf[kMaxAxes * 3 * kMaxCommandLine];
    std::size_t n = 0;
    Tick stamp_offset[kMaxAxes] = {};
    for (std::size_t i = 0; i < cfg_.axis_count; ++i) {
      Line l;
      if (opt.feed) {
        Result r = format_torque(cfg_.protocol, cfg_.axes[i], torque[i], l);
        if (!r.ok()) return r;
        append(buf, n, l);
      }
      if (opt.request == Request::kNone) {
        continue;
      } else if (opt.request == Request::kAxisError) {
        char prop[16] = {'a', 'x', 'i', 's', '0', '.', 'e', 'r', 'r', 'o', 'r', '\0'};
        prop[4] = static_cast<char>('0' + cfg_.axes[i]);
        Result r = format_read(cfg_.protocol, prop, l);
        if (!r.ok()) return r;
      } else {
        format_feedback_request(cfg_.protocol, cfg_.axes[i], l);
      }
      append(buf, n, l);
      stamp_offset[i] = byte_time(static_cast<std::uint32_t>(n), cfg_.baud);
      if (opt.feed && cfg_.explicit_feed && opt.request == Request::kFeedback) {
        format_watchdog_feed(cfg_.protocol, cfg_.axes[i], l);
        append(buf, n, l);
      }
    }
    stream_.flush_input();
    const Status s = stream_.write(buf, n, deadline);
    if (!s.ok()) {
      pending_ = false;
      Result r;
      r.error = s.code == Code::kNotOpen ? Error::kNotOpen : Error::kTransport;
      r.status = s;
      return r;
    }
    for (std::size_t i = 0; i < cfg_.axis_count; ++i) request_stamp_[i] = now + stamp_offset[i];
    pending_ = true;
    pending_request_ = opt.request;
    return Result::success();
  }

  /// Period k+1: reads (until `deadline` at most) and parses the replies to the last send().
  /// Updates each axis' state; returns the first error that is not absorbed by the retry
  /// policy (kNone when every axis is fresh or within its one tolerated drop). @rt_safe
  Result receive(Tick deadline) noexcept {
    if (!open_) return make_error(Error::kNotOpen, "receive() before open()");
    if (!pending_) return make_error(Error::kNoReply, "receive() without a send()");
    pending_ = false;
    std::uint8_t rx[kRxBuffer];
    std::size_t n = 0;
    bool overflow = false;
    if (pending_request_ == Request::kNone) {
      // Nothing was asked: any byte now is a reply that came after its period.
      std::size_t got = 0;
      const Status s = stream_.read(rx, sizeof rx, got, deadline);
      if (s.ok() && got == 0) return Result::success();
      Result r = s.ok() ? make_error(Error::kLateReply, "reply after its period", rx, got)
                        : Result{Error::kTransport, s};
      for (std::size_t i = 0; i < cfg_.axis_count; ++i) fail(axes_[i], r.error);
      stream_.flush_input();
      return r;
    }
    while (count_lines(rx, n) < cfg_.axis_count) {
      if (n == sizeof rx) {
        overflow = true;
        break;
      }
      std::size_t got = 0;
      const Status s = stream_.read(rx + n, sizeof rx - n, got, deadline);
      if (!s.ok()) {
        Result r;
        r.error = Error::kTransport;
        r.status = s;
        for (std::size_t i = 0; i < cfg_.axis_count; ++i) fail(axes_[i], r.error);
        return r;
      }
      if (got == 0) break;
      n += got;
    }
    std::uint32_t streak[kMaxAxes] = {};
    for (std::size_t i = 0; i < cfg_.axis_count; ++i) streak[i] = axes_[i].consecutive_errors;
    Result first;
    std::size_t pos = 0;
    for (std::size_t i = 0; i < cfg_.axis_count; ++i) {
      std::size_t end = pos;
      while (end < n && rx[end] != '\n') ++end;
      std::size_t len = end < n ? end + 1 - pos : n - pos;
      Result r;
      if (overflow && end >= n) {
        r = make_error(Error::kOverlong, "more reply bytes than expected", rx + pos, len);
      } else if (pending_request_ == Request::kAxisError) {
        float v = 0.0f;
        bool cut = false;
        r = parse_property(cfg_.protocol, rx + pos, len, v, cut);
        if (r.ok() && !(v >= 0.0f && v <= 4294967040.0f &&
                        v == static_cast<float>(static_cast<std::uint32_t>(v)))) {
          r = make_error(Error::kGarbled, "axis error is not an unsigned integer", rx + pos, len);
        }
        if (r.ok()) {
          AxisState& a = axes_[i];
          a.axis_error = static_cast<std::uint32_t>(v);
          a.error_stamp = request_stamp_[i];
          a.fresh = false;  // the feedback is held for this period (not an error)
          a.consecutive_errors = 0;
        }
      } else {
        Feedback fb;
        r = parse_feedback(cfg_.protocol, rx + pos, len, fb);
        if (r.ok()) {
          AxisState& a = axes_[i];
          a.feedback = fb;
          a.stamp = request_stamp_[i];
          a.fresh = true;
          a.consecutive_errors = 0;
        }
      }
      pos += len;
      if (!r.ok()) {
        AxisState& a = axes_[i];
        fail(a, r.error);
        const bool tolerated =
            r.error == Error::kNoReply && a.consecutive_errors <= cfg_.max_silent_drops;
        if (tolerated) {
          ++a.retries;
        } else if (first.ok()) {
          first = r;
        }
      }
    }
    if (first.ok() && pos < n) {
      // Stray bytes: the replies cannot be trusted either (noise, a late or foreign reply).
      first = make_error(Error::kGarbled, "stray bytes after the replies", rx + pos, n - pos);
      for (std::size_t i = 0; i < cfg_.axis_count; ++i) {
        if (axes_[i].fresh) axes_[i].consecutive_errors = streak[i];
        fail(axes_[i], first.error);
      }
    }
    return first;
  }

  /// receive() then send(): one call per period. Returns the first error of the two.
  Result step(const std::array<float, kMaxAxes>& torque, Tick now, Tick receive_deadline,
              Tick send_deadline) noexcept {
    Result r = pending_ ? receive(receive_deadline) : Result::success();
    Result s = send(torque, now, send_deadline);
    return r.ok() ? s : r;
  }

  /// Sends `line` and waits for one reply line into reply[0..cap) (configuration time, not per
  /// period). A missing reply is retried once (`timeout` per attempt). @rt_safe
  Result transact(const Line& line, Tick start, Tick timeout, std::uint8_t* reply, std::size_t cap,
                  std::size_t& n) noexcept {
    n = 0;
    if (!open_) return make_error(Error::kNotOpen, "transact() before open()");
    Result r;
    for (int attempt = 0; attempt < 2; ++attempt) {
      const Tick deadline = start + static_cast<Tick>(attempt + 1) * timeout;
      stream_.flush_input();
      const Status s = stream_.write(line.bytes(), line.size, deadline);
      if (!s.ok()) {
        r.error = Error::kTransport;
        r.status = s;
        return r;
      }
      n = 0;
      while (n < cap) {
        std::size_t got = 0;
        const Status rs = stream_.read(reply + n, cap - n, got, deadline);
        if (!rs.ok()) {
          r.error = Error::kTransport;
          r.status = rs;
          return r;
        }
        if (got == 0) break;
        n += got;
        if (reply[n - 1] == '\n') break;
      }
      if (n > 0) return Result::success();
      r = make_error(Error::kNoReply, "no reply", line.bytes(), line.size);
    }
    return r;
  }

  /// `r <property>` as a float (see parse_property() for the 9-character cut).
  Result read_property(const char* property, Tick start, Tick timeout, float& value,
                       bool& maybe_cut) noexcept {
    Line l;
    Result r = format_read(cfg_.protocol, property, l);
    if (!r.ok()) return r;
    std::uint8_t reply[kMaxReply + 8];
    std::size_t n = 0;
    r = transact(l, start, timeout, reply, sizeof reply, n);
    if (!r.ok()) return r;
    return parse_property(cfg_.protocol, reply, n, value, maybe_cut);
  }

  /// `w <property> <value>`: the device replies only on error, so this waits until
  /// `start + timeout` for an error line; silence is success.
  Result write_property(const char* property, float value, Tick start, Tick timeout) noexcept {
    if (!open_) return make_error(Error::kNotOpen, "write_property() before open()");
    Line l;
    Result r = format_write(cfg_.protocol, property, value, l);
    if (!r.ok()) return r;
    stream_.flush_input();
    const Status s = stream_.write(l.bytes(), l.size, start + timeout);
    if (!s.ok()) {
      r.error = Error::kTransport;
      r.status = s;
      return r;
    }
    std::uint8_t reply[kMaxReply + 8];
    std::size_t n = 0;
    const Status rs = stream_.read(reply, sizeof reply, n, start + timeout);
    if (!rs.ok()) {
      r.error = Error::kTransport;
      r.status = rs;
      return r;
    }
    if (n == 0) return Result::success();
    std::size_t len = 0;
    r = detail::reply_content(cfg_.protocol, reply, n, len);
    if (!r.ok()) return r;
    return make_error(Error::kGarbled, "unexpected reply to w", reply, n);
  }

  /// State of configured axis `i` (0 .. axis_count - 1).
  const AxisState& axis(std::size_t i) const noexcept { return axes_[i < kMaxAxes ? i : 0]; }
  /// True when some axis has failed more periods in a row than the retry policy allows.
  bool comm_fault() const noexcept {
    for (std::size_t i = 0; i < cfg_.axis_count; ++i) {
      if (axes_[i].consecutive_errors > cfg_.max_silent_drops) return true;
    }
    return false;
  }
  /// The active configuration.
  const Config& config() const noexcept { return cfg_; }

 private:
  static void append(std::uint8_t* buf, std::size_t& n, const Line& l) noexcept {
    for (std::size_t k = 0; k < l.size; ++k) buf[n++] = static_cast<std::uint8_t>(l.data[k]);
  }
  static std::size_t count_lines(const std::uint8_t* p, std::size_t n) noexcept {
    std::size_t c = 0;
    for (std::size_t i = 0; i < n; ++i) c += p[i] == '\n' ? 1u : 0u;
    return c;
  }
  static void fail(AxisState& a, Error e) noexcept {
    a.fresh = false;
    ++a.consecutive_errors;
    ++a.total_errors;
    a.last_error = e;
  }

  ByteStream& stream_;
  Config cfg_{};
  bool configured_ = false;
  bool open_ = false;
  bool pending_ = false;
  Request pending_request_ = Request::kFeedback;
  std::array<AxisState, kMaxAxes> axes_{};
  std::array<Tick, kMaxAxes> request_stamp_{};
};

}  // namespace dualmotor::hw::odrive
