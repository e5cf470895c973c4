// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Sensors with their own sample rates, quantisation, noise, delay and timestamps: incremental
/// encoders (speed from count differences, as firmware computes it) and an HX711-class load
/// cell (averaging conversion at 10 or 80 samples/s).

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "dualmotor/core/validation.hpp"
#include "dualmotor/sim/noise.hpp"

namespace dualmotor::sim {

/// One published sensor sample.
/// @ingroup sim
struct SensorSample {
  double stamp = 0.0;  ///< time the value was sampled (encoder) or converted (load cell) [s]
  double value = 0.0;  ///< angle [rad] or force [N]
  double rate = 0.0;   ///< speed [rad/s] (encoders; 0 for the load cell)
};

/// Fixed-capacity delay line: samples become visible `delay` after their stamp.
/// @ingroup sim
class DelayLine {
 public:
  static constexpr std::size_t kSlots = 64;  ///< samples kept

  /// Empties the line.
  void reset() noexcept {
    head_ = 0;
    count_ = 0;
  }
  /// Appends a sample (the oldest is overwritten when full). @rt_safe
  void push(const SensorSample& s) noexcept {
    slots_[head_] = s;
    head_ = (head_ + 1) % kSlots;
    if (count_ < kSlots) ++count_;
  }
  /// Newest sample with `stamp <= t_visible`; false when there is none. @rt_safe
  bool newest_before(double t_visible, SensorSample& out) const noexcept {
    for (std::size_t k = 0; k < count_; ++k) {
      const SensorSample& s = slots_[(head_ + kSlots - 1 - k) % kSlots];
      if (s.stamp <= t_visible) {
        out = s;
        return true;
      }
    }
    return false;
  }

 private:
  std::array<SensorSample, kSlots> slots_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
};

/// Incremental encoder on a motor shaft.
/// @ingroup sim
struct EncoderConfig {
  double counts_per_rev = 2000.0;  ///< counts per revolution after decoding (500 CPT x4) [-]
  double sample_rate = 1000.0;     ///< sampling rate [Hz] (<= the physics rate)
  double delay = 0.0;              ///< transport delay sample -> controller [s]
  double speed_cutoff = 0.0;       ///< first-order low-pass on the speed [Hz], 0 = raw difference

  /// Appends every invalid field.
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "counts_per_rev", counts_per_rev, 1.0, 1e9);
    v.positive(section, "sample_rate", sample_rate);
    v.range(section, "delay", delay, 0.0, static_cast<double>(DelayLine::kSlots - 2) / sample_rate,
            false, false, "the delay line holds 62 samples");
    v.non_negative(section, "speed_cutoff", speed_cutoff);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("counts_per_rev", &EncoderConfig::counts_per_rev, "-",
      "counts per revolution after decoding (500 CPT x4)");
    v("sample_rate", &EncoderConfig::sample_rate, "Hz", "sampling rate (<= the physics rate)");
    v("delay", &EncoderConfig::delay, "s", "transport delay sample -> controller");
    v("speed_cutoff", &EncoderConfig::speed_cutoff, "Hz",
      "first-order low-pass on the speed, 0 = raw difference");
  }
};

/// Encoder state: counts, speed from differences of counts, published through a delay.
/// @ingroup sim
class Encoder {
 public:
  Encoder() = default;
  /// Uses `cfg` (which should pass its validate()).
  explicit Encoder(const EncoderConfig& cfg) noexcept : cfg_(cfg) { reset(); }

  /// No sample yet; the first one is taken at t = 0.
  void reset() noexcept {
    line_.reset();
    k_ = 0;
    have_prev_ = false;
    prev_count_ = 0;
    prev_stamp_ = 0.0;
    speed_ = 0.0;
  }
  /// Offers the true angle at physics time `t`; samples when a sample instant `k / rate` is
  /// reached (half a physics step of tolerance). `dt` is the physics step. @rt_safe
  void update(double t, double dt, double angle) noexcept {
    const double due = static_cast<double>(k_) / cfg_.sample_rate;
    if (t + 0.5 * dt < due) return;
    ++k_;
    if (frozen_) return;
    const double cnt = std::floor(angle * cfg_.counts_per_rev / kTwoPi);
    const std::int64_t count = static_cast<std::int64_t>(cnt);
    const double q = kTwoPi / cfg_.counts_per_rev;
    if (have_prev_ && t > prev_stamp_) {
      const double raw = static_cast<double>(count - prev_count_) * q / (t - prev_stamp_);
      if (cfg_.speed_cutoff > 0.0) {
        const double a = 1.0 - std::exp(-kTwoPi * cfg_.speed_cutoff * (t - prev_stamp_));
        speed_ += a * (raw - speed_);
      } else {
        speed_ = raw;
      }
    }
    have_prev_ = true;
    prev_count_ = count;
    prev_stamp_ = t;
    line_.push(SensorSample{t, static_cast<double>(count) * q, speed_});
  }
  /// The sample visible at time `t` (stamp <= t - delay); false before the first. @rt_safe
  bool read(double t, SensorSample& out) const noexcept {
    return line_.newest_before(t - cfg_.delay + 1e-12, out);
  }
  /// Stops taking samples (a stuck encoder: values and stamps stop changing). @rt_safe
  void freeze(bool on) noexcept { frozen_ = on; }
  /// True while frozen.
  bool frozen() const noexcept { return frozen_; }
  /// Angle quantum `2 pi / counts_per_rev` [rad].
  double resolution() const noexcept { return kTwoPi / cfg_.counts_per_rev; }
  const EncoderConfig& config() const noexcept { return cfg_; }  ///< parameters

 private:
  static constexpr double kTwoPi = 6.283185307179586;
  EncoderConfig cfg_{};
  DelayLine line_{};
  std::int64_t k_ = 0;
  bool have_prev_ = false;
  bool frozen_ = false;
  std::int64_t prev_count_ = 0;
  double prev_stamp_ = 0.0;
  double speed_ = 0.0;
};

/// HX711-class load cell on the strap.
/// @ingroup sim
struct LoadCellConfig {
  double sample_rate = 80.0;  ///< conversions per second (HX711: 10 or 80) [Hz]
  double noise_sd = 2.0;      ///< white noise standard deviation per sample [N]
  double resolution = 0.1;    ///< quantisation step of the reported force [N]
  double delay = 0.0;         ///< transport delay data-ready -> controller [s]
  double offset = 0.0;        ///< zero offset (tare error) [N]
  double gain_error = 0.0;    ///< relative scale error [-]
  double range = 5000.0;      ///< reported values saturate at +-range [N]

  /// Appends every invalid field.
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "sample_rate", sample_rate);
    v.non_negative(section, "noise_sd", noise_sd);
    v.non_negative(section, "resolution", resolution, "0 = no quantisation");
    v.range(section, "delay", delay, 0.0, static_cast<double>(DelayLine::kSlots - 2) / sample_rate,
            false, false, "the delay line holds 62 samples");
    v.finite(section, "offset", offset);
    v.range(section, "gain_error", gain_error, -0.5, 0.5);
    v.positive(section, "range", range);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("sample_rate", &LoadCellConfig::sample_rate, "Hz",
      "conversions per second (HX711: 10 or 80)");
    v("noise_sd", &LoadCellConfig::noise_sd, "N", "white noise standard deviation per sample");
    v("resolution", &LoadCellConfig::resolution, "N", "quantisation step of the reported force");
    v("delay", &LoadCellConfig::delay, "s", "transport delay data-ready -> controller");
    v("offset", &LoadCellConfig::offset, "N", "zero offset (tare error)");
    v("gain_error", &LoadCellConfig::gain_error, "-", "relative scale error");
    v("range", &LoadCellConfig::range, "N", "reported values saturate at +-range");
  }
};

/// Load-cell state. Each conversion averages the true tension over its period (the HX711
/// integrates), adds noise and offset, quantises, and is stamped at its data-ready instant.
/// @ingroup sim
class LoadCell {
 public:
  LoadCell() = default;
  /// Uses `cfg`; the noise sequence starts from `seed`.
  LoadCell(const LoadCellConfig& cfg, std::uint64_t seed) noexcept : cfg_(cfg), seed_(seed) {
    reset();
  }
  /// No conversion yet, the noise sequence restarted; the first is ready at 1 / rate.
  void reset() noexcept {
    line_.reset();
    rng_.reseed(seed_);
    k_ = 1;
    sum_ = 0.0;
    n_ = 0;
  }
  /// Integrates the true tension `force` [N] over the physics step ending at `t`; completes a
  /// conversion at each `k / rate`. @rt_safe
  void update(double t, double dt, double force) noexcept {
    sum_ += force;
    ++n_;
    const double due = static_cast<double>(k_) / cfg_.sample_rate;
    if (t + 0.5 * dt < due) return;
    ++k_;
    const double mean = n_ > 0 ? sum_ / static_cast<double>(n_) : force;
    sum_ = 0.0;
    n_ = 0;
    const double noise = cfg_.noise_sd * rng_.normal();  // drawn even when frozen: same sequence
    if (frozen_) return;
    double x = mean * (1.0 + cfg_.gain_error) + cfg_.offset + noise;
    if (cfg_.resolution > 0.0) x = std::round(x / cfg_.resolution) * cfg_.resolution;
    x = x > cfg_.range ? cfg_.range : (x < -cfg_.range ? -cfg_.range : x);
    line_.push(SensorSample{t, x, 0.0});
  }
  /// The conversion visible at time `t`; false before the first. @rt_safe
  bool read(double t, SensorSample& out) const noexcept {
    return line_.newest_before(t - cfg_.delay + 1e-12, out);
  }
  /// Stops publishing conversions (stale data). @rt_safe
  void freeze(bool on) noexcept { frozen_ = on; }
  /// True while frozen.
  bool frozen() const noexcept { return frozen_; }
  const LoadCellConfig& config() const noexcept { return cfg_; }  ///< parameters

 private:
  LoadCellConfig cfg_{};
  std::uint64_t seed_ = 1;
  NoiseRng rng_{};
  DelayLine line_{};
  std::int64_t k_ = 1;
  double sum_ = 0.0;
  std::int64_t n_ = 0;
  bool frozen_ = false;
};

}  // namespace dualmotor::sim
