// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// HX711-class load-cell amplifier, non-blocking: poll() checks DOUT (low = ready) and never
/// waits; when ready it clocks out the 24-bit two's complement conversion plus 1..3 extra
/// pulses that select the gain of the NEXT conversion (25: A128, 26: B32, 27: A64). The first
/// conversions after power-up or a gain change are discarded (settling: 4 conversions), a
/// sensor that stays not-ready longer than a timeout is a latched fault, and each sample carries
/// its time stamp (10 or 80 samples/s is slower than the control loop: the consumer looks at
/// the age, not at "new every period").
///
/// Timing trap: PD_SCK high for more than 60 us powers the chip down (it wakes at A128), so
/// the bit-banged read must not be interrupted between the edges on the firmware.

#include <cstddef>
#include <cstdint>

#include "dualmotor/core/time.hpp"
#include "dualmotor/hw/ascii.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::hw {

/// Channel and gain; the value is the number of PD_SCK pulses per read that selects it.
enum class Hx711Gain : std::uint8_t {
  kA128 = 25,  ///< channel A, gain 128 (power-up default)
  kB32 = 26,   ///< channel B, gain 32
  kA64 = 27,   ///< channel A, gain 64
};

/// Sign-extends a 24-bit two's complement value. @rt_safe
constexpr std::int32_t hx711_sign_extend(std::uint32_t raw24) noexcept {
  return static_cast<std::int32_t>(raw24 & 0xFFFFFFu) - ((raw24 & 0x800000u) != 0u ? 0x1000000 : 0);
}

/// Where raw conversions come from: pins (Hx711Pins) or a pluggable source (a simulator, an
/// SPI-based reader). Non-copyable.
class Hx711Source {
 public:
  Hx711Source() = default;
  Hx711Source(const Hx711Source&) = delete;
  Hx711Source& operator=(const Hx711Source&) = delete;
  virtual ~Hx711Source() = default;
  /// True when a conversion is ready (DOUT low). Must not wait.
  virtual Status ready(bool& is_ready) noexcept = 0;
  /// Reads the ready conversion (24 bits, MSB first, unsigned) with `pulses` (25..27) in all.
  virtual Status read(int pulses, std::uint32_t& raw24) noexcept = 0;
};

/// Bit-banged HX711 on two pins (not owned).
class Hx711Pins final : public Hx711Source {
 public:
  /// DOUT input and PD_SCK output.
  Hx711Pins(DigitalIn& dout, DigitalOut& sck) noexcept : dout_(dout), sck_(sck) {}
  Status ready(bool& is_ready) noexcept override {
    bool high = true;
    const Status s = dout_.get(high);
    if (!s.ok()) return s;
    is_ready = !high;
    return Status::success();
  }
  Status read(int pulses, std::uint32_t& raw24) noexcept override {
    if (pulses < 25 || pulses > 27)
      return Status::failure(Code::kInvalidArgument, "hx711: pulses must be 25..27");
    std::uint32_t v = 0;
    for (int i = 0; i < pulses; ++i) {
      Status s = sck_.set(true);
      if (!s.ok()) return s;
      bool bit = false;
      if (i < 24) s = dout_.get(bit);
      const Status s2 = sck_.set(false);
      if (!s.ok()) return s;
      if (!s2.ok()) return s2;
      if (i < 24) v = (v << 1) | (bit ? 1u : 0u);
    }
    raw24 = v;
    return Status::success();
  }

 private:
  DigitalIn& dout_;
  DigitalOut& sck_;
};

/// Linear calibration: force = (raw - offset) * scale.
struct Hx711Calibration {
  float offset = 0.0f;  ///< raw reading at zero force [counts]
  float scale = 1.0f;   ///< force per count [N]

  /// Force of a raw reading [N]. @rt_safe
  float force(std::int32_t raw) const noexcept {
    return (static_cast<float>(raw) - offset) * scale;
  }
  /// Raw reading of a force (inverse, for tests and simulators) [counts].
  float raw(float force_value) const noexcept { return force_value / scale + offset; }
};

/// Tare: offset = mean of raw[0..n) (n >= 1), scale unchanged.
inline Status hx711_tare(const std::int32_t* raw, std::size_t n, Hx711Calibration& cal) noexcept {
  if (raw == nullptr || n == 0)
    return Status::failure(Code::kInvalidArgument, "hx711: tare needs samples");
  std::int64_t sum = 0;
  for (std::size_t i = 0; i < n; ++i) sum += raw[i];
  const std::int64_t q = sum / static_cast<std::int64_t>(n);
  const std::int64_t r = sum - q * static_cast<std::int64_t>(n);
  cal.offset = static_cast<float>(q) + static_cast<float>(r) / static_cast<float>(n);
  return Status::success();
}

/// Two-point calibration from raw readings at two known forces [N].
inline Status hx711_calibrate(std::int32_t raw0, float force0, std::int32_t raw1, float force1,
                              Hx711Calibration& cal) noexcept {
  if (raw0 == raw1 || !ascii::is_finite(force0) || !ascii::is_finite(force1) || force0 == force1)
    return Status::failure(Code::kInvalidArgument,
                           "hx711: calibration needs two distinct raw readings and forces");
  const float scale =
      (force1 - force0) / static_cast<float>(static_cast<std::int64_t>(raw1) - raw0);
  cal.scale = scale;
  cal.offset = static_cast<float>(raw0) - force0 / scale;
  return Status::success();
}

/// HX711 configuration.
struct Hx711Config {
  Hx711Gain gain = Hx711Gain::kA128;  ///< channel and gain
  float rate = 80.0f;                 ///< output data rate, 10 or 80 (RATE pin) [1/s]
  Tick timeout = 0;                   ///< not ready for longer = fault; 0: 4 sample periods [us]
  std::uint32_t settling = 4;         ///< conversions discarded after power-up / gain change
  Hx711Calibration calibration;       ///< raw -> force

  /// Checks the fields.
  Status validate() const noexcept {
    if (rate != 10.0f && rate != 80.0f)
      return Status::failure(Code::kInvalidArgument, "hx711: rate must be 10 or 80 /s");
    if (timeout != 0 && timeout < sample_period() + sample_period() / 2)
      return Status::failure(Code::kInvalidArgument,
                             "hx711: timeout must exceed 1.5 sample periods");
    if (!ascii::is_finite(calibration.scale) || calibration.scale == 0.0f ||
        !ascii::is_finite(calibration.offset))
      return Status::failure(Code::kInvalidArgument,
                             "hx711: calibration must be finite, scale != 0");
    return Status::success();
  }
  /// Time between conversions [us].
  Tick sample_period() const noexcept { return rate == 10.0f ? 100000 : 12500; }
  /// The effective timeout [us].
  Tick effective_timeout() const noexcept { return timeout != 0 ? timeout : 4 * sample_period(); }
};

/// One load-cell sample.
struct Hx711Sample {
  std::int32_t raw = 0;    ///< sign-extended conversion [counts]
  float force = 0.0f;      ///< calibrated force [N]
  Tick stamp = kNoStamp;   ///< when it was read [us]
  bool saturated = false;  ///< raw at 0x7FFFFF or -0x800000 (input out of range)
};

/// Non-blocking HX711 driver over an Hx711Source (not owned). Non-copyable.
class Hx711 {
 public:
  /// Reads from `source`.
  explicit Hx711(Hx711Source& source) noexcept : source_(source) {}
  Hx711(const Hx711&) = delete;
  Hx711& operator=(const Hx711&) = delete;

  /// Validates `cfg` and starts as after power-up at `now`: the chip converts at A128, so a
  /// different gain costs one more discarded conversion (it is selected by the first read).
  Status open(const Hx711Config& cfg, Tick now) noexcept {
    const Status v = cfg.validate();
    if (!v.ok()) return v;
    cfg_ = cfg;
    discard_ = cfg_.settling + (cfg_.gain != Hx711Gain::kA128 ? 1u : 0u);
    last_ready_ = now;
    faulted_ = false;
    last_ = Hx711Sample{};
    open_ = true;
    return Status::success();
  }
  /// Stops (idempotent).
  void close() noexcept { open_ = false; }
  /// Changes the gain: the next read selects it; that read's conversion (old gain) and the
  /// `settling` conversions after it are discarded.
  void set_gain(Hx711Gain g) noexcept {
    if (g == cfg_.gain) return;
    cfg_.gain = g;
    discard_ = 1u + cfg_.settling;
  }
  /// Sets the calibration (tare, two-point) without a restart.
  void set_calibration(const Hx711Calibration& c) noexcept { cfg_.calibration = c; }

  /// Polls once at `now`: `fresh` is true when `out` holds a new sample. Not ready for longer
  /// than the timeout latches a fault (kTimeout, until open()). Never waits. @rt_safe
  Status poll(Tick now, Hx711Sample& out, bool& fresh) noexcept {
    fresh = false;
    if (!open_) return Status::failure(Code::kNotOpen, "hx711: not open");
    if (faulted_) return fault_status(now);
    bool rdy = false;
    Status s = source_.ready(rdy);
    if (!s.ok()) return s;
    if (!rdy) {
      if (now - last_ready_ > cfg_.effective_timeout()) {
        faulted_ = true;
        return fault_status(now);
      }
      return Status::success();
    }
    std::uint32_t raw24 = 0;
    s = source_.read(static_cast<int>(cfg_.gain), raw24);
    if (!s.ok()) return s;
    last_ready_ = now;
    if (discard_ > 0) {
      --discard_;
      ++discarded_;
      return Status::success();
    }
    Hx711Sample smp;
    smp.raw = hx711_sign_extend(raw24);
    smp.saturated = smp.raw == 0x7FFFFF || smp.raw == -0x800000;
    smp.force = cfg_.calibration.force(smp.raw);
    smp.stamp = now;
    last_ = smp;
    out = smp;
    fresh = true;
    return Status::success();
  }
  /// The last sample (stamp kNoStamp before the first).
  const Hx711Sample& last() const noexcept { return last_; }
  /// Age of the last sample at `now` [us] (-1 when there is none).
  Tick age(Tick now) const noexcept { return last_.stamp == kNoStamp ? -1 : now - last_.stamp; }
  /// True after a timeout.
  bool faulted() const noexcept { return faulted_; }
  /// Conversions still to be discarded.
  std::uint32_t discard_remaining() const noexcept { return discard_; }
  /// Conversions discarded since construction.
  std::uint32_t discarded() const noexcept { return discarded_; }

 private:
  Status fault_status(Tick now) const noexcept {
    return ascii::make_status(Code::kTimeout, [&](ascii::TextBuilder& b) {
      b.str("hx711: not ready for ").num(static_cast<std::int64_t>(now - last_ready_));
      b.str(" us > timeout ").num(static_cast<std::int64_t>(cfg_.effective_timeout()));
      b.str(" us (absent or stuck sensor)");
    });
  }

  Hx711Source& source_;
  Hx711Config cfg_{};
  bool open_ = false;
  bool faulted_ = false;
  std::uint32_t discard_ = 0;
  std::uint32_t discarded_ = 0;
  Tick last_ready_ = 0;
  Hx711Sample last_{};
};

}  // namespace dualmotor::hw
