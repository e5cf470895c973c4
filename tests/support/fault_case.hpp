// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The fault-injection campaign's framework (issue 13): a named, data-driven case (what is
/// injected and what must follow), the outcome measured in a run, a checker whose message says
/// what was expected and what came, and the measured row for docs/reliability.md.
///
/// A case file declares a table of FaultCase, runs each through the lift's real code path (the
/// simulator or the virtual prototype behind the Actuator seam, the one ControlLoop, the
/// LiftController), feeds every control period to a FaultTrace, and ends with
///
///     const FaultOutcome out = trace.outcome(controller.status());
///     INFO(describe(c, out));
///     const std::string err = check(c, out);
///     emit_row(c, out, err.empty());   // DUALMOTOR_FAULT_TABLE=<file>: appends the row
///     if (!err.empty()) FAIL(err);
///
/// Definitions (the same for every case, stated once in docs/reliability.md):
/// - "safe command": SPEC §9's safe state, brake at its full angle, EM1 in velocity mode at 0 and
///   EM2 torque 0 (is_safe_command(), against safe_command_for() of the configuration);
/// - time to safe state: from the injection to the start of the first period whose command is
///   the safe command [s];
/// - height lost: the true output (strap) position at the injection minus its lowest value from
///   the injection to the end of the run, >= 0 [m];
/// - rise: the highest true output position after the injection minus the one at the injection,
///   >= 0 [m] ("no upward motion" cases);
/// - peak deceleration: the largest magnitude of the acceleration of the speed given to
///   FaultTrace::period() after the injection, each value the mean over a window of
///   `accel_window` seconds, so that one physics sample of strap ringing is not counted as what
///   a patient feels [m/s^2]. The caller says which speed: test_fault_campaign.cpp gives the
///   patient's centre of mass, test_fault_campaign_devices.cpp the strap at the drum.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <dualmotor/actuator.hpp>
#include <dualmotor/control/fsm.hpp>
#include <dualmotor/control/lift_controller.hpp>
#include <dualmotor/control/lift_model.hpp>
#include <dualmotor/control/safety.hpp>

namespace dualmotor::test {

/// "No limit" for the expectation fields below.
inline constexpr double kNoLimit = std::numeric_limits<double>::infinity();

/// A closed interval a measured value must lie in (unchecked when `check` is false).
struct Bounds {
  bool check = false;  ///< false: any value
  double min = -kNoLimit;
  double max = kNoLimit;
};

/// [lo, hi] as Bounds.
inline Bounds within(double lo, double hi) { return Bounds{true, lo, hi}; }

/// What must follow an injection.
struct FaultExpectation {
  Mode end_mode = Mode::kFault;          ///< mode at the end of the run
  FaultCause cause = FaultCause::kNone;  ///< latched cause at the end (kNone: nothing latched)
  Bounds value{};                        ///< the latched fault's value must lie here
  Bounds limit{};                        ///< the latched fault's limit must lie here
  double max_time_to_safe = kNoLimit;    ///< injection -> first safe command [s] (finite: required)
  double max_height_lost = kNoLimit;     ///< height lost after the injection [m]
  double max_rise = kNoLimit;            ///< upward motion after the injection [m]
  double max_peak_decel = kNoLimit;      ///< peak output deceleration after the injection [m/s^2]
  bool safe_held_to_end = false;         ///< once safe, every later command is the safe command
  bool never_safe = false;               ///< the safe command must never be given (no false trip)
  bool command_finite = true;            ///< every command of the run finite (always expected)
  const char* hazard = nullptr;          ///< a documented known hazard: the row says so
};

/// One case of the campaign.
struct FaultCase {
  const char* name;         ///< "NN short name", two-digit case number first ("01 load cell NaN")
  const char* injected;     ///< what is injected, in words (the table's "injected" column)
  FaultExpectation expect;  ///< what must follow
};

/// What a run measured.
struct FaultOutcome {
  bool injected = false;  ///< the injection happened during the run
  Mode end_mode = Mode::kTransfer;
  SafetyFault fault{};             ///< latched fault at the end
  bool reached_safe = false;       ///< a safe command was given after the injection
  double time_to_safe = kNoLimit;  ///< injection -> first safe command [s]
  bool safe_held = false;          ///< every command after the first safe one was safe
  double height_lost = 0.0;        ///< [m], see the file comment
  double rise = 0.0;               ///< [m]
  double peak_decel = 0.0;         ///< [m/s^2]
  bool all_finite = true;          ///< every command finite
  long periods = 0;                ///< periods observed
  std::string note;                ///< free text for the table (e.g. "refused: overload")
};

/// True when `c` is SPEC §9's safe command for `cfg` (brake at full angle, EM1 velocity 0, EM2
/// torque 0); exact comparisons, since the output stage emits the safe command verbatim.
template <typename S>
bool is_safe_command(const Command<S>& c, const LiftConfig<S>& cfg) {
  const Command<S> s = safe_command_for(cfg);
  return c.em1_mode == Em1Mode::kVelocity && c.em1_velocity == S(0) && c.em2_torque == S(0) &&
         c.brake_angle == s.brake_angle;
}

/// Collects the outcome from the periods of one run.
///
/// Call `period()` for every control period (before and after the injection) with the period's
/// time [s], whether its command is the safe one, whether it is finite, and the true output
/// position x0 [m] and a true speed v0 [m/s] whose acceleration is the deceleration figure (the
/// simulator's truth; for a device-level run the virtual prototype's plant). Call `inject(t)` at
/// the instant the fault is injected.
class FaultTrace {
 public:
  /// `accel_window`: averaging window of the deceleration [s] (>= one period).
  explicit FaultTrace(double accel_window = 0.02) : window_(accel_window) {}

  /// The fault is injected at time `t` [s] (the output position at the next period is the
  /// reference of height lost and rise).
  void inject(double t) {
    injected_ = true;
    t_inject_ = t;
    ref_pending_ = true;
  }

  /// One control period (see the class comment).
  void period(double t, bool safe, bool finite, double x0, double v0) {
    ++periods_;
    all_finite_ = all_finite_ && finite;
    if (!injected_) {
      safe_before_ = safe;
      return;
    }
    if (ref_pending_) {
      x_ref_ = x0;
      x_min_ = x0;
      x_max_ = x0;
      ref_pending_ = false;
    }
    x_min_ = std::min(x_min_, x0);
    x_max_ = std::max(x_max_, x0);
    if (safe && !reached_safe_) {
      reached_safe_ = true;
      t_safe_ = t;
      held_ = true;
    } else if (reached_safe_ && !safe) {
      held_ = false;
    }
    ts_.push_back(t);
    vs_.push_back(v0);
  }

  /// The outcome, with the controller's final status.
  template <typename S>
  FaultOutcome outcome(const LiftStatus<S>& st) const {
    FaultOutcome o;
    o.injected = injected_;
    o.end_mode = st.mode;
    o.fault = st.fault;
    o.reached_safe = reached_safe_;
    o.time_to_safe = reached_safe_ ? std::max(0.0, t_safe_ - t_inject_) : kNoLimit;
    o.safe_held = reached_safe_ && held_;
    o.height_lost = injected_ && !ref_pending_ ? std::max(0.0, x_ref_ - x_min_) : 0.0;
    o.rise = injected_ && !ref_pending_ ? std::max(0.0, x_max_ - x_ref_) : 0.0;
    o.peak_decel = peak_accel();
    o.all_finite = all_finite_;
    o.periods = periods_;
    return o;
  }

  /// The safe command was being given when the injection happened.
  bool safe_before() const { return safe_before_; }

 private:
  double peak_accel() const {
    double peak = 0.0;
    std::size_t j = 0;
    for (std::size_t i = 0; i < ts_.size(); ++i) {
      while (j < ts_.size() && ts_[j] - ts_[i] < window_ - 1e-9) ++j;
      if (j >= ts_.size()) break;
      const double a = (vs_[j] - vs_[i]) / (ts_[j] - ts_[i]);
      peak = std::max(peak, std::abs(a));
    }
    return peak;
  }

  double window_;
  bool injected_ = false;
  bool ref_pending_ = false;
  double t_inject_ = 0.0;
  double x_ref_ = 0.0, x_min_ = 0.0, x_max_ = 0.0;
  bool reached_safe_ = false, held_ = false, safe_before_ = false, all_finite_ = true;
  double t_safe_ = 0.0;
  long periods_ = 0;
  std::vector<double> ts_, vs_;
};

namespace detail {
/// `v` with `digits` decimals, then `unit`.
inline std::string fixed(double v, int digits, const char* unit = "") {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f%s", digits, v, unit);
  return b;
}
/// `v` with `digits` significant digits, then `unit`.
inline std::string general(double v, int digits, const char* unit = "") {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g%s", digits, v, unit);
  return b;
}
inline std::string fault_text(const SafetyFault& f) {
  if (!f.active()) return "none";
  char b[160];
  std::snprintf(b, sizeof b, "%s (value %.4g, limit %.4g)", to_string(f.cause),
                static_cast<double>(f.value), static_cast<double>(f.limit));
  return b;
}
inline std::string bounds_text(const Bounds& b) {
  return "[" + general(b.min, 4) + ", " + general(b.max, 4) + "]";
}
inline bool in(const Bounds& b, double v) { return !b.check || (v >= b.min && v <= b.max); }
}  // namespace detail

/// One line with everything measured (for INFO()).
inline std::string describe(const FaultCase& c, const FaultOutcome& o) {
  std::string s = std::string(c.name) + ": mode " + to_string(o.end_mode) + ", cause " +
                  detail::fault_text(o.fault);
  s += ", time to safe " + (o.reached_safe ? detail::fixed(o.time_to_safe, 4, " s") : "never");
  s += o.safe_held ? " (held)" : "";
  s += ", height lost " + detail::fixed(o.height_lost, 4, " m") + ", rise " +
       detail::fixed(o.rise, 4, " m") + ", peak decel " + detail::fixed(o.peak_decel, 3, " m/s^2");
  if (!o.note.empty()) s += ", " + o.note;
  return s;
}

/// Checks `o` against `c.expect`. @return "" when every expectation holds, otherwise one
/// "expected ... / got ..." line per violated expectation, prefixed with the case name.
inline std::string check(const FaultCase& c, const FaultOutcome& o) {
  const FaultExpectation& e = c.expect;
  std::string err;
  const auto fail = [&](const std::string& expected, const std::string& got) {
    err += std::string(c.name) + ": expected " + expected + " / got " + got + "\n";
  };
  if (!o.injected) fail("the fault to be injected during the run", "no injection");
  if (o.end_mode != e.end_mode) {
    fail(std::string("end mode ") + to_string(e.end_mode), to_string(o.end_mode));
  }
  if (o.fault.cause != e.cause) {
    fail(std::string("latched cause ") + to_string(e.cause), detail::fault_text(o.fault));
  } else if (e.cause != FaultCause::kNone) {
    const double v = static_cast<double>(o.fault.value), l = static_cast<double>(o.fault.limit);
    if (!detail::in(e.value, v)) {
      fail("fault value in " + detail::bounds_text(e.value), detail::general(v, 6));
    }
    if (!detail::in(e.limit, l)) {
      fail("fault limit in " + detail::bounds_text(e.limit), detail::general(l, 6));
    }
  }
  if (std::isfinite(e.max_time_to_safe)) {
    if (!o.reached_safe) {
      fail("safe command within " + detail::general(e.max_time_to_safe, 4, " s"), "never");
    } else if (o.time_to_safe > e.max_time_to_safe) {
      fail("safe command within " + detail::general(e.max_time_to_safe, 4, " s"),
           detail::general(o.time_to_safe, 4, " s"));
    }
  }
  if (e.safe_held_to_end && !o.safe_held) {
    fail("the safe command held to the end",
         o.reached_safe ? "a later command was not the safe one" : "never safe");
  }
  if (e.never_safe && o.reached_safe) {
    fail("no safe command (no false trip)",
         "safe after " + detail::general(o.time_to_safe, 4, " s"));
  }
  if (o.height_lost > e.max_height_lost) {
    fail("height lost <= " + detail::general(e.max_height_lost, 4, " m"),
         detail::general(o.height_lost, 4, " m"));
  }
  if (o.rise > e.max_rise) {
    fail("rise <= " + detail::general(e.max_rise, 4, " m"), detail::general(o.rise, 4, " m"));
  }
  if (o.peak_decel > e.max_peak_decel) {
    fail("peak deceleration <= " + detail::general(e.max_peak_decel, 4, " m/s^2"),
         detail::general(o.peak_decel, 4, " m/s^2"));
  }
  if (e.command_finite && !o.all_finite) fail("every command finite", "a non-finite command");
  return err;
}

/// Appends the measured markdown row of `c` to the file named by DUALMOTOR_FAULT_TABLE (nothing
/// when unset). Columns: case, injected, end state, cause (value / limit), time to safe state
/// [s], height lost [m], peak deceleration [m/s^2], result. scripts/fault_table.sh collects
/// the rows of every case binary into docs/reliability.md. Emit once per case (e.g. only from
/// the double run of a float/double test). @return false when the file cannot be written.
inline bool emit_row(const FaultCase& c, const FaultOutcome& o, bool passed) {
  const char* path = std::getenv("DUALMOTOR_FAULT_TABLE");
  if (path == nullptr || *path == '\0') return true;
  std::FILE* f = std::fopen(path, "a");
  if (f == nullptr) return false;
  std::string end = to_string(o.end_mode);
  if (!o.note.empty()) end += "; " + o.note;
  const std::string cause = detail::fault_text(o.fault);
  const std::string t = o.reached_safe ? detail::fixed(o.time_to_safe, 3) : "never";
  std::string result = passed ? "pass" : "FAIL";
  if (c.expect.hazard != nullptr) result += " (known hazard: " + std::string(c.expect.hazard) + ")";
  const int n = std::fprintf(f, "| %s | %s | %s | %s | %s | %.3f | %.2f | %s |\n", c.name,
                             c.injected, end.c_str(), cause.c_str(), t.c_str(), o.height_lost,
                             o.peak_decel, result.c_str());
  const bool closed = std::fclose(f) == 0;
  return n > 0 && closed;
}

}  // namespace dualmotor::test
