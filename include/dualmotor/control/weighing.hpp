// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Patient weighing from the load cell in Transfer mode (the mass the fall brake law needs).

#include <cmath>

#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// Configuration of Weighing.
template <typename S = double>
struct WeighingConfig {
  S still_speed = S(0.01);  ///< |v0| below which the output counts as still [m/s]
  S settle_time = S(0.5);   ///< stillness needed before samples are averaged [s]
  int min_samples = 8;      ///< new load-cell samples needed for a valid estimate [-]
  S max_sd = S(10);         ///< sample standard deviation above which the average is not valid
                            ///< (the patient is moving in the harness) [N]
  S tare_mass = S(0);       ///< mass of strap/harness/spreader bar hanging below the load cell,
                            ///< subtracted from the result [kg]
  S g = kGravity<S>;        ///< gravitational acceleration [m/s^2] (use the actuator's g)

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "still_speed", still_speed);
    v.non_negative(section, "settle_time", settle_time);
    v.range(section, "min_samples", min_samples, 2.0, 1e6);
    v.positive(section, "max_sd", max_sd);
    v.non_negative(section, "tare_mass", tare_mass);
    v.range(section, "g", g, 0.0, 100.0, true, false);
  }
  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v;
    validate(v, "weighing");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("still_speed", &WeighingConfig::still_speed, "m/s",
      "|v0| below which the output counts as still");
    v("settle_time", &WeighingConfig::settle_time, "s",
      "stillness needed before samples are averaged");
    v("min_samples", &WeighingConfig::min_samples, "-",
      "new load-cell samples needed for a valid estimate");
    v("max_sd", &WeighingConfig::max_sd, "N",
      "sample standard deviation above which the average is not valid (the patient is moving in "
      "the harness)");
    v("tare_mass", &WeighingConfig::tare_mass, "kg",
      "mass of strap/harness/spreader bar hanging below the load cell, subtracted from the result");
    v("g", &WeighingConfig::g, "m/s^2", "gravitational acceleration (use the actuator's g)");
  }
};

/// Result of Weighing after a period.
template <typename S = double>
struct WeighingResult {
  bool valid = false;   ///< enough still, consistent samples averaged
  S mass = S(0);        ///< `F_avg / g - tare_mass` [kg] (meaningful when valid)
  S force_mean = S(0);  ///< mean of the averaged samples [N]
  S force_sd = S(0);    ///< sample standard deviation of them [N]
  int samples = 0;      ///< samples in the average [-]
  S still_time = S(0);  ///< how long the output has been still [s]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("valid", &WeighingResult::valid, "-", "enough still, consistent samples averaged");
    v("mass", &WeighingResult::mass, "kg", "`F_avg / g - tare_mass` (meaningful when valid)");
    v("force_mean", &WeighingResult::force_mean, "N", "mean of the averaged samples");
    v("force_sd", &WeighingResult::force_sd, "N", "sample standard deviation of them");
    v("samples", &WeighingResult::samples, "-", "samples in the average");
    v("still_time", &WeighingResult::still_time, "s", "how long the output has been still");
  }
};

/// Weighs the patient: averages the NEW load-cell samples taken while the output has been still
/// (|v0| < still_speed) for settle_time. Motion (or a non-finite speed) clears the average and
/// the validity; NaN/inf force samples are rejected (not averaged, counted in rejected()).
/// The estimate is valid with at least min_samples samples and a standard deviation <= max_sd;
/// an average of min_samples or more with a larger spread is discarded and restarted.
/// Mass = mean force / g - tare_mass; nothing else is subtracted (the strap's own weight below
/// the load cell is part of the tare).
/// Running mean and variance by Welford's update (numerically stable, float-safe).
template <typename S = double>
class Weighing {
 public:
  /// Uses the default configuration.
  Weighing() noexcept = default;
  /// Uses `cfg` (should validate).
  explicit Weighing(const WeighingConfig<S>& cfg) noexcept : cfg_(cfg) {}
  /// Clears the average and the stillness timer.
  void reset() noexcept {
    res_ = WeighingResult<S>{};
    mean_ = S(0);
    m2_ = S(0);
    shift_ = S(0);
  }
  /// One period: output speed `v0` [m/s], load-cell value `force` [N], `force_new` true when
  /// the value was sampled since the previous period, period `dt` [s]. @rt_safe
  const WeighingResult<S>& step(S v0, S force, bool force_new, S dt) noexcept {
    const bool still = is_finite(v0) && std::abs(v0) < cfg_.still_speed;
    if (!still) {
      reset();
      return res_;
    }
    if (is_finite(dt) && dt > S(0)) res_.still_time += dt;
    if (res_.still_time < cfg_.settle_time || !force_new) return res_;
    if (!is_finite(force)) {
      ++rejected_;
      return res_;
    }
    // Welford in the scalar type. In float (less than double precision) the samples are taken
    // relative to the average's first sample (shifted data): the running mean then holds the
    // deviation from it, of the size of the spread (a few N) rather than of the weight
    // (~700 N), so its rounding error is relative to the spread and does not grow with the
    // level; m2 is unaffected by a shift. Double keeps no shift (bit-identical results).
    if (kShifted && res_.samples == 0) shift_ = force;
    const S x = force - shift_;
    ++res_.samples;
    const S n = static_cast<S>(res_.samples);
    const S d = x - mean_;
    mean_ += d / n;
    m2_ += d * (x - mean_);
    res_.force_mean = kShifted ? shift_ + mean_ : mean_;
    const S var = res_.samples > 1 ? m2_ / (n - S(1)) : S(0);
    res_.force_sd = std::sqrt(var);
    res_.mass = res_.force_mean / cfg_.g - cfg_.tare_mass;
    res_.valid = res_.samples >= cfg_.min_samples && res_.force_sd <= cfg_.max_sd;
    if (res_.samples >= cfg_.min_samples && !res_.valid) {
      // Inconsistent (the patient moves in the harness): start a new average, keep stillness.
      ++restarts_;
      res_.samples = 0;
      mean_ = S(0);
      m2_ = S(0);
    }
    return res_;
  }
  /// The latest result.
  const WeighingResult<S>& result() const noexcept { return res_; }
  /// Non-finite samples rejected since construction [-].
  int rejected() const noexcept { return rejected_; }
  /// Averages discarded for too large a spread since construction [-].
  int restarts() const noexcept { return restarts_; }
  /// The configuration.
  const WeighingConfig<S>& config() const noexcept { return cfg_; }

 private:
  WeighingConfig<S> cfg_{};
  WeighingResult<S> res_{};
  static constexpr bool kShifted = sizeof(S) < sizeof(double);  // see step()
  S mean_ = S(0);                                               // mean of force - shift_ [N]
  S m2_ = S(0);                                                 // sum of squared deviations [N^2]
  S shift_ = S(0);  // origin of the average (its first sample; 0 in double) [N]
  int rejected_ = 0;
  int restarts_ = 0;
};

}  // namespace dualmotor
