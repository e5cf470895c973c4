// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// PID controller with feedforward, filtered derivative on the measurement, output limits,
/// configurable anti-windup and bumpless enable / mode transfer (docs/control_blocks.md).

#include <cmath>
#include <cstdint>
#include <limits>

#include "dualmotor/control/filters.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// How the integrator is kept from winding up while the output saturates.
/// @ingroup control
enum class AntiWindup : std::uint8_t {
  kNone = 0,             ///< integrate always (for comparison only; the integrator winds up)
  kClamping = 1,         ///< conditional integration: hold the integrator while the unlimited
                         ///< output is beyond a limit and the error pushes further out
  kBackCalculation = 2,  ///< feed `kb (u_limited - u)` back into the integrator
};

/// Parameters of Pid. Units are those of the loop: `e` = set-point - measurement, `u` = output.
/// @ingroup control
template <typename S = double>
struct PidConfig {
  S kp = S(1);                           ///< proportional gain [u/e]
  S ki = S(0);                           ///< integral gain [u/(e s)]
  S kd = S(0);                           ///< derivative gain, on the measurement [u s/e]
  S derivative_time_constant = S(0.01);  ///< derivative filter tau [s], 0 = unfiltered
  S output_min = S(-1);                  ///< lower output limit [u]
  S output_max = S(1);                   ///< upper output limit [u], > output_min
  AntiWindup anti_windup = AntiWindup::kBackCalculation;  ///< anti-windup scheme
  S kb = S(10);  ///< back-calculation gain [1/s], > 0 when used (typ. ki/kp to 10 ki/kp)

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.non_negative(section, "kp", kp);
    v.non_negative(section, "ki", ki);
    v.non_negative(section, "kd", kd);
    v.non_negative(section, "derivative_time_constant", derivative_time_constant,
                   "0 means unfiltered");
    v.range(section, "output_min", output_min, -1e7, 1e7);
    v.range(section, "output_max", output_max, output_min, 1e7, true, false,
            "must be finite and > output_min");
    if (anti_windup == AntiWindup::kBackCalculation) {
      v.positive(section, "kb", kb, "required by back-calculation anti-windup");
    } else {
      v.non_negative(section, "kb", kb);
    }
    const auto aw = static_cast<int>(anti_windup);
    v.range(section, "anti_windup", aw, 0.0, 2.0, false, false,
            "0 = none, 1 = clamping, 2 = back-calculation");
  }
  /// Every invalid field, section "pid".
  Validation validate() const noexcept {
    Validation v;
    validate(v, "pid");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("kp", &PidConfig::kp, "u/e", "proportional gain");
    v("ki", &PidConfig::ki, "u/(e s)", "integral gain");
    v("kd", &PidConfig::kd, "u s/e", "derivative gain, on the measurement");
    v("derivative_time_constant", &PidConfig::derivative_time_constant, "s",
      "derivative filter tau, 0 = unfiltered");
    v("output_min", &PidConfig::output_min, "u", "lower output limit");
    v("output_max", &PidConfig::output_max, "u", "upper output limit, > output_min");
    v("anti_windup", &PidConfig::anti_windup, "-", "anti-windup scheme");
    v("kb", &PidConfig::kb, "1/s", "back-calculation gain, > 0 when used (typ. ki/kp to 10 ki/kp)");
  }
};

/// Result of one Pid step (terms for logging).
/// @ingroup control
template <typename S = double>
struct PidOutput {
  S output = S(0);              ///< limited output `clamp(ff + p + i + d)` [u]
  S p = S(0);                   ///< proportional term `kp e` [u]
  S i = S(0);                   ///< integrator state after the step [u]
  S d = S(0);                   ///< derivative term `-kd dy/dt` (filtered) [u]
  bool saturated = false;       ///< the output was limited this step
  bool input_rejected = false;  ///< non-finite input, dt <= 0 or overflow: state held and the
                                ///< previous output returned

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("output", &PidOutput::output, "u", "limited output `clamp(ff + p + i + d)`");
    v("p", &PidOutput::p, "u", "proportional term `kp e`");
    v("i", &PidOutput::i, "u", "integrator state after the step");
    v("d", &PidOutput::d, "u", "derivative term `-kd dy/dt` (filtered)");
    v("saturated", &PidOutput::saturated, "-", "the output was limited this step");
    v("input_rejected", &PidOutput::input_rejected, "-",
      "non-finite input, dt <= 0 or overflow: state held and the previous output returned");
  }
};

/// PID with feedforward:
///
///     e = r - y,   u = ff + kp e + I + D,   D = -kd s/(tau s + 1) y,   out = clamp(u)
///
/// - Integrator: backward Euler `I += ki e dt`, then the anti-windup scheme; with kClamping or
///   kBackCalculation `I` is also kept within [output_min, output_max] whenever the output
///   saturates (an unsaturated output may carry any I). Back-calculation is
///   integrated exactly over the step, `I += (1 - exp(-kb dt)) (clamp(u) - u)`, so any kb dt is
///   stable.
/// - Derivative on the measurement (a set-point step causes no kick), filtered by Derivative
///   (exact for piecewise-linear y, stable at any dt).
/// - Bumpless: `enable(u0)` / `reset_to(u0, y0)` make the next output equal `u0` (exactly, up to
///   round-off, when u0 is within the limits) by setting `I = u0 - ff - P - D` on that step;
///   further steps continue smoothly.
/// - Bad input: a non-finite set-point, measurement, feedforward or dt, `dt <= 0`, or an
///   overflow, leaves the state untouched and returns the previous (finite, limited) output
///   with `input_rejected` set; the next valid step continues from the held state.
/// @ingroup control
template <typename S = double>
class Pid {
 public:
  using Config = PidConfig<S>;  ///< parameter struct

  /// Controller with parameters `cfg` (should pass `cfg.validate()`), reset.
  explicit Pid(const Config& cfg = Config{}) noexcept : cfg_(cfg), deriv_(deriv_config(cfg)) {
    reset();
  }

  /// Clears the integrator and the derivative filter; the output restarts from `ff + kp e`.
  /// @rt_safe
  void reset() noexcept {
    integral_ = S(0);
    deriv_.reset();
    pending_ = false;
    last_ = PidOutput<S>{};
    last_.output = clamp(S(0), cfg_.output_min, cfg_.output_max);
  }
  /// Bumpless start from an externally produced output `current_output` [u]: the next step
  /// returns it; the derivative is primed by that step's measurement (no kick). @rt_safe
  void enable(S current_output) noexcept {
    deriv_.reset();
    arm(current_output);
  }
  /// Mode transfer: the next step returns `output` [u]; the derivative filter starts from
  /// `measurement` at rest. @rt_safe
  void reset_to(S output, S measurement) noexcept {
    deriv_.reset(measurement, S(0));
    arm(output);
  }

  /// One control period of `dt` [s]: set-point `setpoint`, measurement `measurement`,
  /// feedforward `feedforward` [u]. @rt_safe
  PidOutput<S> step(S setpoint, S measurement, S feedforward, S dt) noexcept {
    if (!is_finite(setpoint) || !is_finite(measurement) || !is_finite(feedforward) ||
        !is_finite(dt) || !(dt > S(0))) {
      return rejected();
    }
    const Derivative<S> deriv_saved = deriv_;
    const S e = setpoint - measurement;
    const S p = cfg_.kp * e;
    const S d = -cfg_.kd * deriv_.step(measurement, dt);
    S i = integral_;
    S u = S(0);
    const bool bounded = cfg_.anti_windup != AntiWindup::kNone;
    if (pending_) {
      i = target_ - feedforward - p - d;
    } else {
      const S i_c = integral_ + cfg_.ki * e * dt;
      const S u_c = feedforward + p + i_c + d;
      switch (cfg_.anti_windup) {
        case AntiWindup::kClamping: {
          const bool out_high = u_c > cfg_.output_max && cfg_.ki * e > S(0);
          const bool out_low = u_c < cfg_.output_min && cfg_.ki * e < S(0);
          i = (out_high || out_low) ? integral_ : i_c;
          break;
        }
        case AntiWindup::kBackCalculation: {
          if (dt != bc_dt_) {
            bc_dt_ = dt;
            bc_factor_ = -std::expm1(-cfg_.kb * dt);
          }
          i = i_c + bc_factor_ * (clamp(u_c, cfg_.output_min, cfg_.output_max) - u_c);
          break;
        }
        case AntiWindup::kNone:
        default:
          i = i_c;
          break;
      }
    }
    u = feedforward + p + i + d;
    // While the output saturates, the integrator itself stays within the output limits (an
    // unsaturated output may need I outside them, e.g. right after a bumpless transfer with a
    // large P term: that is not windup, and clamping it would cause the bump).
    if (bounded && (u > cfg_.output_max || u < cfg_.output_min)) {
      i = clamp(i, cfg_.output_min, cfg_.output_max);
      u = feedforward + p + i + d;
    }
    if (!is_finite(p) || !is_finite(d) || !is_finite(i) || !is_finite(u)) {
      deriv_ = deriv_saved;  // overflow: keep the state as it was
      return rejected();
    }
    integral_ = i;
    pending_ = false;
    PidOutput<S> out;
    out.output = clamp(u, cfg_.output_min, cfg_.output_max);
    out.p = p;
    out.i = i;
    out.d = d;
    out.saturated = out.output != u;
    out.input_rejected = false;
    last_ = out;
    return out;
  }

  /// Integrator state I [u].
  S integral() const noexcept { return integral_; }
  /// The last accepted step's result.
  const PidOutput<S>& last() const noexcept { return last_; }
  /// Parameters.
  const Config& config() const noexcept { return cfg_; }

 private:
  static DerivativeConfig<S> deriv_config(const Config& c) noexcept {
    DerivativeConfig<S> d;
    d.time_constant = c.derivative_time_constant;
    return d;
  }
  void arm(S output) noexcept {
    if (is_finite(output)) {
      target_ = output;
      pending_ = true;
    }
  }
  PidOutput<S> rejected() const noexcept {
    PidOutput<S> out = last_;
    out.input_rejected = true;
    return out;
  }

  Config cfg_;
  Derivative<S> deriv_;
  S integral_ = S(0);
  S target_ = S(0);
  bool pending_ = false;
  S bc_dt_ = S(-1);
  S bc_factor_ = S(0);
  PidOutput<S> last_{};
};

}  // namespace dualmotor
