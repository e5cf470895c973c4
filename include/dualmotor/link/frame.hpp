// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Binary frames between the host and the microcontroller (processor-in-the-loop link).
///
/// A frame on the wire is `COBS(payload) 0x00`, where
///
///     payload = type:u8 | seq:u16 | body[...] | crc:u16
///
/// all integers little-endian, floats IEEE-754 binary32 little-endian, `crc` the
/// CRC-16/CCITT-FALSE of `type | seq | body`. Each message type has one fixed body size:
///
/// | type | direction  | body                                          | bytes |
/// |------|------------|-----------------------------------------------|-------|
/// | 0x01 | host -> MCU | SensorInput: Measurements<float> + operator  | 57    |
/// | 0x02 | MCU -> host | ControlOutput: Command<float> + status       | 29    |
/// | 0x03 | host -> MCU | EndOfRun: the host's number of SensorInputs  | 4     |
///
/// SensorInput body: time:i64, theta1:f32, theta2:f32, w1:f32, w2:f32, encoder_stamp:i64,
/// force:f32, force_stamp:i64, faults:u32, request:u8, value:f32, jog:f32.
/// ControlOutput body: em1_mode:u8, em1_velocity:f32, em1_torque:f32, em2_torque:f32,
/// brake_torque:f32, brake_angle:f32, mode:u8, fault_cause:u8, fall_phase:u8, flags:u8,
/// saturation:u32. EndOfRun body: periods:u32.
///
/// Each sender numbers its frames 0, 1, 2, ... (mod 2^16); the receiver reports a gap as
/// DecodeStatus::kOutOfSequence but still delivers the frame and follows the new number.
/// Everything here is noexcept, uses fixed-size buffers, and has no double arithmetic (it
/// compiles for the Cortex-M4F image).

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "dualmotor/actuator.hpp"
#include "dualmotor/core/time.hpp"
#include "dualmotor/link/cobs.hpp"
#include "dualmotor/link/crc.hpp"

namespace dualmotor::link {

static_assert(std::numeric_limits<float>::is_iec559 && sizeof(float) == 4,
              "the frame format carries IEEE-754 binary32 floats");

/// Message types (first payload byte).
enum class MessageType : std::uint8_t {
  kSensorInput = 0x01,    ///< host -> MCU: measurements and operator input (SensorInput)
  kControlOutput = 0x02,  ///< MCU -> host: command and controller status (ControlOutput)
  kEndOfRun = 0x03,       ///< host -> MCU: the run is over (EndOfRun)
};

/// Bytes of the payload header (type, sequence number).
inline constexpr std::size_t kHeaderSize = 3;
/// Bytes of the CRC trailer.
inline constexpr std::size_t kCrcSize = 2;
/// Body size of a kSensorInput frame.
inline constexpr std::size_t kSensorInputSize = 57;
/// Body size of a kControlOutput frame.
inline constexpr std::size_t kControlOutputSize = 29;
/// Body size of a kEndOfRun frame.
inline constexpr std::size_t kEndOfRunSize = 4;
/// Largest body of any message type (decoder buffer size).
inline constexpr std::size_t kMaxBodySize = 64;
/// Largest payload (header + body + CRC) before COBS.
inline constexpr std::size_t kMaxPayloadSize = kHeaderSize + kMaxBodySize + kCrcSize;
/// Largest frame on the wire, including the 0x00 delimiter (size of an encode buffer).
inline constexpr std::size_t kMaxFrameSize = cobs_max_encoded_size(kMaxPayloadSize) + 1u;

/// Body size of message type `t`, or 0 for an unknown type.
constexpr std::size_t body_size(MessageType t) noexcept {
  switch (t) {
    case MessageType::kSensorInput:
      return kSensorInputSize;
    case MessageType::kControlOutput:
      return kControlOutputSize;
    case MessageType::kEndOfRun:
      return kEndOfRunSize;
  }
  return 0;
}

/// True when `raw` is a known MessageType value.
constexpr bool is_message_type(std::uint8_t raw) noexcept {
  return body_size(static_cast<MessageType>(raw)) != 0u;
}

/// Host -> MCU, one per control period: the actuator's measurements and the operator input.
/// `request` carries the numeric value of dualmotor::Request (the link does not interpret it).
struct SensorInput {
  Measurements<float> measurements{};  ///< the period's measurements (Tick fields as int64)
  std::uint8_t request = 0;            ///< dualmotor::Request value (0 = none)
  float value = 0.0F;                  ///< the request's value (N or kg)
  float jog = 0.0F;                    ///< Transfer jog in [-1, 1]
};

/// Bits of ControllerStatus::flags.
enum StatusFlag : std::uint8_t {
  kStatusConfigValid = 1u << 0,   ///< the controller's configuration is valid
  kStatusFaultPresent = 1u << 1,  ///< the safety check failed this period
  kStatusMassValid = 1u << 2,     ///< the patient mass is known
  kStatusEngaging = 1u << 3,      ///< a mode change's brake sequence is in progress
  kStatusAccepted = 1u << 4,      ///< this period's operator request was accepted
};

/// A compact controller status: numeric values of dualmotor::Mode, FaultCause and FallPhase,
/// StatusFlag bits and the SaturationFlag bits of the period.
struct ControllerStatus {
  std::uint8_t mode = 0;         ///< dualmotor::Mode value
  std::uint8_t fault_cause = 0;  ///< dualmotor::FaultCause value of the latched fault (0 = none)
  std::uint8_t fall_phase = 0;   ///< dualmotor::FallPhase value
  std::uint8_t flags = 0;        ///< StatusFlag bits
  std::uint32_t saturation = 0;  ///< dualmotor::SaturationFlag bits
};

/// MCU -> host, one per control period: the command and the controller's status.
struct ControlOutput {
  Command<float> command{};   ///< the command sent to the drivers
  ControllerStatus status{};  ///< what the controller did
};

/// Host -> MCU, once at the end of a processor-in-the-loop run: the image stops its loop,
/// reports and exits.
struct EndOfRun {
  std::uint32_t periods = 0;  ///< SensorInput frames the host sent in the run [-]
};

/// A decoded frame: type, sequence number and body bytes (not yet interpreted).
struct Frame {
  MessageType type = MessageType::kSensorInput;   ///< message type
  std::uint16_t seq = 0;                          ///< sender's sequence number
  std::size_t size = 0;                           ///< body bytes used
  std::array<std::uint8_t, kMaxBodySize> body{};  ///< body bytes
};

namespace detail {

/// Little-endian writer into a fixed buffer (the caller guarantees the room).
class Writer {
 public:
  explicit Writer(std::uint8_t* p) noexcept : p_(p) {}
  void u8(std::uint8_t v) noexcept { p_[n_++] = v; }
  void u16(std::uint16_t v) noexcept {
    u8(static_cast<std::uint8_t>(v & 0xFFu));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) noexcept {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu));
  }
  void i64(std::int64_t v) noexcept {
    const auto u = static_cast<std::uint64_t>(v);
    for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>((u >> (8 * i)) & 0xFFu));
  }
  void f32(float v) noexcept {
    std::uint32_t u = 0;
    std::memcpy(&u, &v, sizeof u);
    u32(u);
  }
  std::size_t size() const noexcept { return n_; }

 private:
  std::uint8_t* p_;
  std::size_t n_ = 0;
};

/// Little-endian reader from a fixed buffer (the caller has checked the size).
class Reader {
 public:
  explicit Reader(const std::uint8_t* p) noexcept : p_(p) {}
  std::uint8_t u8() noexcept { return p_[n_++]; }
  std::uint16_t u16() noexcept {
    const std::uint16_t lo = u8();
    return static_cast<std::uint16_t>(lo | static_cast<std::uint16_t>(u8() << 8));
  }
  std::uint32_t u32() noexcept {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(u8()) << (8 * i);
    return v;
  }
  std::int64_t i64() noexcept {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(u8()) << (8 * i);
    return static_cast<std::int64_t>(v);
  }
  float f32() noexcept {
    const std::uint32_t u = u32();
    float v = 0.0F;
    std::memcpy(&v, &u, sizeof v);
    return v;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_ = 0;
};

}  // namespace detail

/// Writes the SensorInput body (kSensorInputSize bytes) to `out`. @rt_safe
inline void write_body(const SensorInput& s, std::uint8_t* out) noexcept {
  detail::Writer w(out);
  const Measurements<float>& m = s.measurements;
  w.i64(m.time);
  w.f32(m.theta1);
  w.f32(m.theta2);
  w.f32(m.w1);
  w.f32(m.w2);
  w.i64(m.encoder_stamp);
  w.f32(m.force);
  w.i64(m.force_stamp);
  w.u32(m.faults);
  w.u8(s.request);
  w.f32(s.value);
  w.f32(s.jog);
}

/// Writes the ControlOutput body (kControlOutputSize bytes) to `out`. @rt_safe
inline void write_body(const ControlOutput& c, std::uint8_t* out) noexcept {
  detail::Writer w(out);
  w.u8(static_cast<std::uint8_t>(c.command.em1_mode));
  w.f32(c.command.em1_velocity);
  w.f32(c.command.em1_torque);
  w.f32(c.command.em2_torque);
  w.f32(c.command.brake_torque);
  w.f32(c.command.brake_angle);
  w.u8(c.status.mode);
  w.u8(c.status.fault_cause);
  w.u8(c.status.fall_phase);
  w.u8(c.status.flags);
  w.u32(c.status.saturation);
}

/// Writes the EndOfRun body (kEndOfRunSize bytes) to `out`. @rt_safe
inline void write_body(const EndOfRun& e, std::uint8_t* out) noexcept {
  detail::Writer w(out);
  w.u32(e.periods);
}

/// Encodes a frame of type `type`, number `seq` and body `body` (`n` bytes) into `out`
/// (capacity `cap`, kMaxFrameSize is always enough): COBS of header, body and CRC, then 0x00.
/// @return bytes written, or 0 when `n` > kMaxBodySize or `cap` is too small. @rt_safe
inline std::size_t encode_frame(MessageType type, std::uint16_t seq, const std::uint8_t* body,
                                std::size_t n, std::uint8_t* out, std::size_t cap) noexcept {
  if (n > kMaxBodySize || (n > 0u && body == nullptr) || out == nullptr) return 0u;
  std::array<std::uint8_t, kMaxPayloadSize> payload{};
  payload[0] = static_cast<std::uint8_t>(type);
  payload[1] = static_cast<std::uint8_t>(seq & 0xFFu);
  payload[2] = static_cast<std::uint8_t>(seq >> 8);
  for (std::size_t i = 0; i < n; ++i) payload[kHeaderSize + i] = body[i];
  const std::uint16_t crc = crc16(payload.data(), kHeaderSize + n);
  payload[kHeaderSize + n] = static_cast<std::uint8_t>(crc & 0xFFu);
  payload[kHeaderSize + n + 1u] = static_cast<std::uint8_t>(crc >> 8);
  if (cap < 2u) return 0u;
  const std::size_t e = cobs_encode(payload.data(), kHeaderSize + n + kCrcSize, out, cap - 1u);
  if (e == 0u) return 0u;
  out[e] = 0u;
  return e + 1u;
}

/// Encodes `s` as a kSensorInput frame numbered `seq` into `out` (capacity `cap`).
/// @return bytes written (0: `cap` too small). @rt_safe
inline std::size_t encode(const SensorInput& s, std::uint16_t seq, std::uint8_t* out,
                          std::size_t cap) noexcept {
  std::array<std::uint8_t, kSensorInputSize> b{};
  write_body(s, b.data());
  return encode_frame(MessageType::kSensorInput, seq, b.data(), b.size(), out, cap);
}

/// Encodes `c` as a kControlOutput frame numbered `seq` into `out` (capacity `cap`).
/// @return bytes written (0: `cap` too small). @rt_safe
inline std::size_t encode(const ControlOutput& c, std::uint16_t seq, std::uint8_t* out,
                          std::size_t cap) noexcept {
  std::array<std::uint8_t, kControlOutputSize> b{};
  write_body(c, b.data());
  return encode_frame(MessageType::kControlOutput, seq, b.data(), b.size(), out, cap);
}

/// Encodes `e` as a kEndOfRun frame numbered `seq` into `out` (capacity `cap`).
/// @return bytes written (0: `cap` too small). @rt_safe
inline std::size_t encode(const EndOfRun& e, std::uint16_t seq, std::uint8_t* out,
                          std::size_t cap) noexcept {
  std::array<std::uint8_t, kEndOfRunSize> b{};
  write_body(e, b.data());
  return encode_frame(MessageType::kEndOfRun, seq, b.data(), b.size(), out, cap);
}

/// Interprets `f` as a SensorInput. @return false when `f` is of another type or size.
/// @rt_safe
inline bool decode(const Frame& f, SensorInput& s) noexcept {
  if (f.type != MessageType::kSensorInput || f.size != kSensorInputSize) return false;
  detail::Reader r(f.body.data());
  Measurements<float>& m = s.measurements;
  m.time = r.i64();
  m.theta1 = r.f32();
  m.theta2 = r.f32();
  m.w1 = r.f32();
  m.w2 = r.f32();
  m.encoder_stamp = r.i64();
  m.force = r.f32();
  m.force_stamp = r.i64();
  m.faults = r.u32();
  s.request = r.u8();
  s.value = r.f32();
  s.jog = r.f32();
  return true;
}

/// Interprets `f` as a ControlOutput. @return false when `f` is of another type or size, or
/// its em1_mode is not an Em1Mode value. @rt_safe
inline bool decode(const Frame& f, ControlOutput& c) noexcept {
  if (f.type != MessageType::kControlOutput || f.size != kControlOutputSize) return false;
  detail::Reader r(f.body.data());
  const std::uint8_t mode = r.u8();
  if (mode > static_cast<std::uint8_t>(Em1Mode::kTorque)) return false;
  c.command.em1_mode = static_cast<Em1Mode>(mode);
  c.command.em1_velocity = r.f32();
  c.command.em1_torque = r.f32();
  c.command.em2_torque = r.f32();
  c.command.brake_torque = r.f32();
  c.command.brake_angle = r.f32();
  c.status.mode = r.u8();
  c.status.fault_cause = r.u8();
  c.status.fall_phase = r.u8();
  c.status.flags = r.u8();
  c.status.saturation = r.u32();
  return true;
}

/// Interprets `f` as an EndOfRun. @return false when `f` is of another type or size. @rt_safe
inline bool decode(const Frame& f, EndOfRun& e) noexcept {
  if (f.type != MessageType::kEndOfRun || f.size != kEndOfRunSize) return false;
  detail::Reader r(f.body.data());
  e.periods = r.u32();
  return true;
}

/// What FrameDecoder::feed() found.
enum class DecodeStatus : std::uint8_t {
  kNeedMore = 0,       ///< no complete frame yet
  kFrame = 1,          ///< a valid frame, numbered as expected: frame() holds it
  kOutOfSequence = 2,  ///< a valid frame whose number is not the expected one: frame() holds
                       ///< it and the decoder now expects its successor
  kBadCrc = 3,         ///< the CRC does not match (frame dropped)
  kTruncated = 4,      ///< shorter than header + CRC, or than its type's body (dropped)
  kOverLong = 5,       ///< more bytes than kMaxFrameSize before a delimiter, or longer than its
                       ///< type's body (dropped; the rest up to the next 0x00 is skipped)
  kCobsError = 6,      ///< invalid byte stuffing: a code byte runs past the delimiter (dropped)
  kUnknownType = 7,    ///< the CRC matches but the type is unknown (dropped)
};

/// Name of a DecodeStatus ("frame", "bad_crc", ...).
constexpr const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kNeedMore:
      return "need_more";
    case DecodeStatus::kFrame:
      return "frame";
    case DecodeStatus::kOutOfSequence:
      return "out_of_sequence";
    case DecodeStatus::kBadCrc:
      return "bad_crc";
    case DecodeStatus::kTruncated:
      return "truncated";
    case DecodeStatus::kOverLong:
      return "over_long";
    case DecodeStatus::kCobsError:
      return "cobs_error";
    case DecodeStatus::kUnknownType:
      return "unknown_type";
  }
  return "?";
}

/// True when `s` delivers a frame (kFrame or kOutOfSequence).
constexpr bool has_frame(DecodeStatus s) noexcept {
  return s == DecodeStatus::kFrame || s == DecodeStatus::kOutOfSequence;
}

/// Counters of a FrameDecoder, indexed by DecodeStatus (kNeedMore unused).
struct DecoderStats {
  std::array<std::uint32_t, 8> count{};  ///< results per DecodeStatus value
  /// The number of results `s`.
  constexpr std::uint32_t operator[](DecodeStatus s) const noexcept {
    return count[static_cast<std::size_t>(s)];
  }
};

/// Streaming decoder: feed received bytes one at a time (from a UART interrupt or a polled
/// read) and get frames. Empty frames (consecutive 0x00) are skipped silently, so a sender may
/// prefix a frame with 0x00 to resynchronise the receiver. Fixed buffers, no heap. @rt_safe
class FrameDecoder {
 public:
  /// Forgets any partial frame and the expected sequence number (the next frame is in sequence).
  void reset() noexcept {
    n_ = 0;
    skipping_ = false;
    synced_ = false;
  }

  /// Feeds one received byte. @return kNeedMore, or the result of the frame the byte ended.
  DecodeStatus feed(std::uint8_t b) noexcept {
    if (b != 0u) {
      if (skipping_) return DecodeStatus::kNeedMore;
      if (n_ >= raw_.size()) {
        skipping_ = true;
        n_ = 0;
        return count(DecodeStatus::kOverLong);
      }
      raw_[n_++] = b;
      return DecodeStatus::kNeedMore;
    }
    const std::size_t n = n_;
    n_ = 0;
    if (skipping_) {
      skipping_ = false;
      return DecodeStatus::kNeedMore;
    }
    if (n == 0u) return DecodeStatus::kNeedMore;
    return count(finish(n));
  }

  /// Feeds `n` bytes, calling `on_result(DecodeStatus, const Frame&)` for each result other
  /// than kNeedMore (the Frame is meaningful when has_frame(status)). @rt_safe
  template <typename F>
  void feed(const std::uint8_t* data, std::size_t n, F&& on_result) noexcept {
    for (std::size_t i = 0; i < n; ++i) {
      const DecodeStatus s = feed(data[i]);
      if (s != DecodeStatus::kNeedMore) on_result(s, frame_);
    }
  }

  /// The last frame delivered (kFrame or kOutOfSequence).
  const Frame& frame() const noexcept { return frame_; }
  /// The sequence number expected next (meaningful once a frame has been received).
  std::uint16_t expected_sequence() const noexcept { return expected_; }
  /// Counts of every result so far.
  const DecoderStats& stats() const noexcept { return stats_; }

 private:
  DecodeStatus count(DecodeStatus s) noexcept {
    ++stats_.count[static_cast<std::size_t>(s)];
    return s;
  }

  DecodeStatus finish(std::size_t n) noexcept {
    std::array<std::uint8_t, kMaxPayloadSize + 1u> p{};  // +1: tell "too long" from "fits"
    std::size_t size = 0;
    const CobsResult r = cobs_decode(raw_.data(), n, p.data(), p.size(), size);
    if (r == CobsResult::kTooLong) return DecodeStatus::kOverLong;
    if (r != CobsResult::kOk) return DecodeStatus::kCobsError;
    if (size < kHeaderSize + kCrcSize) return DecodeStatus::kTruncated;
    if (size > kMaxPayloadSize) return DecodeStatus::kOverLong;
    const std::size_t body = size - kHeaderSize - kCrcSize;
    const auto crc = static_cast<std::uint16_t>(p[size - 2u] | (p[size - 1u] << 8));
    if (crc16(p.data(), size - kCrcSize) != crc) return DecodeStatus::kBadCrc;
    if (!is_message_type(p[0])) return DecodeStatus::kUnknownType;
    const auto type = static_cast<MessageType>(p[0]);
    if (body < body_size(type)) return DecodeStatus::kTruncated;
    if (body > body_size(type)) return DecodeStatus::kOverLong;
    frame_.type = type;
    frame_.seq = static_cast<std::uint16_t>(p[1] | (p[2] << 8));
    frame_.size = body;
    for (std::size_t i = 0; i < body; ++i) frame_.body[i] = p[kHeaderSize + i];
    const bool in_sequence = !synced_ || frame_.seq == expected_;
    synced_ = true;
    expected_ = static_cast<std::uint16_t>(frame_.seq + 1u);
    return in_sequence ? DecodeStatus::kFrame : DecodeStatus::kOutOfSequence;
  }

  std::array<std::uint8_t, kMaxFrameSize - 1u> raw_{};  // COBS bytes of the current frame
  std::size_t n_ = 0;
  bool skipping_ = false;
  bool synced_ = false;
  std::uint16_t expected_ = 0;
  Frame frame_{};
  DecoderStats stats_{};
};

/// Numbers and encodes outgoing frames (one encoder per direction and sender).
class FrameEncoder {
 public:
  /// Encodes `msg` (SensorInput, ControlOutput or EndOfRun) with the next sequence number into
  /// `out` (capacity `cap`). @return bytes written (0: `cap` too small; the number is not used up).
  /// @rt_safe
  template <typename Message>
  std::size_t encode(const Message& msg, std::uint8_t* out, std::size_t cap) noexcept {
    const std::size_t n = link::encode(msg, seq_, out, cap);
    if (n != 0u) seq_ = static_cast<std::uint16_t>(seq_ + 1u);
    return n;
  }
  /// The number the next frame gets.
  std::uint16_t next_sequence() const noexcept { return seq_; }
  /// Sets the number the next frame gets.
  void set_next_sequence(std::uint16_t s) noexcept { seq_ = s; }

 private:
  std::uint16_t seq_ = 0;
};

}  // namespace dualmotor::link
