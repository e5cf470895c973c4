// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Discrete filters, exactly discretised and stable for any time step: first- and second-order
/// low-pass, first-order high-pass and a filtered derivative (docs/control_blocks.md).
///
/// Every filter takes its own `dt` [s] on each step (variable rates allowed) and caches the
/// coefficients of the last `dt`, so a constant rate costs no `exp`/`cos` per step. A step with
/// a non-finite input, a non-finite `dt` or `dt <= 0` leaves the state unchanged, returns the
/// held output and sets `rejected()`.

#include <cmath>

#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

/// @defgroup control Control blocks
/// Filters, PID and the assistance force controllers.

namespace dualmotor {

/// 2 pi.
template <typename S>
inline constexpr S kTwoPi = S(6.283185307179586476925);

/// Parameters of LowPass1 and HighPass1.
/// @ingroup control
template <typename S = double>
struct FirstOrderConfig {
  S cutoff = S(10);  ///< cut-off frequency fc [Hz], > 0; time constant 1/(2 pi fc)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("cutoff", &FirstOrderConfig::cutoff, "Hz",
      "cut-off frequency fc, > 0; time constant 1/(2 pi fc)");
  }

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "cutoff", cutoff);
  }
  /// Every invalid field, section "filter".
  Validation validate() const noexcept {
    Validation v;
    validate(v, "filter");
    return v;
  }
};

/// First-order low-pass `1 / (tau s + 1)`, `tau = 1 / (2 pi fc)`, discretised exactly for an
/// input held over the step (zero-order hold):
///
///     y_k = y_{k-1} + alpha (x_k - y_{k-1}),   alpha = 1 - exp(-dt / tau)
///
/// The step response at the sample instants is exactly `1 - exp(-t / tau)`, for any dt (also
/// dt > tau). DC gain 1. Stable for every dt > 0 (0 < alpha < 1).
/// @ingroup control
template <typename S = double>
class LowPass1 {
 public:
  using Config = FirstOrderConfig<S>;  ///< parameter struct

  /// Filter with parameters `cfg` (should pass `cfg.validate()`), output 0.
  explicit LowPass1(const Config& cfg = Config{}) noexcept : cfg_(cfg) {}

  /// Sets the output (and state) to `value`. @rt_safe
  void reset(S value = S(0)) noexcept {
    y_ = value;
    rejected_ = false;
  }
  /// Advances by `dt` [s] with input `x` held over the step; returns the new output. @rt_safe
  S step(S x, S dt) noexcept {
    if (!is_finite(x) || !is_finite(dt) || !(dt > S(0))) {
      rejected_ = true;
      return y_;
    }
    rejected_ = false;
    if (dt != dt_) {
      dt_ = dt;
      alpha_ = -std::expm1(-kTwoPi<S> * cfg_.cutoff * dt);
    }
    y_ += alpha_ * (x - y_);
    return y_;
  }
  /// Current output.
  S value() const noexcept { return y_; }
  /// True when the last step's input or dt was rejected (state held).
  bool rejected() const noexcept { return rejected_; }
  /// Time constant `1 / (2 pi fc)` [s].
  S time_constant() const noexcept { return S(1) / (kTwoPi<S> * cfg_.cutoff); }
  /// Parameters.
  const Config& config() const noexcept { return cfg_; }

 private:
  Config cfg_;
  S y_ = S(0);
  S dt_ = S(-1);
  S alpha_ = S(0);
  bool rejected_ = false;
};

/// Parameters of Derivative.
/// @ingroup control
template <typename S = double>
struct DerivativeConfig {
  S time_constant = S(0.01);  ///< filter time constant tau [s], >= 0 (0 = backward difference)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("time_constant", &DerivativeConfig::time_constant, "s",
      "filter time constant tau, >= 0 (0 = backward difference)");
  }

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.non_negative(section, "time_constant", time_constant, "0 means unfiltered");
  }
  /// Every invalid field, section "derivative".
  Validation validate() const noexcept {
    Validation v;
    validate(v, "derivative");
    return v;
  }
};

/// Filtered derivative `s / (tau s + 1)`, discretised exactly for an input that is linear
/// between samples (first-order hold, the natural assumption for a derivative):
///
///     y_k = beta y_{k-1} + (1 - beta) (x_k - x_{k-1}) / dt,   beta = exp(-dt / tau)
///
/// The response to a ramp `c t` at the sample instants is exactly `c (1 - exp(-t / tau))`, so
/// the output converges to the slope at any dt. Stable for every dt > 0 (0 <= beta < 1).
/// The first step after `reset()` only records the input (output 0): no start-up kick.
/// @ingroup control
template <typename S = double>
class Derivative {
 public:
  using Config = DerivativeConfig<S>;  ///< parameter struct

  /// Filter with parameters `cfg`, not yet primed.
  explicit Derivative(const Config& cfg = Config{}) noexcept : cfg_(cfg) {}

  /// Forgets the previous input; the next step primes the filter and returns 0. @rt_safe
  void reset() noexcept {
    primed_ = false;
    y_ = S(0);
    rejected_ = false;
  }
  /// Primes the filter with a previous input `x_prev` and output `y` (bumpless). @rt_safe
  void reset(S x_prev, S y = S(0)) noexcept {
    x_prev_ = x_prev;
    y_ = y;
    primed_ = is_finite(x_prev) && is_finite(y);
    if (!primed_) y_ = S(0);
    rejected_ = false;
  }
  /// Advances by `dt` [s] to the new sample `x`; returns the filtered derivative [x/s].
  /// @rt_safe
  S step(S x, S dt) noexcept {
    if (!is_finite(x) || !is_finite(dt) || !(dt > S(0))) {
      rejected_ = true;
      return y_;
    }
    rejected_ = false;
    if (!primed_) {
      primed_ = true;
      x_prev_ = x;
      y_ = S(0);
      return y_;
    }
    if (dt != dt_) {
      dt_ = dt;
      if (cfg_.time_constant > S(0)) {
        const S r = dt / cfg_.time_constant;
        beta_ = std::exp(-r);
        gain_ = -std::expm1(-r) / dt;  // (1 - beta) / dt
      } else {
        beta_ = S(0);
        gain_ = S(1) / dt;
      }
    }
    y_ = beta_ * y_ + gain_ * (x - x_prev_);
    x_prev_ = x;
    return y_;
  }
  /// Current output [x/s].
  S value() const noexcept { return y_; }
  /// True once a sample has been recorded since reset().
  bool primed() const noexcept { return primed_; }
  /// True when the last step's input or dt was rejected (state held).
  bool rejected() const noexcept { return rejected_; }
  /// Parameters.
  const Config& config() const noexcept { return cfg_; }

 private:
  Config cfg_;
  S x_prev_ = S(0);
  S y_ = S(0);
  S dt_ = S(-1);
  S beta_ = S(0);
  S gain_ = S(0);
  bool primed_ = false;
  bool rejected_ = false;
};

/// First-order high-pass `tau s / (tau s + 1)`, `tau = 1 / (2 pi fc)`: `tau` times the
/// Derivative, with the same exact first-order-hold (ramp-invariant) discretisation
///
///     y_k = beta y_{k-1} + (1 - beta) (tau / dt) (x_k - x_{k-1}),   beta = exp(-dt / tau)
///
/// (a zero-order-hold `x_k - lowpass_k` would put a one-sample phase error into the difference
/// and miss -3 dB at fc by a first-order amount). Exact at the sample instants for inputs that
/// are linear between samples; stable for every dt > 0. Starts at rest with input 0.
/// @ingroup control
template <typename S = double>
class HighPass1 {
 public:
  using Config = FirstOrderConfig<S>;  ///< parameter struct

  /// Filter with parameters `cfg` (should pass `cfg.validate()`), at rest with input 0.
  explicit HighPass1(const Config& cfg = Config{}) noexcept
      : cfg_(cfg), d_(derivative_config(cfg)) {
    d_.reset(S(0));
  }

  /// At rest with previous input `input` (output 0 while the input stays there). @rt_safe
  void reset(S input = S(0)) noexcept { d_.reset(input); }
  /// Advances by `dt` [s] to the new sample `x`; returns the new output. @rt_safe
  S step(S x, S dt) noexcept { return tau_ * d_.step(x, dt); }
  /// Current output.
  S value() const noexcept { return tau_ * d_.value(); }
  /// True when the last step's input or dt was rejected (state held).
  bool rejected() const noexcept { return d_.rejected(); }
  /// Parameters.
  const Config& config() const noexcept { return cfg_; }

 private:
  static DerivativeConfig<S> derivative_config(const Config& c) noexcept {
    DerivativeConfig<S> d;
    d.time_constant = S(1) / (kTwoPi<S> * c.cutoff);
    return d;
  }
  Config cfg_;
  Derivative<S> d_;
  S tau_ = S(1) / (kTwoPi<S> * cfg_.cutoff);
};

/// Parameters of LowPass2.
/// @ingroup control
template <typename S = double>
struct SecondOrderConfig {
  S cutoff = S(10);                       ///< natural frequency fc [Hz], > 0
  S damping = S(0.70710678118654752440);  ///< damping ratio zeta (0, 10]; 1/sqrt(2) = Butterworth

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("cutoff", &SecondOrderConfig::cutoff, "Hz", "natural frequency fc, > 0");
    v("damping", &SecondOrderConfig::damping, "-",
      "damping ratio zeta (0, 10]; 1/sqrt(2) = Butterworth");
  }

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "cutoff", cutoff);
    v.range(section, "damping", damping, 0.0, 10.0, true, false);
  }
  /// Every invalid field, section "filter".
  Validation validate() const noexcept {
    Validation v;
    validate(v, "filter");
    return v;
  }
  /// Appends an issue when `cutoff` is not below the Nyquist frequency `1 / (2 dt)` of the
  /// rate `dt` [s]: the filter stays exact and stable there, but a discrete filter cannot
  /// shape frequencies above Nyquist (LowPass2::above_nyquist()).
  void validate_rate(Validation& v, const char* section, S dt) const noexcept {
    v.range(section, "cutoff", cutoff, S(0), S(0.5) / dt, true, true,
            "must be below the Nyquist frequency 1/(2 dt)");
  }
};

/// Second-order low-pass `w^2 / (s^2 + 2 zeta w s + w^2)`, `w = 2 pi fc`, discretised exactly
/// for an input held over the step (zero-order hold) with the 2x2 matrix exponential:
///
///     q = (y, y'/w),   q_k = Phi q_{k-1} + Gamma x_k,   Phi = e^{A dt},
///     Gamma = (I - Phi) (1, 0)^T   (DC gain 1)
///
/// `Phi` is computed in double precision, from a Taylor series when `||A|| dt < 0.1` and in
/// closed form otherwise (under-, critically and over-damped cases, without overflow). The
/// step response at the sample instants equals the continuous one exactly, and the filter is
/// stable for every dt > 0 (the eigenvalues of Phi are e^{p dt}, |.| < 1). No pre-warping, no
/// clamping: when fc >= 1/(2 dt) the filter remains exact for held inputs and tends to a
/// one-step pass-through; `above_nyquist()` reports it (and
/// SecondOrderConfig::validate_rate() names it).
/// @ingroup control
template <typename S = double>
class LowPass2 {
 public:
  using Config = SecondOrderConfig<S>;  ///< parameter struct

  /// Filter with parameters `cfg` (should pass `cfg.validate()`), at rest at 0.
  explicit LowPass2(const Config& cfg = Config{}) noexcept : cfg_(cfg) {}

  /// Sets the output to `value` at rest (zero derivative). @rt_safe
  void reset(S value = S(0)) noexcept {
    y_ = value;
    u_ = S(0);
    rejected_ = false;
  }
  /// Advances by `dt` [s] with input `x` held over the step; returns the new output. @rt_safe
  S step(S x, S dt) noexcept {
    if (!is_finite(x) || !is_finite(dt) || !(dt > S(0))) {
      rejected_ = true;
      return y_;
    }
    rejected_ = false;
    if (dt != dt_) update_coefficients(dt);
    const S y = p00_ * y_ + p01_ * u_ + g0_ * x;
    const S u = p10_ * y_ + p11_ * u_ + g1_ * x;
    y_ = y;
    u_ = u;
    return y_;
  }
  /// Current output.
  S value() const noexcept { return y_; }
  /// Current output rate dy/dt [x/s].
  S rate() const noexcept { return u_ * kTwoPi<S> * cfg_.cutoff; }
  /// True when fc >= 1/(2 dt) for the last dt used.
  bool above_nyquist() const noexcept { return above_nyquist_; }
  /// True when the last step's input or dt was rejected (state held).
  bool rejected() const noexcept { return rejected_; }
  /// Parameters.
  const Config& config() const noexcept { return cfg_; }

 private:
  void update_coefficients(S dt_s) noexcept {
    dt_ = dt_s;
    const double T = static_cast<double>(dt_s);
    const double w = 6.283185307179586476925 * static_cast<double>(cfg_.cutoff);
    const double z = static_cast<double>(cfg_.damping);
    above_nyquist_ = static_cast<double>(cfg_.cutoff) * T >= 0.5;
    // Scaled state q = (y, y'/w): A = w [[0, 1], [-1, -2 z]], B = w (0, 1).
    double P[2][2];
    double G0, G1;
    const double norm = w * T * (z > 0.5 ? 2.0 * z : 1.0);
    if (norm < 0.1) {
      // Taylor series of the augmented exponential: Phi = sum (AT)^k/k!,
      // Gamma = sum A^k T^(k+1)/(k+1)! B; 14 terms reach round-off for ||AT|| < 0.1.
      const double a[2][2] = {{0.0, w * T}, {-w * T, -2.0 * z * w * T}};
      double term[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
      double psi[2][2] = {{1.0, 0.0}, {0.0, 1.0}};  // sum (AT)^k/(k+1)!
      P[0][0] = 1.0;
      P[0][1] = 0.0;
      P[1][0] = 0.0;
      P[1][1] = 1.0;
      for (int k = 1; k <= 14; ++k) {
        double t2[2][2];
        for (int i = 0; i < 2; ++i) {
          for (int j = 0; j < 2; ++j) {
            t2[i][j] = (term[i][0] * a[0][j] + term[i][1] * a[1][j]) / k;
          }
        }
        for (int i = 0; i < 2; ++i) {
          for (int j = 0; j < 2; ++j) {
            term[i][j] = t2[i][j];
            P[i][j] += term[i][j];
            psi[i][j] += term[i][j] / (k + 1);
          }
        }
      }
      // Gamma = psi T B, B = (0, w).
      G0 = psi[0][1] * T * w;
      G1 = psi[1][1] * T * w;
    } else {
      // e^{AT} = e^{aT} [C I + S (A - aI)], a = -z w, (A - aI)^2 = (z^2 - 1) w^2 I.
      const double a = -z * w;
      double Ce, Se;  // e^{aT} C and e^{aT} S
      if (z < 1.0) {
        const double s = w * std::sqrt(1.0 - z * z);
        const double e = std::exp(a * T);
        Ce = e * std::cos(s * T);
        Se = e * std::sin(s * T) / s;
      } else {
        const double s = w * std::sqrt(z * z - 1.0);
        const double x = s * T;
        if (x < 1e-4) {
          const double e = std::exp(a * T);
          Ce = e * (1.0 + 0.5 * x * x);
          Se = e * T * (1.0 + x * x / 6.0);
        } else if (x < 20.0) {
          const double e = std::exp(a * T);
          Ce = e * std::cosh(x);
          Se = e * std::sinh(x) / s;
        } else {  // exponentials of the two real eigenvalues, no overflow
          const double e1 = std::exp((a + s) * T);
          const double e2 = std::exp((a - s) * T);
          Ce = 0.5 * (e1 + e2);
          Se = 0.5 * (e1 - e2) / s;
        }
      }
      // Unscaled Phi: [[Ce + z w Se, Se], [-w^2 Se, Ce - z w Se]]; scaled by diag(1, 1/w).
      P[0][0] = Ce + z * w * Se;
      P[0][1] = Se * w;
      P[1][0] = -w * Se;
      P[1][1] = Ce - z * w * Se;
      G0 = 1.0 - P[0][0];
      G1 = -P[1][0];
    }
    p00_ = static_cast<S>(P[0][0]);
    p01_ = static_cast<S>(P[0][1]);
    p10_ = static_cast<S>(P[1][0]);
    p11_ = static_cast<S>(P[1][1]);
    g0_ = static_cast<S>(G0);
    g1_ = static_cast<S>(G1);
  }

  Config cfg_;
  S y_ = S(0);
  S u_ = S(0);  // y' / w
  S dt_ = S(-1);
  S p00_ = S(1), p01_ = S(0), p10_ = S(0), p11_ = S(1), g0_ = S(0), g1_ = S(0);
  bool above_nyquist_ = false;
  bool rejected_ = false;
};

}  // namespace dualmotor
