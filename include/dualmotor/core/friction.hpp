// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Friction models at a motor shaft: the paper's tanh model, Coulomb + viscous, Stribeck and
/// the dynamic LuGre model, plus a least-squares fit of the paper's model.
///
/// Common conventions (docs/friction.md):
/// - speed `w` [rad/s] at the motor shaft, signed like the motor (positive lifts);
/// - the returned torque [N m] is the friction torque *magnitude signed with the motion*: it has
///   the sign of `w` and opposes the motion, so `tau * w >= 0` (a compensator adds it to the
///   motor command, a plant subtracts it from the motor torque);
/// - `load` [N] is the force that loads the gear mesh (the paper uses the desired strap force
///   F_d); only its magnitude `|load|` matters, so a slack strap or a sign error cannot make a
///   model produce energy;
/// - every static model has `S torque(S w, S load) const noexcept` and
///   `S max_torque(S load_max, S w_max) const noexcept`, the bound
///   `|torque(w, load)| <= max_torque(load_max, w_max)` for `|w| <= w_max`, `|load| <= load_max`.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <cstddef>

#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

namespace detail {
/// Stribeck level `Fc + (Fs - Fc) exp(-(|w|/ws)^delta)`, shared by Stribeck and LuGre.
template <typename S>
inline S stribeck_level(S Fc, S Fs, S ws, S delta, S w) noexcept {
  const S u = std::abs(w) / ws;
  const S e = delta == S(2) ? u * u : std::pow(u, delta);
  return Fc + (Fs - Fc) * std::exp(-e);
}
}  // namespace detail

/// The paper's friction model (paper eq. (friction), with the speed scale made explicit):
///
///     tau_f = (b |w| + c + d |F|) tanh(w / w_s)
///
/// Odd in `w`, zero at `w = 0`, dissipative when b, c, d >= 0, monotone non-decreasing in `|F|`.
/// Bound: `|tau_f| <= b w_max + c + d F_max`. The paper writes `tanh(w2)`, i.e. `w_s = 1 rad/s`.
/// @see paper eq. (friction)
/// @ingroup core
template <typename S = double>
struct TanhFriction {
  S b = S(6e-4);  ///< viscous coefficient [N m s/rad]
  S c = S(0.05);  ///< dry friction offset [N m]
  S d = S(2e-4);  ///< dry friction per newton of load (desired force F_d) [N m/N]
  S w_s = S(1);   ///< speed scale of the tanh [rad/s] (paper: 1 rad/s)

  /// Friction torque at speed `w` [rad/s] under load `load` [N]; sign of `w`. @rt_safe
  S torque(S w, S load) const noexcept {
    return (b * std::abs(w) + c + d * std::abs(load)) * std::tanh(w / w_s);
  }
  /// Bound on `|torque|` for `|w| <= w_max` [rad/s] and `|load| <= load_max` [N] [N m].
  S max_torque(S load_max, S w_max) const noexcept {
    return b * std::abs(w_max) + c + d * std::abs(load_max);
  }
  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.non_negative(section, "b", b);
    v.non_negative(section, "c", c);
    v.non_negative(section, "d", d);
    v.positive(section, "w_s", w_s);
  }
  /// Every invalid field, section "tanh_friction".
  Validation validate() const noexcept {
    Validation v;
    validate(v, "tanh_friction");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("b", &TanhFriction::b, "N m s/rad", "viscous coefficient");
    v("c", &TanhFriction::c, "N m", "dry friction offset");
    v("d", &TanhFriction::d, "N m/N", "dry friction per newton of load (desired force F_d)");
    v("w_s", &TanhFriction::w_s, "rad/s", "speed scale of the tanh (paper: 1 rad/s)");
  }
};

/// Coulomb plus viscous friction, `tau = Fc sgn(w) + b w`, where `sgn` is the exact sign
/// (`sign(0) = 0`) when `w_s == 0` and the smooth `tanh(w / w_s)` when `w_s > 0` (for use in
/// compensators, where a discontinuous sign chatters). Ignores the load.
/// Bound: `|tau| <= Fc + b w_max`.
/// @ingroup core
template <typename S = double>
struct CoulombViscous {
  S Fc = S(0.05);  ///< Coulomb torque [N m]
  S b = S(6e-4);   ///< viscous coefficient [N m s/rad]
  S w_s = S(0);    ///< smoothing speed [rad/s]; 0 = exact sign

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("Fc", &CoulombViscous::Fc, "N m", "Coulomb torque");
    v("b", &CoulombViscous::b, "N m s/rad", "viscous coefficient");
    v("w_s", &CoulombViscous::w_s, "rad/s", "smoothing speed; 0 = exact sign");
  }

  /// Friction torque at speed `w` [rad/s]; `load` is unused [N m]. @rt_safe
  S torque(S w, S /*load*/) const noexcept {
    const S s = w_s > S(0) ? std::tanh(w / w_s) : sign(w);
    return Fc * s + b * w;
  }
  /// Bound on `|torque|` for `|w| <= w_max` [N m]; `load_max` is unused.
  S max_torque(S /*load_max*/, S w_max) const noexcept { return Fc + b * std::abs(w_max); }
  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.non_negative(section, "Fc", Fc);
    v.non_negative(section, "b", b);
    v.non_negative(section, "w_s", w_s, "0 means exact sign");
  }
  /// Every invalid field, section "coulomb_viscous".
  Validation validate() const noexcept {
    Validation v;
    validate(v, "coulomb_viscous");
    return v;
  }
};

/// Stribeck friction with an optional load-dependent dry part:
///
///     Fc' = Fc + mu_load |F|,   Fs' = Fs + mu_load |F|
///     tau = (Fc' + (Fs' - Fc') exp(-(|w|/ws)^delta)) sign(w) + b w
///
/// Exact sign (`tau(0) = 0`; at rest a real contact can hold up to Fs', which a static map
/// cannot represent: use LuGre or a stick/slip solver for that). Odd, dissipative, monotone
/// in `|F|`. Bound: `|tau| <= Fs + mu_load F_max + b w_max` (Fs >= Fc is required).
/// @ingroup core
template <typename S = double>
struct Stribeck {
  S Fc = S(0.05);    ///< Coulomb (kinetic) torque at zero load [N m]
  S Fs = S(0.08);    ///< static (breakaway) torque at zero load [N m], >= Fc
  S ws = S(2);       ///< Stribeck speed [rad/s]
  S delta = S(2);    ///< Stribeck exponent [-] (2 = Gaussian, as in LuGre)
  S b = S(6e-4);     ///< viscous coefficient [N m s/rad]
  S mu_load = S(0);  ///< dry torque per newton of load, added to Fc and Fs [N m/N]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("Fc", &Stribeck::Fc, "N m", "Coulomb (kinetic) torque at zero load");
    v("Fs", &Stribeck::Fs, "N m", "static (breakaway) torque at zero load, >= Fc");
    v("ws", &Stribeck::ws, "rad/s", "Stribeck speed");
    v("delta", &Stribeck::delta, "-", "Stribeck exponent (2 = Gaussian, as in LuGre)");
    v("b", &Stribeck::b, "N m s/rad", "viscous coefficient");
    v("mu_load", &Stribeck::mu_load, "N m/N", "dry torque per newton of load, added to Fc and Fs");
  }

  /// Friction torque at speed `w` [rad/s] under load `load` [N]. @rt_safe
  S torque(S w, S load) const noexcept {
    const S extra = mu_load * std::abs(load);
    return detail::stribeck_level(Fc + extra, Fs + extra, ws, delta, w) * sign(w) + b * w;
  }
  /// Bound on `|torque|` for `|w| <= w_max` and `|load| <= load_max` [N m].
  S max_torque(S load_max, S w_max) const noexcept {
    return Fs + mu_load * std::abs(load_max) + b * std::abs(w_max);
  }
  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.non_negative(section, "Fc", Fc);
    v.range(section, "Fs", Fs, Fc, Validation::kMaxMagnitude, false, false, "must be >= Fc");
    v.positive(section, "ws", ws);
    v.range(section, "delta", delta, 0.0, 10.0, true, false);
    v.non_negative(section, "b", b);
    v.range(section, "mu_load", mu_load, 0.0, 1.0);
  }
  /// Every invalid field, section "stribeck".
  Validation validate() const noexcept {
    Validation v;
    validate(v, "stribeck");
    return v;
  }
};

/// Parameters of the LuGre model (see LuGre).
/// @ingroup core
template <typename S = double>
struct LuGreConfig {
  S Fc = S(0.05);      ///< Coulomb torque at zero load [N m], > 0
  S Fs = S(0.08);      ///< static torque at zero load [N m], >= Fc
  S ws = S(2);         ///< Stribeck speed [rad/s]
  S delta = S(2);      ///< Stribeck exponent [-] (the classic model uses 2)
  S sigma0 = S(50);    ///< bristle stiffness [N m/rad]
  S sigma1 = S(0.01);  ///< bristle damping [N m s/rad]
  S b = S(6e-4);       ///< viscous coefficient [N m s/rad]
  S mu_load = S(0);    ///< dry torque per newton of load, added to Fc and Fs [N m/N]

  /// The static curve the model settles to at constant speed (same parameters).
  Stribeck<S> stribeck() const noexcept {
    Stribeck<S> s;
    s.Fc = Fc;
    s.Fs = Fs;
    s.ws = ws;
    s.delta = delta;
    s.b = b;
    s.mu_load = mu_load;
    return s;
  }
  /// Sufficient condition for passivity from w to tau (docs/friction.md):
  /// `sigma1 (Fs - Fc) <= b Fc`. Without it the bristle damping can return energy briefly.
  bool passivity_condition() const noexcept { return sigma1 * (Fs - Fc) <= b * Fc; }

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "Fc", Fc);
    v.range(section, "Fs", Fs, Fc, Validation::kMaxMagnitude, false, false, "must be >= Fc");
    v.positive(section, "ws", ws);
    v.range(section, "delta", delta, 0.0, 10.0, true, false);
    v.positive(section, "sigma0", sigma0);
    v.non_negative(section, "sigma1", sigma1);
    v.non_negative(section, "b", b);
    v.range(section, "mu_load", mu_load, 0.0, 1.0);
  }
  /// Every invalid field, section "lugre".
  Validation validate() const noexcept {
    Validation v;
    validate(v, "lugre");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("Fc", &LuGreConfig::Fc, "N m", "Coulomb torque at zero load, > 0");
    v("Fs", &LuGreConfig::Fs, "N m", "static torque at zero load, >= Fc");
    v("ws", &LuGreConfig::ws, "rad/s", "Stribeck speed");
    v("delta", &LuGreConfig::delta, "-", "Stribeck exponent (the classic model uses 2)");
    v("sigma0", &LuGreConfig::sigma0, "N m/rad", "bristle stiffness");
    v("sigma1", &LuGreConfig::sigma1, "N m s/rad", "bristle damping");
    v("b", &LuGreConfig::b, "N m s/rad", "viscous coefficient");
    v("mu_load", &LuGreConfig::mu_load, "N m/N",
      "dry torque per newton of load, added to Fc and Fs");
  }
};

/// Dynamic LuGre friction with bristle state z [rad]:
///
///     g(w)  = Fc' + (Fs' - Fc') exp(-(|w|/ws)^delta),   Fc', Fs' as in Stribeck
///     dz/dt = w - sigma0 |w| z / g(w)
///     tau   = sigma0 z + sigma1 dz/dt + b w
///
/// `step` holds `w` and `load` constant over the step and integrates the (then linear) z
/// equation exactly, `z1 = z_ss + (z0 - z_ss) exp(-sigma0 |w| dt / g)`, `z_ss = sign(w) g /
/// sigma0`: unconditionally stable at any dt and for any stiffness. It returns the *mean*
/// torque over the step, so `sum(tau * w * dt)` is exactly the energy the model absorbed.
/// At constant speed the torque settles to the Stribeck curve with the same parameters.
/// `|z| <= Fs'/sigma0` is invariant (z1 is a convex combination of z0 and z_ss).
/// @ingroup core
template <typename S = double>
class LuGre {
 public:
  using Config = LuGreConfig<S>;  ///< parameter struct

  /// Model with parameters `cfg` (should pass `cfg.validate()`), bristles relaxed (z = 0).
  explicit LuGre(const Config& cfg = Config{}) noexcept : cfg_(cfg) {}

  /// Relaxes the bristles to `z` [rad] (default 0). @rt_safe
  void reset(S z = S(0)) noexcept { z_ = z; }

  /// Advances by `dt` [s] at constant speed `w` [rad/s] and load `load` [N]; returns the mean
  /// friction torque over the step [N m]. Non-finite inputs or `dt <= 0` leave the state
  /// unchanged and return the instantaneous torque at w = 0 (`sigma0 z`). @rt_safe
  S step(S w, S load, S dt) noexcept {
    if (!is_finite(w) || !is_finite(load) || !is_finite(dt) || !(dt > S(0))) {
      return cfg_.sigma0 * z_;
    }
    const S aw = std::abs(w);
    if (aw == S(0)) {  // z is frozen, dz/dt = 0 (no need for the level, an exp())
      return cfg_.sigma0 * z_;
    }
    const S g = level(w, load);
    const S z_ss = sign(w) * g / cfg_.sigma0;
    const S x = cfg_.sigma0 * aw * dt / g;  // decay exponent over the step
    const S one_minus_e = -std::expm1(-x);  // 1 - exp(-x), accurate for small x
    // Mean of exp(-a t) over the step, (1 - e^-x) / x, with its series for tiny x.
    const S mean_factor = x > S(1e-4) ? one_minus_e / x : S(1) - x / S(2);
    const S z0 = z_;
    const S z1 = z_ss + (z0 - z_ss) * (S(1) - one_minus_e);
    const S z_mean = z_ss + (z0 - z_ss) * mean_factor;
    z_ = z1;
    return cfg_.sigma0 * z_mean + cfg_.sigma1 * (z1 - z0) / dt + cfg_.b * w;
  }

  /// Instantaneous torque for the current z at speed `w` and load `load` [N m]. @rt_safe
  S torque(S w, S load) const noexcept {
    const S zdot = w - cfg_.sigma0 * std::abs(w) * z_ / level(w, load);
    return cfg_.sigma0 * z_ + cfg_.sigma1 * zdot + cfg_.b * w;
  }

  /// The torque the model settles to at constant `w` and `load`: `sigma0 z_ss + b w`, which
  /// is the Stribeck curve `Config::stribeck().torque(w, load)` [N m]. @rt_safe
  S steady_state_torque(S w, S load) const noexcept {
    // sigma0 * z_ss = sign(w) g(w): written without the division so it is exactly Stribeck.
    return level(w, load) * sign(w) + cfg_.b * w;
  }

  /// Bound on `|step(...)|` and `|torque(...)|` for `|w| <= w_max`, `|load| <= load_max`,
  /// with z inside its invariant set: `Fs' + sigma1 w_max (1 + Fs'/Fc) + b w_max` [N m].
  S max_torque(S load_max, S w_max) const noexcept {
    const S fs = cfg_.Fs + cfg_.mu_load * std::abs(load_max);
    const S aw = std::abs(w_max);
    return fs + cfg_.sigma1 * aw * (S(1) + fs / cfg_.Fc) + cfg_.b * aw;
  }
  /// Bristle deflection z [rad].
  S z() const noexcept { return z_; }
  /// Potential energy stored in the bristles, `sigma0 z^2 / 2` [J].
  S stored_energy() const noexcept { return S(0.5) * cfg_.sigma0 * z_ * z_; }
  /// Parameters.
  const Config& config() const noexcept { return cfg_; }

 private:
  S level(S w, S load) const noexcept {
    const S extra = cfg_.mu_load * std::abs(load);
    return detail::stribeck_level(cfg_.Fc + extra, cfg_.Fs + extra, cfg_.ws, cfg_.delta, w);
  }
  Config cfg_;
  S z_ = S(0);
};

/// Result of fit_tanh_friction.
/// @ingroup core
template <typename S = double>
struct FitResult {
  TanhFriction<S> params{};  ///< fitted b, c, d (w_s as given); not clamped to >= 0
  S rms_residual = S(0);     ///< root-mean-square residual of the fit [N m]
  S std_error_b = S(0);      ///< standard error of b (1 sigma, from the residual) [N m s/rad]
  S std_error_c = S(0);      ///< standard error of c [N m]
  S std_error_d = S(0);      ///< standard error of d [N m/N]
  bool ok = false;  ///< false: fewer than 3 samples, a non-finite sample, w_s <= 0, or the data
                    ///< do not determine b, c, d (e.g. all loads equal, all speeds ~0)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("params", &FitResult::params, "-", "fitted b, c, d (w_s as given); not clamped to >= 0");
    v("rms_residual", &FitResult::rms_residual, "N m", "root-mean-square residual of the fit");
    v("std_error_b", &FitResult::std_error_b, "N m s/rad",
      "standard error of b (1 sigma, from the residual)");
    v("std_error_c", &FitResult::std_error_c, "N m", "standard error of c");
    v("std_error_d", &FitResult::std_error_d, "N m/N", "standard error of d");
    v("ok", &FitResult::ok, "-",
      "false: fewer than 3 samples, a non-finite sample, w_s <= 0, or the data do not determine b, "
      "c, d (e.g. all loads equal, all speeds ~0)");
  }
};

/// Least-squares fit of the paper's model `tau = (b|w| + c + d|F|) tanh(w/w_s)` to `n` samples
/// `(w[i], load[i], tau[i])` with `w_s` given. The model is linear in (b, c, d): the 3x3 normal
/// equations are solved with a Cholesky (LDLT) factorisation in double precision. Standard
/// errors assume independent residuals of equal variance: `cov = s^2 (A^T A)^-1`,
/// `s^2 = RSS / (n - 3)` (zero when n == 3). Allocation-free, no exceptions; not for a control
/// loop (O(n)).
/// @ingroup core
template <typename S>
FitResult<S> fit_tanh_friction(const S* w, const S* load, const S* tau, std::size_t n,
                               S w_s) noexcept {
  FitResult<S> out;
  out.params.w_s = w_s;
  if (n < 3 || w == nullptr || load == nullptr || tau == nullptr || !is_finite(w_s) ||
      !(w_s > S(0))) {
    return out;
  }
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  const double ws = static_cast<double>(w_s);
  for (std::size_t i = 0; i < n; ++i) {
    const double wi = static_cast<double>(w[i]);
    const double li = static_cast<double>(load[i]);
    const double ti = static_cast<double>(tau[i]);
    if (!std::isfinite(wi) || !std::isfinite(li) || !std::isfinite(ti)) return out;
    const double t = std::tanh(wi / ws);
    const Eigen::Vector3d a(std::abs(wi) * t, t, std::abs(li) * t);
    M.noalias() += a * a.transpose();
    rhs.noalias() += a * ti;
  }
  // Scale to unit diagonal so that the conditioning test is independent of units.
  const Eigen::Vector3d diag = M.diagonal();
  if (!(diag.minCoeff() > 0.0)) return out;
  const Eigen::Vector3d sc = diag.cwiseSqrt().cwiseInverse();
  const Eigen::Matrix3d Ms = sc.asDiagonal() * M * sc.asDiagonal();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(Ms);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(ldlt.rcond() > 1e-12)) return out;
  const Eigen::Vector3d x = sc.asDiagonal() * ldlt.solve(sc.asDiagonal() * rhs);
  double rss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double wi = static_cast<double>(w[i]);
    const double t = std::tanh(wi / ws);
    const double model =
        (x(0) * std::abs(wi) + x(1) + x(2) * std::abs(static_cast<double>(load[i]))) * t;
    const double r = static_cast<double>(tau[i]) - model;
    rss += r * r;
  }
  const double s2 = n > 3 ? rss / static_cast<double>(n - 3) : 0.0;
  const Eigen::Matrix3d Minv =
      sc.asDiagonal() * ldlt.solve(Eigen::Matrix3d::Identity()) * sc.asDiagonal();
  out.params.b = static_cast<S>(x(0));
  out.params.c = static_cast<S>(x(1));
  out.params.d = static_cast<S>(x(2));
  out.rms_residual = static_cast<S>(std::sqrt(rss / static_cast<double>(n)));
  out.std_error_b = static_cast<S>(std::sqrt(s2 * Minv(0, 0)));
  out.std_error_c = static_cast<S>(std::sqrt(s2 * Minv(1, 1)));
  out.std_error_d = static_cast<S>(std::sqrt(s2 * Minv(2, 2)));
  out.ok = std::isfinite(x(0)) && std::isfinite(x(1)) && std::isfinite(x(2));
  return out;
}

}  // namespace dualmotor
