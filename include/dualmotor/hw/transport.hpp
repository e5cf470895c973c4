// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Small transport interfaces the device adapters are written against: a byte stream with
/// deadlines (UART), PWM outputs, digital inputs/outputs and a quadrature counter. Time comes
/// from dualmotor::Clock. Implementations: POSIX (termios serial, src/hw), the microcontroller's
/// board layer (firmware/), and fakes for tests. All are non-copyable, opened and closed
/// explicitly, and return every failure as a Status with a message; nothing throws, allocates
/// or blocks past the deadline it is given.

#include <cstddef>
#include <cstdint>

#include "dualmotor/core/time.hpp"

namespace dualmotor::hw {

/// Result codes of transport and device calls.
enum class Code : std::uint8_t {
  kOk = 0,
  kTimeout = 1,          ///< the deadline passed before the operation completed
  kError = 2,            ///< the OS / peripheral reported an error, or a reply was garbage
  kNotOpen = 3,          ///< the transport or device is not open
  kInvalidArgument = 4,  ///< a parameter is out of range (the message names it)
  kOverflow = 5,         ///< a buffer or a line was longer than allowed
};

/// Name of a Code ("ok", "timeout", ...).
constexpr const char* to_string(Code c) noexcept {
  switch (c) {
    case Code::kOk:
      return "ok";
    case Code::kTimeout:
      return "timeout";
    case Code::kError:
      return "error";
    case Code::kNotOpen:
      return "not_open";
    case Code::kInvalidArgument:
      return "invalid_argument";
    case Code::kOverflow:
      return "overflow";
  }
  return "?";
}

/// A result with a short message (fixed buffer, no heap; truncated when longer).
struct Status {
  static constexpr std::size_t kMessageSize = 128;  ///< buffer size, including the NUL

  Code code = Code::kOk;            ///< what happened
  char message[kMessageSize] = {};  ///< e.g. "odrive: reply 'unknown command' to 'f 0'"

  /// True when code is kOk.
  constexpr bool ok() const noexcept { return code == Code::kOk; }
  /// A kOk status.
  static Status success() noexcept { return Status{}; }
  /// A status with `c` and `msg` (copied, truncated to kMessageSize - 1 bytes).
  static Status failure(Code c, const char* msg) noexcept {
    Status s;
    s.code = c;
    std::size_t i = 0;
    if (msg != nullptr) {
      for (; msg[i] != '\0' && i + 1 < kMessageSize; ++i) s.message[i] = msg[i];
    }
    s.message[i] = '\0';
    return s;
  }
};

/// A byte stream with deadlines (a UART). Reads and writes are non-blocking beyond `deadline`
/// (a Tick on the caller's Clock; a deadline in the past means "what can be done now").
class ByteStream {
 public:
  ByteStream() = default;
  ByteStream(const ByteStream&) = delete;
  ByteStream& operator=(const ByteStream&) = delete;
  virtual ~ByteStream() = default;

  /// Opens the stream (device path, baud rate etc. are the implementation's configuration).
  virtual Status open() noexcept = 0;
  /// Closes it (idempotent).
  virtual void close() noexcept = 0;
  /// True while open.
  virtual bool is_open() const noexcept = 0;
  /// Writes all `n` bytes or fails; kTimeout when they could not all be queued by `deadline`
  /// (`written`, if given, receives how many were).
  virtual Status write(const std::uint8_t* data, std::size_t n, Tick deadline,
                       std::size_t* written = nullptr) noexcept = 0;
  /// Reads up to `cap` bytes into `data`, returning as soon as at least one byte is there (or at
  /// once with `got` = 0 when the deadline has passed: that is kOk, not an error).
  virtual Status read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                      Tick deadline) noexcept = 0;
  /// Discards everything received and not yet read.
  virtual void flush_input() noexcept = 0;
};

/// A PWM output (timer channel). Single precision: the firmware has no double arithmetic.
class PwmOut {
 public:
  PwmOut() = default;
  PwmOut(const PwmOut&) = delete;
  PwmOut& operator=(const PwmOut&) = delete;
  virtual ~PwmOut() = default;

  /// Starts the output at `frequency` [Hz] with duty 0 (line low).
  virtual Status open(float frequency) noexcept = 0;
  /// Stops it (line low).
  virtual void close() noexcept = 0;
  /// Sets the high time per period [us] (servos) — the implementation rounds to its timer.
  virtual Status set_pulse_us(float pulse_us) noexcept = 0;
  /// Sets the duty cycle in [0, 1].
  virtual Status set_duty(float duty) noexcept = 0;
};

/// A PWM input (timer in input-capture mode) that measures a line's duty cycle, e.g. the
/// ESCON's set-value line read back at the drive's connector.
class PwmIn {
 public:
  PwmIn() = default;
  PwmIn(const PwmIn&) = delete;
  PwmIn& operator=(const PwmIn&) = delete;
  virtual ~PwmIn() = default;
  /// The duty in [0, 1] of the last complete PWM cycle; a line without edges (stuck low or
  /// high) reads 0 or 1.
  virtual Status read_duty(float& duty) noexcept = 0;
};

/// A digital output (enable lines).
class DigitalOut {
 public:
  DigitalOut() = default;
  DigitalOut(const DigitalOut&) = delete;
  DigitalOut& operator=(const DigitalOut&) = delete;
  virtual ~DigitalOut() = default;
  /// Drives the line high (true) or low.
  virtual Status set(bool high) noexcept = 0;
};

/// A digital input (ready/fault lines, HX711 DOUT, E-stop).
class DigitalIn {
 public:
  DigitalIn() = default;
  DigitalIn(const DigitalIn&) = delete;
  DigitalIn& operator=(const DigitalIn&) = delete;
  virtual ~DigitalIn() = default;
  /// Reads the line into `high`.
  virtual Status get(bool& high) noexcept = 0;
};

/// A hardware quadrature counter (timer in encoder mode): a wrapping 32-bit count.
class QuadratureCounter {
 public:
  QuadratureCounter() = default;
  QuadratureCounter(const QuadratureCounter&) = delete;
  QuadratureCounter& operator=(const QuadratureCounter&) = delete;
  virtual ~QuadratureCounter() = default;
  /// The raw count (wraps modulo 2^32; differences are taken wrap-safe by the encoder adapter)
  /// and the Tick at which it was latched.
  virtual Status read(std::uint32_t& count, Tick& stamp) noexcept = 0;
};

}  // namespace dualmotor::hw
