// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The simulator's "true" friction on one motor line: the core's load-dependent LuGre model
/// (core/friction.hpp), optionally made elasto-plastic (true stiction, no drift), behind the
/// plant's small friction interface, with an off switch for frictionless (conservative) tests.

#include <cmath>

#include "dualmotor/core/friction.hpp"
#include "dualmotor/core/validation.hpp"

/// @defgroup sim Simulator
/// The simulated lift: plant, patient, drivers, sensors, the simulated Actuator, the recorder.

namespace dualmotor::sim {

/// One line's friction: LuGre (`Fc`, `Fs`, Stribeck speed, bristles `sigma0`, `sigma1`, viscous
/// `b`, dry torque per newton of strap force `mu_load`) at the motor shaft. The load is the
/// strap tension: in the planetary differential both lines transmit torques proportional to it.
///
/// With `elastic_fraction > 0` the bristle law is the elasto-plastic one (Dupont, Hayward,
/// Armstrong and Altpeter, 2002): `dz/dt = w (1 - alpha(z, w) z / z_ss(w))` with `alpha = 0`
/// (purely elastic) while the deflection is against the motion or below the breakaway
/// deflection `z_ba = elastic_fraction (Fc + mu_load |F|) / sigma0`, a smooth half-sine rise of
/// alpha from `z_ba` to `z_ss = g(w) / sigma0`, and `alpha = 1` (LuGre) beyond. Below
/// `sigma0 z_ba` a contact then sticks for good, whatever the vibration; plain LuGre
/// (`elastic_fraction = 0`) creeps ("drifts") under an oscillating torque below breakaway,
/// which real gear teeth do not. Sliding (steady state) is the same Stribeck curve.
///
/// The elasto-plastic law also allows a load-dependent *static* part `mu_load_static` larger
/// than the sliding one: `g(w) = Fc' + (Fs' - Fc') exp(-(|w|/ws)^delta)` with
/// `Fc' = Fc + mu_load |F|`, `Fs' = Fs + mu_load_static |F|` (the teeth's friction coefficient
/// has its own Stribeck rise, so the breakaway grows faster with the mesh force than the
/// sliding friction does).
/// @ingroup sim
struct LineFrictionConfig {
  bool enabled = false;         ///< false: frictionless line (no torque, no state)
  LuGreConfig<double> lugre{};  ///< the model's parameters (used when enabled)
  double elastic_fraction = 0;  ///< `z_ba` as a fraction of the Coulomb deflection [-], [0, 1);
                                ///< 0 = plain LuGre (core LuGre<double>)
  double mu_load_static = 0;    ///< static dry torque per newton of load [N m/N], >= mu_load;
                                ///< 0 = mu_load (needs elastic_fraction > 0 otherwise)
  double elastic_damping = 0;   ///< damping of the elastic (pre-sliding) deflection [N m s/rad],
                                ///< >= 0, used with elastic_fraction > 0 (instead of sigma1 there)

  /// Appends every invalid field (prefix `section`); nothing to check when disabled.
  void validate(Validation& v, const char* section) const noexcept {
    if (!enabled) return;
    lugre.validate(v, section);
    v.range(section, "elastic_fraction", elastic_fraction, 0.0, 1.0, false, true,
            "0 = plain LuGre");
    v.non_negative(section, "elastic_damping", elastic_damping);
    if (mu_load_static != 0.0) {
      v.range(section, "mu_load_static", mu_load_static, static_cast<double>(lugre.mu_load), 1.0,
              false, false, "0, or in [mu_load, 1] N m/N");
      if (!(elastic_fraction > 0.0)) {
        v.range(section, "elastic_fraction", elastic_fraction, 0.0, 1.0, true, true,
                "must be > 0 when mu_load_static is set");
      }
    }
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("enabled", &LineFrictionConfig::enabled, "-",
      "false: frictionless line (no torque, no state)");
    v("lugre", &LineFrictionConfig::lugre, "-", "the model's parameters (used when enabled)");
    v("elastic_fraction", &LineFrictionConfig::elastic_fraction, "-",
      "`z_ba` as a fraction of the Coulomb deflection, [0, 1); 0 = plain LuGre (core "
      "LuGre<double>)");
    v("mu_load_static", &LineFrictionConfig::mu_load_static, "N m/N",
      "static dry torque per newton of load, >= mu_load; 0 = mu_load (needs elastic_fraction > 0 "
      "otherwise)");
    v("elastic_damping", &LineFrictionConfig::elastic_damping, "N m s/rad",
      "damping of the elastic (pre-sliding) deflection, >= 0, used with elastic_fraction > 0 "
      "(instead of sigma1 there)");
  }
};

/// State and update of one line's friction (double precision, see docs/simulator.md).
/// @ingroup sim
class LineFriction {
 public:
  LineFriction() = default;
  /// Uses `cfg` (which should pass its validate()).
  explicit LineFriction(const LineFrictionConfig& cfg) noexcept
      : enabled_(cfg.enabled),
        fraction_(cfg.elastic_fraction),
        mu_static_(cfg.mu_load_static != 0.0 ? cfg.mu_load_static : cfg.lugre.mu_load),
        damping_e_(cfg.elastic_damping),
        model_(cfg.lugre) {}

  /// Bristles relaxed (z = 0), torque 0. @rt_safe
  void reset() noexcept {
    model_.reset();
    z_ = 0.0;
    torque_ = 0.0;
  }
  /// Advances over `dt` at the (frozen) speed `w` [rad/s] with mesh load `load` [N]; returns the
  /// step's mean friction torque [N m], signed with `w` (the plant subtracts it). @rt_safe
  double step(double w, double load, double dt) noexcept {
    if (!enabled_) {
      torque_ = 0.0;
    } else if (fraction_ > 0.0) {
      torque_ = elastoplastic_step(w, load, dt);
    } else {
      torque_ = model_.step(w, load, dt);
    }
    return torque_;
  }
  /// Torque returned by the last step [N m]. @rt_safe
  double torque() const noexcept { return torque_; }
  /// Bristle deflection z [rad]. @rt_safe
  double bristle() const noexcept {
    if (!enabled_) return 0.0;
    return fraction_ > 0.0 ? z_ : model_.z();
  }
  /// Energy stored in the bristles, `sigma0 z^2 / 2` [J]. @rt_safe
  double stored_energy() const noexcept {
    const double z = bristle();
    return 0.5 * model_.config().sigma0 * z * z;
  }
  /// Sliding friction torque at constant speed `w` and load [N m]. @rt_safe
  double steady_state_torque(double w, double load) const noexcept {
    if (!enabled_) return 0.0;
    if (!(fraction_ > 0.0)) return model_.steady_state_torque(w, load);
    return level(w, load) * sign(w) + model_.config().b * w;
  }
  /// Breakaway (static) torque at rest under load `load` [N m]: `Fs + mu_load_static |F|`
  /// (plain LuGre: `Fs + mu_load |F|`). @rt_safe
  double breakaway_torque(double load) const noexcept {
    if (!enabled_) return 0.0;
    return level(0.0, load);
  }
  /// True when the line has friction.
  bool enabled() const noexcept { return enabled_; }

 private:
  // Elasto-plastic bristle over one step at frozen w and load. Works with u = sign(w) z (the
  // deflection along the motion): elastic (du/dt = |w|) below u_ba, then the plastic law with
  // alpha frozen at the sub-step start, integrated exactly (a linear ODE), stopped at u_ss
  // (where alpha = 1 and du/dt = 0); above u_ss (Stribeck level falling as the speed rises) the
  // LuGre exponential back to u_ss. Returns sigma0 * mean(z) + the bristle damping (elastic
  // part: elastic_damping, where dz/dt = w, a plain viscous term; plastic part: sigma1) + b w.
  double elastoplastic_step(double w, double load, double dt) noexcept {
    const LuGreConfig<double>& c = model_.config();
    if (!std::isfinite(w) || !std::isfinite(load) || !std::isfinite(dt) || !(dt > 0.0)) {
      return c.sigma0 * z_;
    }
    const double aw = std::abs(w);
    if (aw == 0.0) return c.sigma0 * z_;  // z frozen
    const double s = w > 0.0 ? 1.0 : -1.0;
    const double fc = c.Fc + c.mu_load * std::abs(load);
    const double u_ss = level(w, load) / c.sigma0;
    const double u_ba = fraction_ * fc / c.sigma0;  // < u_ss (Fc' <= g)
    const double u0 = s * z_;
    double u = u0, h = dt, integral = 0.0;  // integral of u over the step
    double elastic_time = 0.0;              // time spent in the elastic phase
    // 1. Elastic: against the motion or below breakaway.
    if (u < u_ba) {
      const double te = (u_ba - u) / aw;
      const double t = te < h ? te : h;
      integral += (u + 0.5 * aw * t) * t;
      u += aw * t;
      h -= t;
      elastic_time = t;
    }
    if (h > 0.0) {
      if (u < u_ss) {
        // 2. Plastic band, alpha frozen: du/dt = |w| (1 - alpha u / u_ss) = k (u* - u).
        const double pi = 3.14159265358979323846;
        const double band = u_ss - u_ba;
        const double alpha =
            band > 0.0 ? 0.5 + 0.5 * std::sin(pi * (u - 0.5 * (u_ss + u_ba)) / band) : 1.0;
        const double v0 = aw * (1.0 - alpha * u / u_ss);  // initial rate, > 0
        const double k = aw * alpha / u_ss;               // relaxation rate [1/s]
        // Time to reach u_ss on the frozen-alpha solution (infinite when alpha == 1).
        double tc = h;
        if (alpha < 1.0) {
          const double gap = u_ss - u;         // > 0
          const double x_star = k * gap / v0;  // = 1 - (u* - u_ss)/(u* - u), in [0, 1)
          tc = k > 0.0 ? -std::log1p(-x_star) / k : gap / v0;
        }
        const double t = tc < h ? tc : h;
        const double x = k * t;
        const double phi = x > 1e-6 ? -std::expm1(-x) / x : 1.0 - 0.5 * x;  // (1-e^-x)/x
        const double psi = x > 1e-4 ? (1.0 - phi) / x : 0.5 - x / 6.0;      // mean factor
        integral += (u + v0 * t * psi) * t;
        u = t < h ? u_ss : u + v0 * t * phi;
        h -= t;
        if (h > 0.0) {  // sliding at u_ss for the rest of the step
          integral += u_ss * h;
          u = u_ss;
          h = 0.0;
        }
      } else {
        // 3. Above u_ss: LuGre relaxation to u_ss, exact.
        const double x = aw * h / u_ss;
        const double one_minus_e = -std::expm1(-x);
        const double mean_factor = x > 1e-4 ? one_minus_e / x : 1.0 - 0.5 * x;
        integral += (u_ss + (u - u_ss) * mean_factor) * h;
        u = u_ss + (u - u_ss) * (1.0 - one_minus_e);
      }
    }
    z_ = s * u;
    const double du_elastic = aw * elastic_time;
    return c.sigma0 * s * integral / dt +
           (damping_e_ * s * du_elastic + c.sigma1 * s * (u - u0 - du_elastic)) / dt + c.b * w;
  }

  // Stribeck level g(w) [N m] with the load-dependent sliding and static parts.
  double level(double w, double load) const noexcept {
    const LuGreConfig<double>& c = model_.config();
    const double f = std::abs(load);
    const double ms = fraction_ > 0.0 ? mu_static_ : c.mu_load;
    return dualmotor::detail::stribeck_level(c.Fc + c.mu_load * f, c.Fs + ms * f, c.ws, c.delta, w);
  }

  bool enabled_ = false;
  double fraction_ = 0.0;
  double mu_static_ = 0.0;
  double damping_e_ = 0.0;
  LuGre<double> model_{};
  double z_ = 0.0;  // elasto-plastic bristle state [rad] (model_ holds the LuGre one)
  double torque_ = 0.0;
};

}  // namespace dualmotor::sim
