// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Quadrature encoder adapter: a wrapping 32-bit hardware count to angle [rad] and speed
/// [rad/s]. Count differences are taken modulo 2^32 (wrap-safe as long as fewer than 2^31
/// counts pass between two reads) and accumulated in 64 bits; speed is the count difference
/// over the difference of the counter's own time stamps.

#include <cstdint>

#include "dualmotor/core/time.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::hw {

/// Encoder scaling.
struct EncoderConfig {
  std::uint32_t counts_per_revolution = 4096;  ///< quadrature counts (4 x lines) per rev [1]
  int sign = 1;                                ///< +1 or -1: makes positive = lifting
  Tick min_speed_interval = 0;  ///< accumulate at least this long before a new speed [us]

  /// Checks the fields.
  Status validate() const noexcept {
    if (counts_per_revolution == 0)
      return Status::failure(Code::kInvalidArgument, "encoder: counts_per_revolution must be > 0");
    if (sign != 1 && sign != -1)
      return Status::failure(Code::kInvalidArgument, "encoder: sign must be +1 or -1");
    if (min_speed_interval < 0)
      return Status::failure(Code::kInvalidArgument, "encoder: min_speed_interval must be >= 0");
    return Status::success();
  }
};

/// Signed difference `now - before` of two wrapping 32-bit counts. @rt_safe
constexpr std::int32_t count_difference(std::uint32_t now, std::uint32_t before) noexcept {
  const std::uint32_t d = now - before;
  // Two's complement reinterpretation without implementation-defined conversion.
  return d < 0x80000000u ? static_cast<std::int32_t>(d) : -static_cast<std::int32_t>(~d) - 1;
}

/// One encoder reading.
struct EncoderReading {
  std::int64_t count = 0;  ///< counts since open(), sign applied [1]
  float angle = 0.0f;      ///< count as an angle [rad] (float: exact to 2^24 counts)
  float speed = 0.0f;      ///< from the last count difference [rad/s]
  Tick stamp = kNoStamp;   ///< the counter's latch time [us]
};

/// Encoder adapter over a QuadratureCounter (not owned). Non-copyable.
class Encoder {
 public:
  /// Reads `counter`.
  explicit Encoder(QuadratureCounter& counter) noexcept : counter_(counter) {}
  Encoder(const Encoder&) = delete;
  Encoder& operator=(const Encoder&) = delete;

  /// Validates `cfg` and takes the current count as zero.
  Status open(const EncoderConfig& cfg) noexcept {
    const Status v = cfg.validate();
    if (!v.ok()) return v;
    cfg_ = cfg;
    std::uint32_t c = 0;
    Tick t = 0;
    const Status s = counter_.read(c, t);
    if (!s.ok()) return s;
    last_raw_ = c;
    reading_ = EncoderReading{};
    reading_.stamp = t;
    speed_stamp_ = t;
    speed_count_ = 0;
    open_ = true;
    return Status::success();
  }
  /// Stops (idempotent).
  void close() noexcept { open_ = false; }
  /// Reads the counter and updates the reading. A stamp that does not advance keeps the last
  /// speed. @rt_safe
  Status read(EncoderReading& out) noexcept {
    if (!open_) return Status::failure(Code::kNotOpen, "encoder: not open");
    std::uint32_t c = 0;
    Tick t = 0;
    const Status s = counter_.read(c, t);
    if (!s.ok()) return s;
    const std::int64_t d = static_cast<std::int64_t>(count_difference(c, last_raw_)) * cfg_.sign;
    last_raw_ = c;
    reading_.count += d;
    const float k = 6.28318530717958647692f / static_cast<float>(cfg_.counts_per_revolution);
    reading_.angle = static_cast<float>(reading_.count) * k;
    const Tick dt = t - speed_stamp_;
    if (dt > 0 && dt >= cfg_.min_speed_interval) {
      const std::int64_t dc = reading_.count - speed_count_;
      reading_.speed = static_cast<float>(dc) * k / to_seconds<float>(dt);
      speed_count_ = reading_.count;
      speed_stamp_ = t;
    }
    reading_.stamp = t;
    out = reading_;
    return Status::success();
  }
  /// The last reading.
  const EncoderReading& reading() const noexcept { return reading_; }

 private:
  QuadratureCounter& counter_;
  EncoderConfig cfg_{};
  bool open_ = false;
  std::uint32_t last_raw_ = 0;
  std::int64_t speed_count_ = 0;
  Tick speed_stamp_ = 0;
  EncoderReading reading_{};
};

}  // namespace dualmotor::hw
