// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Fall-arrest planning that keeps a height budget (issue #14): the lowest constant deceleration
/// that stops a falling patient within the height left, given the brake servo's lag, EM2's
/// immediate force and the patient's mass; a feasibility check for an Assistance interlock; and
/// the largest mass a configuration can arrest. See docs/fall_arrest.md.
///
/// Sign conventions (SPEC §2): `x0` positive up, `v0 = dx0/dt`, so a falling patient has
/// `v0 < 0`. Internally the planner works with the downward speed `u = -v0 >= 0` and the
/// deceleration `d = -du/dt` (positive when the fall slows down). With `F` the upward strap force
/// (brake plus EM2 reflected to the strap), `m` the patient's mass and `M = m + moving_mass` the
/// mass that is decelerated, `M du/dt = m g - F`, i.e. `d = (F - m g) / M`. Heights lost are
/// positive numbers (`x0(onset) - x0(now)`).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// A strap-force profile over time from "now" (t = 0): constant `f_hold` for `hold_time`, then
/// a linear ramp at `rate` (either direction) to `f_final`, then constant `f_final`.
///
/// This is the force a rate-limited servo brake plus an immediately available motor deliver:
/// the brake keeps its present force during the remaining dead time (transport delay and pad
/// clearance), then moves towards its target at the servo's rate.
template <typename S = double>
struct ForceProfile {
  S f_hold = S(0);     ///< force during the dead time [N]
  S hold_time = S(0);  ///< remaining dead time, >= 0 [s]
  S f_final = S(0);    ///< force after the ramp [N]
  S rate = S(0);       ///< ramp rate magnitude, > 0 (may be +inf: a step) [N/s]
};

/// Predicted stop of a falling body under a ForceProfile.
template <typename S = double>
struct StopPrediction {
  S distance = S(0);  ///< height lost from now until the speed reaches zero [m]; +inf if never
  S time = S(0);      ///< time from now until the stop [s]; +inf if never
  bool stops = true;  ///< false when the final force does not exceed the weight
};

/// Closed-form stopping distance of `M du/dt = weight - F(t)` from downward speed `speed_down`
/// (>= 0) under the piecewise profile `p` (constant, linear ramp, constant). A profile whose
/// rate is 0 keeps `f_hold` for good; a NaN or negative rate counts the smaller of `f_hold`
/// and `f_final` after the dead time.
///
/// Per piece the deceleration is constant or linear in time, so the speed is linear or quadratic
/// and the distance a polynomial; the first zero of the speed is found with the numerically
/// stable root formula. @rt_safe
/// @param speed_down downward speed at t = 0, `-v0` [m/s]; <= 0 gives a zero distance
/// @param weight gravity force on the patient `m g` [N]
/// @param inertial_mass decelerated mass `M` [kg], > 0
/// @param p the force profile
template <typename S>
StopPrediction<S> predict_stop(S speed_down, S weight, S inertial_mass,
                               const ForceProfile<S>& p) noexcept {
  constexpr S kInf = std::numeric_limits<S>::infinity();
  StopPrediction<S> out;
  S u = speed_down;
  if (!(u > S(0))) return out;
  const S M = inertial_mass;
  S s = S(0);
  S t = S(0);
  // Piece A: constant force f_hold for hold_time.
  const S dA = (p.f_hold - weight) / M;
  const S tA = p.hold_time > S(0) ? p.hold_time : S(0);
  if (tA > S(0)) {
    if (dA > S(0) && u <= dA * tA) {
      out.distance = u * u / (S(2) * dA);
      out.time = u / dA;
      return out;
    }
    s += u * tA - S(0.5) * dA * tA * tA;
    u -= dA * tA;
    t += tA;
  }
  // Piece B: ramp from f_hold to f_final; deceleration dA + j tau.
  const S df = p.f_final - p.f_hold;
  const S rate = p.rate > S(0) ? p.rate : S(0);
  if (df != S(0) && rate > S(0)) {
    const S tB = (df > S(0) ? df : -df) / rate;  // 0 when rate is +inf
    if (tB > S(0)) {
      const S j = (df > S(0) ? rate : -rate) / M;
      // First root of u - dA tau - j tau^2 / 2 = 0 in (0, tB].
      S root = kInf;
      if (j > S(0)) {
        const S sq = std::sqrt(dA * dA + S(2) * j * u);
        root = dA >= S(0) ? S(2) * u / (dA + sq) : (sq - dA) / j;
      } else if (dA > S(0)) {
        const S disc = dA * dA + S(2) * j * u;  // j < 0
        if (disc >= S(0)) root = S(2) * u / (dA + std::sqrt(disc));
      }
      if (root <= tB) {
        out.distance = s + u * root - S(0.5) * dA * root * root - j * root * root * root / S(6);
        out.time = t + root;
        return out;
      }
      s += u * tB - S(0.5) * dA * tB * tB - j * tB * tB * tB / S(6);
      u -= dA * tB + S(0.5) * j * tB * tB;
      t += tB;
    }
  }
  // Piece C: constant f_final, which a profile without a ramp never reaches: rate 0 keeps
  // f_hold for good; a rate that is not a number or negative (no valid ramp) counts the
  // smaller of the two (never more force than is sure).
  S f_end = p.f_final;
  if (!(p.rate > S(0)) && df != S(0)) {
    const S lower = p.f_hold < p.f_final ? p.f_hold : p.f_final;
    f_end = p.rate == S(0) ? p.f_hold : lower;
  }
  const S dC = (f_end - weight) / M;
  if (!(u > S(0))) {
    out.distance = s;
    out.time = t;
    return out;
  }
  if (!(dC > S(0))) {
    out.distance = kInf;
    out.time = kInf;
    out.stops = false;
    return out;
  }
  out.distance = s + u * u / (S(2) * dC);
  out.time = t + u / dC;
  return out;
}

/// Configuration of ArrestPlanner: the brake, its servo, EM2, the limits and the budget.
///
/// Defaults are the prototype's (docs/fall_arrest.md): brake 6.0 N m kinetic x 1.2 static,
/// R2 = 18, r = 0.04 m, EM2 peak 2.18 N m, calibration slope 6.0/1.8 N m/rad, servo 8.055 rad/s
/// with 0.3 rad of pad clearance and a 20 ms transport delay.
template <typename S = double>
struct ArrestPlannerConfig {
  S r = S(0.04);                  ///< drum radius [m]
  S R2 = S(18);                   ///< EM2 line ratio motor -> drum [-]
  S brake_torque_max = S(6);      ///< kinetic (slipping) brake capacity, fully closed [N m]
  S brake_static_ratio = S(1.2);  ///< static / kinetic capacity [-], >= 1
  S brake_gain = S(6) / S(1.8);   ///< calibration slope dtau_B/dangle [N m/rad]
  S servo_speed = S(8.055);       ///< servo slew rate [rad/s]
  S servo_delay = S(0.02);        ///< transport delay command -> servo motion [s]
  S clearance_angle = S(0.3);     ///< travel from open to pad contact (zero torque) [rad]
  S em2_peak_torque = S(2.18);    ///< EM2 torque available at once [N m]
  S moving_mass = S(5.6);         ///< mass decelerated with the patient that does not weigh on
                                  ///< the strap: HS-line inertia reflected to the strap plus
                                  ///< drum and strap (prototype 5.1 + 0.5) [kg]
  S mass_margin = S(0.05);        ///< plan for `m (1 + mass_margin)` (weighing error) [-]
  S budget = S(0.40);             ///< height budget from the fall's onset (knee height) [m]
  S distance_margin = S(0.02);    ///< kept unused out of the budget (discretisation) [m]
  S a_min = S(0.5);               ///< never plan a gentler deceleration than this [m/s^2]
  S a_preferred = S(1);           ///< comfortable deceleration [m/s^2]
  S a_tolerable = S(2);           ///< tolerable deceleration [m/s^2]
  S a_absolute = S(5);            ///< never plan more than this [m/s^2]
  S g = kGravity<S>;              ///< gravity [m/s^2]
  int iterations = 40;            ///< bisection steps (fixed: bounded, deterministic cost)
  S brake_tolerance = S(0);       ///< declared tolerance of the brake's true torque against the
                                  ///< calibration, +-: predictions assume `1 - brake_tolerance`
                                  ///< of it (capacity, rate, present force) [-], in [0, 0.9)
  S strap_stiffness = S(0);       ///< strap + harness stiffness [N/m]; > 0: the stretch the
                                  ///< arrest force adds, `F* / strap_stiffness`, is taken out
                                  ///< of the budget (the patient drops by it more than the
                                  ///< strap output); 0: a rigid strap

  /// Brake capacity at the strap `R2 tau_B,max / r` (slipping) [N].
  S brake_force_max() const noexcept { return R2 * brake_torque_max / r; }
  /// Static (holding) brake capacity at the strap [N].
  S brake_hold_force() const noexcept { return brake_static_ratio * brake_force_max(); }
  /// EM2's peak force at the strap `R2 tau2_peak / r` [N].
  S em2_force_max() const noexcept { return R2 * em2_peak_torque / r; }
  /// Rate at which the brake force can change, `(R2/r) k_brake servo_speed` [N/s].
  S force_rate() const noexcept { return R2 * brake_gain * servo_speed / r; }
  /// Dead time from the first brake command to the first brake torque: transport delay plus
  /// the clearance travel [s].
  S dead_time() const noexcept { return servo_delay + clearance_angle / servo_speed; }
  /// Share of the calibrated brake torque the predictions count on, `1 - brake_tolerance`.
  S brake_factor() const noexcept { return S(1) - brake_tolerance; }
  /// Strap stretch under the strap force `f` [N]: `f / strap_stiffness`, 0 for a rigid strap
  /// [m].
  S stretch(S f) const noexcept {
    return strap_stiffness > S(0) && f > S(0) ? f / strap_stiffness : S(0);
  }

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "r", r);
    v.positive(section, "R2", R2);
    v.positive(section, "brake_torque_max", brake_torque_max);
    v.range(section, "brake_static_ratio", brake_static_ratio, 1.0, 3.0);
    v.positive(section, "brake_gain", brake_gain);
    v.positive(section, "servo_speed", servo_speed);
    v.range(section, "servo_delay", servo_delay, 0.0, 1.0);
    v.range(section, "clearance_angle", clearance_angle, 0.0, 3.2);
    v.non_negative(section, "em2_peak_torque", em2_peak_torque);
    v.range(section, "moving_mass", moving_mass, 0.0, 1000.0);
    v.range(section, "mass_margin", mass_margin, 0.0, 1.0);
    v.range(section, "budget", budget, 0.0, 10.0, true, false);
    v.range(section, "distance_margin", distance_margin, 0.0, budget, false, true,
            "must be below budget");
    v.range(section, "a_min", a_min, 0.0, a_preferred, false, false, "must not exceed a_preferred");
    v.range(section, "a_preferred", a_preferred, 0.0, a_tolerable, true, false,
            "must not exceed a_tolerable");
    v.range(section, "a_tolerable", a_tolerable, a_preferred, a_absolute, false, false,
            "must lie between a_preferred and a_absolute");
    v.range(section, "a_absolute", a_absolute, a_tolerable, 50.0);
    v.range(section, "g", g, 0.0, 100.0, true, false);
    v.range(section, "iterations", iterations, 8.0, 200.0);
    v.range(section, "brake_tolerance", brake_tolerance, 0.0, 0.9, false, true);
    v.range(section, "strap_stiffness", strap_stiffness, 0.0, 1e9);
  }
  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v;
    validate(v, "arrest_planner");
    return v;
  }
};

/// How the planned arrest relates to the budget and the deceleration limits.
enum class ArrestStatus : std::uint8_t {
  kWithinBudget = 0,         ///< the budget is kept at <= a_preferred
  kNeedsTolerable = 1,       ///< it needs a_preferred < a <= a_tolerable
  kNeedsAboveTolerable = 2,  ///< it needs a_tolerable < a <= min(a_absolute, capacity)
  kCannotKeepBudget = 3,     ///< not even the maximum keeps it: full effort, distance reported
  kInvalidInput = 4,         ///< a non-finite or non-positive mass, speed or height: full brake
};

/// Name of an ArrestStatus ("WithinBudget", ...).
inline const char* to_string(ArrestStatus s) noexcept {
  switch (s) {
    case ArrestStatus::kWithinBudget:
      return "WithinBudget";
    case ArrestStatus::kNeedsTolerable:
      return "NeedsTolerable";
    case ArrestStatus::kNeedsAboveTolerable:
      return "NeedsAboveTolerable";
    case ArrestStatus::kCannotKeepBudget:
      return "CannotKeepBudget";
    case ArrestStatus::kInvalidInput:
      return "InvalidInput";
  }
  return "?";
}

/// The measured state ArrestPlanner re-plans from, each period.
template <typename S = double>
struct ArrestPlannerInput {
  S v0 = S(0);                     ///< output speed, < 0 while falling [m/s]
  S height_lost = S(0);            ///< height lost since the fall's onset, `x0(onset) - x0` [m]
  S mass = S(0);                   ///< patient mass from weighing [kg], > 0
  S brake_torque = S(-1);          ///< brake torque estimate now [N m]; negative or NaN: use the
                                   ///< planner's own lag model (State::brake_force_model)
  S time_since_detection = S(-1);  ///< [s]; negative or NaN: the planner's own clock
};

/// One period's plan.
template <typename S = double>
struct ArrestPlan {
  ArrestStatus status = ArrestStatus::kInvalidInput;  ///< see ArrestStatus
  S a_d = S(0);            ///< planned deceleration [m/s^2] (negative: the full capacity does
                           ///< not even hold the weight)
  S a_required = S(0);     ///< lowest deceleration that keeps the budget (before a_min),
                           ///< +inf when none within limits does [m/s^2]
  S a_max = S(0);          ///< most the planner may use, min(a_absolute, capacity) [m/s^2]
  S force_target = S(0);   ///< strap force for a_d, `m_p g + (m_p + moving_mass) a_d` [N]
  S brake_torque = S(0);   ///< brake torque to command now [N m], in [0, brake_torque_max]
  S brake_force = S(0);    ///< that torque at the strap [N]
  S em2_force = S(0);      ///< EM2's share now, `clamp(force_target - brake force, 0, peak)` [N]
  S em2_torque = S(0);     ///< EM2 torque for that share, >= 0 (lifting) [N m]
  S stop_distance = S(0);  ///< predicted height lost from now to the stop [m] (+inf: never)
  S strap_stretch = S(0);  ///< stretch the target force adds to the patient's drop [m]
  S stop_distance_from_onset = S(0);  ///< height_lost + stop_distance + strap_stretch [m]
  S stop_time = S(0);                 ///< predicted time from now to the stop [s]
  S budget_left = S(0);               ///< budget - distance_margin - height_lost [m]
  S planning_mass = S(0);             ///< `m (1 + mass_margin)` [kg]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("status", &ArrestPlan::status, "-", "see ArrestStatus");
    v("a_d", &ArrestPlan::a_d, "m/s^2",
      "planned deceleration (negative: the full capacity does not even hold the weight)");
    v("a_required", &ArrestPlan::a_required, "m/s^2",
      "lowest deceleration that keeps the budget (before a_min), +inf when none within limits "
      "does");
    v("a_max", &ArrestPlan::a_max, "m/s^2", "most the planner may use, min(a_absolute, capacity)");
    v("force_target", &ArrestPlan::force_target, "N",
      "strap force for a_d, `m_p g + (m_p + moving_mass) a_d`");
    v("brake_torque", &ArrestPlan::brake_torque, "N m",
      "brake torque to command now, in [0, brake_torque_max]");
    v("brake_force", &ArrestPlan::brake_force, "N", "that torque at the strap");
    v("em2_force", &ArrestPlan::em2_force, "N",
      "EM2's share now, `clamp(force_target - brake force, 0, peak)`");
    v("em2_torque", &ArrestPlan::em2_torque, "N m", "EM2 torque for that share, >= 0 (lifting)");
    v("stop_distance", &ArrestPlan::stop_distance, "m",
      "predicted height lost from now to the stop (+inf: never)");
    v("strap_stretch", &ArrestPlan::strap_stretch, "m",
      "stretch the target force adds to the patient's drop");
    v("stop_distance_from_onset", &ArrestPlan::stop_distance_from_onset, "m",
      "height_lost + stop_distance");
    v("stop_time", &ArrestPlan::stop_time, "s", "predicted time from now to the stop");
    v("budget_left", &ArrestPlan::budget_left, "m", "budget - distance_margin - height_lost");
    v("planning_mass", &ArrestPlan::planning_mass, "kg", "`m (1 + mass_margin)`");
  }
};

/// Mutable state of ArrestPlanner.
template <typename S = double>
struct ArrestPlannerState {
  S time = S(0);                 ///< time since reset() (the detection) [s]
  S brake_force_model = S(0);    ///< brake force of the planner's own lag model [N]
  S brake_force_command = S(0);  ///< brake force commanded last period [N]
  int periods = 0;               ///< periods stepped since reset() [-]
  /// Back to the detection instant with the brake at `brake_force` [N] (usually 0: open).
  void reset(S brake_force = S(0)) noexcept {
    time = S(0);
    brake_force_model = brake_force;
    brake_force_command = brake_force;
    periods = 0;
  }
};

/// Plans a fall arrest that keeps the height budget, re-planning every period.
///
/// Inputs (ArrestPlannerInput): speed `v0`, height lost since onset, mass, brake torque estimate,
/// time since detection. Output (ArrestPlan): deceleration `a_d`, brake torque command, EM2's
/// share, predicted stopping distance (from now and from onset), status.
///
/// Algorithm, per period: the reachable strap force for a target `F*` is the ForceProfile
/// "present brake force plus EM2 (capped at F*) during the remaining dead time, then a ramp at
/// force_rate() towards F* (the brake capped at brake_force_max(), EM2 filling the rest up to its
/// peak)". predict_stop() gives its stopping distance in closed form; the distance is monotone
/// non-increasing in `a_d`, so a fixed number of bisection steps on [0, a_max] finds the lowest
/// `a_d` whose distance fits in the budget left. Then `a_d = max(a_required, a_min)`.
/// Where even `a_max` does not fit, the status is kCannotKeepBudget at once, the plan is full
/// effort at `a_max` and `stop_distance_from_onset` says how much height it will use.
/// The brake law generalises the paper's `tau_B = (r/R2) m (g + a_d)` with the mass margin and
/// the moving mass (equal with both at 0). @see paper eq. (brake)
template <typename S = double>
class ArrestPlanner {
 public:
  /// Uses the default (prototype) configuration.
  ArrestPlanner() noexcept = default;
  /// Uses `cfg` (should validate).
  explicit ArrestPlanner(const ArrestPlannerConfig<S>& cfg) noexcept : cfg_(cfg) {}

  /// Call at detection: the brake is at `brake_force` [N] (0: open).
  void reset(S brake_force = S(0)) noexcept { st_.reset(brake_force); }

  /// Plans from an explicit state, without touching the planner's state. @rt_safe
  /// @param v0 output speed [m/s], < 0 falling
  /// @param height_lost height lost since onset [m]
  /// @param mass patient mass [kg]
  /// @param brake_force present brake force at the strap [N]
  /// @param time_since_detection [s] (sets the remaining dead time)
  ArrestPlan<S> plan(S v0, S height_lost, S mass, S brake_force,
                     S time_since_detection) const noexcept {
    ArrestPlan<S> o;
    const S fb_max = cfg_.brake_force_max();
    const S f2 = cfg_.em2_force_max();
    if (!(is_finite(v0) && is_finite(height_lost) && is_finite(mass) && mass > S(0))) {
      o.status = ArrestStatus::kInvalidInput;
      o.brake_torque = cfg_.brake_torque_max;
      o.brake_force = fb_max;
      o.stop_distance = std::numeric_limits<S>::infinity();
      o.stop_distance_from_onset = o.stop_distance;
      o.stop_time = o.stop_distance;
      return o;
    }
    const S mp = mass * (S(1) + cfg_.mass_margin);
    const S M = mp + cfg_.moving_mass;
    const S W = mp * cfg_.g;
    const S u = v0 < S(0) ? -v0 : S(0);
    const S fb0 = is_finite(brake_force) ? clamp(brake_force, S(0), fb_max) : S(0);
    const S kb = cfg_.brake_factor();
    const S fb0_low = kb * fb0;  // what the brake surely gives now
    const S t_det = (is_finite(time_since_detection) && time_since_detection > S(0))
                        ? time_since_detection
                        : S(0);
    const S dead = cfg_.dead_time() - t_det;
    const S hold = dead > S(0) ? dead : S(0);
    const S left = cfg_.budget - cfg_.distance_margin - height_lost;
    o.planning_mass = mp;
    o.budget_left = left;
    const S a_cap = (kb * fb_max + f2 - W) / M;
    const S a_max = a_cap < cfg_.a_absolute ? a_cap : cfg_.a_absolute;
    o.a_max = a_max;

    const S at_max = total(a_max, u, W, M, fb0_low, hold);
    S a_d = a_max;
    bool cannot = false;
    if (!(at_max <= left)) {
      cannot = true;
      o.status = ArrestStatus::kCannotKeepBudget;
      o.a_required = std::numeric_limits<S>::infinity();
    } else {
      S lo = S(0);
      S hi = a_max > S(0) ? a_max : S(0);
      if (total(lo, u, W, M, fb0_low, hold) <= left) {
        hi = lo;
      } else {
        for (int i = 0; i < cfg_.iterations; ++i) {
          const S mid = S(0.5) * (lo + hi);
          if (total(mid, u, W, M, fb0_low, hold) <= left) {
            hi = mid;
          } else {
            lo = mid;
          }
        }
      }
      o.a_required = hi;
      a_d = hi > cfg_.a_min ? hi : cfg_.a_min;
      if (a_d > a_max) a_d = a_max;
      o.status = hi <= cfg_.a_preferred   ? ArrestStatus::kWithinBudget
                 : hi <= cfg_.a_tolerable ? ArrestStatus::kNeedsTolerable
                                          : ArrestStatus::kNeedsAboveTolerable;
    }
    o.a_d = a_d;
    const S target = W + M * a_d;
    o.force_target = target;
    // The brake is commanded to the target on its calibration (a nominal brake alone gives
    // it); EM2 fills what the brake surely gives now. Past the budget: everything there is,
    // the brake's margin above the declared tolerance included.
    const S fb_cmd = cannot ? fb_max : clamp(target, S(0), fb_max);
    o.brake_force = fb_cmd;
    o.brake_torque = cfg_.r * fb_cmd / cfg_.R2;
    o.em2_force = cannot ? f2 : clamp(target - fb0_low, S(0), f2);
    o.em2_torque = cfg_.r * o.em2_force / cfg_.R2;
    const StopPrediction<S> p = predict(a_d, u, W, M, fb0_low, hold);
    o.stop_distance = p.distance;
    o.stop_time = p.time;
    o.strap_stretch = cfg_.stretch(profile_for(target, fb0_low, hold).f_final);
    o.stop_distance_from_onset = height_lost + p.distance + o.strap_stretch;
    return o;
  }

  /// One control period: plans from `in` and advances the planner's clock and its brake lag
  /// model by `dt` [s]. @rt_safe
  ArrestPlan<S> step(const ArrestPlannerInput<S>& in, S dt) noexcept {
    const S h = (is_finite(dt) && dt > S(0)) ? dt : S(0);
    const S t = (is_finite(in.time_since_detection) && in.time_since_detection >= S(0))
                    ? in.time_since_detection
                    : st_.time;
    const S fb = (is_finite(in.brake_torque) && in.brake_torque >= S(0))
                     ? cfg_.R2 * in.brake_torque / cfg_.r
                     : st_.brake_force_model;
    const ArrestPlan<S> o = plan(in.v0, in.height_lost, in.mass, fb, t);
    // The lag model: the brake holds its force during the dead time, then slews towards the
    // command at force_rate().
    st_.brake_force_command = o.brake_force;
    if (t + h > cfg_.dead_time()) {
      const S active = t >= cfg_.dead_time() ? h : t + h - cfg_.dead_time();
      const S step_max = cfg_.force_rate() * active;
      const S d = o.brake_force - st_.brake_force_model;
      st_.brake_force_model += d > step_max ? step_max : (d < -step_max ? -step_max : d);
    }
    st_.time += h;
    ++st_.periods;
    return o;
  }

  /// The state. @rt_safe
  const ArrestPlannerState<S>& state() const noexcept { return st_; }
  /// The configuration.
  const ArrestPlannerConfig<S>& config() const noexcept { return cfg_; }

  /// The ForceProfile the planner assumes for deceleration `a_d` [m/s^2], planning mass `mp`
  /// [kg], brake force the brake surely gives now `brake_force` [N] (the estimate times
  /// brake_factor()) and remaining dead time `hold` [s]: the brake's capacity and rate count
  /// at brake_factor() of the calibration's. @rt_safe
  ForceProfile<S> profile(S a_d, S mp, S brake_force, S hold) const noexcept {
    const S W = mp * cfg_.g;
    const S M = mp + cfg_.moving_mass;
    return profile_for(W + M * a_d, brake_force, hold);
  }

  /// Predicted drop of the patient from now to the stop at deceleration `a_d` [m/s^2] (the
  /// strap output's stopping distance plus the strap stretch of the force reached), for the
  /// arguments of profile() and the downward speed `speed_down` [m/s]. @rt_safe
  S drop_to_stop(S a_d, S speed_down, S mp, S brake_force, S hold) const noexcept {
    const S W = mp * cfg_.g;
    const S M = mp + cfg_.moving_mass;
    return total(a_d, speed_down, W, M, brake_force, hold);
  }

 private:
  S total(S a, S u, S W, S M, S fb0, S hold) const noexcept {
    const ForceProfile<S> p = profile_for(W + M * a, fb0, hold);
    return predict_stop(u, W, M, p).distance + cfg_.stretch(p.f_final);
  }
  ForceProfile<S> profile_for(S target, S fb0, S hold) const noexcept {
    const S fb_max = cfg_.brake_factor() * cfg_.brake_force_max();
    const S f2 = cfg_.em2_force_max();
    const S reach = fb_max + f2;
    const S f_eff = target < reach ? target : reach;
    ForceProfile<S> p;
    p.hold_time = hold;
    p.rate = cfg_.brake_factor() * cfg_.force_rate();
    p.f_final = f_eff;
    if (f_eff >= fb0) {
      const S now = fb0 + f2;
      p.f_hold = now < f_eff ? now : f_eff;
    } else {
      p.f_hold = fb0;  // brake above target: EM2 idle, the brake slews down
    }
    return p;
  }
  StopPrediction<S> predict(S a, S u, S W, S M, S fb0, S hold) const noexcept {
    return predict_stop(u, W, M, profile_for(W + M * a, fb0, hold));
  }

  ArrestPlannerConfig<S> cfg_{};
  ArrestPlannerState<S> st_{};
};

/// Whether a patient can be arrested within the budget at <= a_tolerable, from a detection
/// (brake open, full dead time ahead): what an Assistance interlock needs.
template <typename S = double>
struct ArrestFeasibility {
  bool feasible = false;  ///< the budget is kept at <= a_tolerable and the brake holds the weight
  bool holds = false;     ///< static brake capacity >= planning weight
  ArrestStatus status = ArrestStatus::kInvalidInput;  ///< the planner's status at detection
  S mass = S(0);                                      ///< mass checked [kg]
  S planning_mass = S(0);                             ///< with the margin [kg]
  S detection_speed = S(0);                           ///< |v0| at detection [m/s]
  S height_lost = S(0);                               ///< height lost at detection [m]
  S budget = S(0);                                    ///< budget - distance_margin [m]
  S a_required = S(0);          ///< lowest deceleration keeping the budget (+inf: none) [m/s^2]
  S a_tolerable = S(0);         ///< the tolerable limit used [m/s^2]
  S distance_preferred = S(0);  ///< from onset at a_preferred [m]
  S distance_tolerable = S(0);  ///< from onset at min(a_tolerable, a_max) [m]
  S distance_max = S(0);        ///< from onset at a_max [m]
  S max_mass = S(0);            ///< largest mass arrestable at <= a_tolerable [kg]

  /// Writes a one-line reason with the numbers into `buf` (like snprintf; returns the length the
  /// full message needs). Not for a control path (formats floating point).
  int format(char* buf, std::size_t size) const noexcept {
    if (status == ArrestStatus::kInvalidInput) {
      return std::snprintf(buf, size, "fall arrest: invalid mass %.6g kg or detection state",
                           static_cast<double>(mass));
    }
    if (!holds) {
      return std::snprintf(buf, size,
                           "fall arrest: the brake cannot hold %.1f kg (with margin %.1f kg); "
                           "largest arrestable mass %.1f kg",
                           static_cast<double>(mass), static_cast<double>(planning_mass),
                           static_cast<double>(max_mass));
    }
    return std::snprintf(
        buf, size,
        "fall arrest %s for %.1f kg: detection at %.2f m/s after %.3f m, stop within %.3f m "
        "needs %.2f m/s^2 (limit %.2f m/s^2); at the limit it uses %.3f m; largest arrestable "
        "mass %.1f kg",
        feasible ? "feasible" : "infeasible", static_cast<double>(mass),
        static_cast<double>(detection_speed), static_cast<double>(height_lost),
        static_cast<double>(budget), static_cast<double>(a_required),
        static_cast<double>(a_tolerable), static_cast<double>(distance_tolerable),
        static_cast<double>(max_mass));
  }
};

/// @cond INTERNAL
namespace detail {
/// Stop distance from onset at deceleration min(a, a_max) from a detection (brake open).
template <typename S>
S arrest_distance_at(const ArrestPlannerConfig<S>& cfg, S mass, S u, S lost, S a) noexcept {
  const ArrestPlanner<S> planner(cfg);
  const S mp = mass * (S(1) + cfg.mass_margin);
  const S M = mp + cfg.moving_mass;
  const S W = mp * cfg.g;
  const S a_cap = (cfg.brake_factor() * cfg.brake_force_max() + cfg.em2_force_max() - W) / M;
  const S a_max = a_cap < cfg.a_absolute ? a_cap : cfg.a_absolute;
  const S aa = a < a_max ? a : a_max;
  return lost + planner.drop_to_stop(aa, u, mp, S(0), cfg.dead_time());
}
}  // namespace detail
/// @endcond

/// Largest patient mass [kg] whose arrest from a detection at `detection_speed` [m/s] (either
/// sign; the magnitude is used) after `height_lost_at_detection` [m] stays within the budget at
/// a deceleration <= `a_limit` [m/s^2] and whose weight the brake holds. Bisection with
/// `cfg.iterations` steps; 0 when not even a vanishing mass fits. @rt_safe
template <typename S>
S max_arrestable_mass(const ArrestPlannerConfig<S>& cfg, S detection_speed,
                      S height_lost_at_detection, S a_limit) noexcept {
  const S u = detection_speed < S(0) ? -detection_speed : detection_speed;
  const S lost = height_lost_at_detection;
  const S left = cfg.budget - cfg.distance_margin;
  if (!(is_finite(u) && is_finite(lost) && is_finite(a_limit))) return S(0);
  const S k = S(1) + cfg.mass_margin;
  // Above this the full capacity (or the static hold) does not exceed the weight.
  const S reach = cfg.brake_factor() * cfg.brake_force_max() + cfg.em2_force_max();
  const S hold = cfg.brake_factor() * cfg.brake_hold_force();
  S hi = (reach < hold ? reach : hold) / (cfg.g * k);
  S lo = S(0);
  const S tiny = hi * S(1e-6);
  if (!(detail::arrest_distance_at(cfg, tiny, u, lost, a_limit) <= left)) return S(0);
  for (int i = 0; i < cfg.iterations; ++i) {
    const S mid = S(0.5) * (lo + hi);
    if (detail::arrest_distance_at(cfg, mid, u, lost, a_limit) <= left) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

/// Worst-case arrest of a patient of `mass` [kg] from a detection at `detection_speed` [m/s]
/// (either sign) after `height_lost_at_detection` [m], brake open, at <= a_tolerable: backs an
/// interlock that refuses Assistance "with a reason and the numbers" (ArrestFeasibility::format).
/// Costs about `iterations^2` closed-form evaluations (for max_mass): call it when the mass is
/// entered or weighed, not every period.
template <typename S>
ArrestFeasibility<S> arrest_feasibility(const ArrestPlannerConfig<S>& cfg, S mass,
                                        S detection_speed, S height_lost_at_detection) noexcept {
  ArrestFeasibility<S> f;
  f.mass = mass;
  f.a_tolerable = cfg.a_tolerable;
  f.budget = cfg.budget - cfg.distance_margin;
  const S u = detection_speed < S(0) ? -detection_speed : detection_speed;
  f.detection_speed = u;
  f.height_lost = height_lost_at_detection;
  f.max_mass = max_arrestable_mass(cfg, detection_speed, height_lost_at_detection, cfg.a_tolerable);
  if (!(is_finite(mass) && mass > S(0) && is_finite(u) && is_finite(height_lost_at_detection))) {
    return f;
  }
  const ArrestPlanner<S> planner(cfg);
  const ArrestPlan<S> p = planner.plan(-u, height_lost_at_detection, mass, S(0), S(0));
  f.status = p.status;
  f.planning_mass = p.planning_mass;
  f.a_required = p.a_required;
  f.holds = p.planning_mass * cfg.g <= cfg.brake_factor() * cfg.brake_hold_force();
  f.distance_preferred =
      detail::arrest_distance_at(cfg, mass, u, height_lost_at_detection, cfg.a_preferred);
  f.distance_tolerable =
      detail::arrest_distance_at(cfg, mass, u, height_lost_at_detection, cfg.a_tolerable);
  f.distance_max = detail::arrest_distance_at(cfg, mass, u, height_lost_at_detection, p.a_max);
  f.feasible = f.holds && f.distance_tolerable <= f.budget;
  return f;
}

}  // namespace dualmotor
