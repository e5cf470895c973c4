// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The lift's mode state machine (SPEC §5, paper Fig. "stateMachine"): one constexpr transition
/// table used by the code and rendered into docs/fsm.mmd, guards that refuse with a reason and
/// the numbers, and a heap-free message formatter.

#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "dualmotor/core/capabilities.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// Operating modes of the lift.
enum class Mode : std::uint8_t {
  kTransfer = 0,      ///< HF: brake closed, EM1 moves the patient on the operator's command
  kAssistance = 1,    ///< HS: brake open, EM2 controls the unloading force
  kFallArrest = 2,    ///< a fall was detected: brake + EM2 + EM1 stop the patient
  kFallRecovery = 3,  ///< HF: EM1 lifts the patient back to the detection height
  kFault = 4,         ///< safe hold: brake closed, EM1 holding at zero speed, EM2 torque 0
};
/// Number of Mode values.
inline constexpr int kModeCount = 5;

/// Events: operator requests and measurement-derived events.
enum class Event : std::uint8_t {
  kUp = 0,                  ///< operator: move up (Transfer)
  kDown = 1,                ///< operator: move down (Transfer)
  kStop = 2,                ///< operator: stop (Transfer: stop moving; Assistance/Recovery: hold)
  kSwitchToAssistance = 3,  ///< operator: Transfer -> Assistance
  kSwitchToTransfer = 4,    ///< operator: Assistance -> Transfer
  kSetUnloadingForce = 5,   ///< operator: new unloading force (value [N])
  kSetPatientMass = 6,      ///< operator: enter the patient mass by hand (value [kg])
  kReset = 7,               ///< operator: leave Fault once its cause is gone
  kFallDetected = 8,        ///< measurement: the fall detector fired
  kEm2Stopped = 9,          ///< measurement: EM2 stopped during the arrest (brake sticks)
  kAtRest = 10,             ///< measurement: the output is at rest after the arrest
  kRecoveryDone = 11,       ///< measurement: the output is back at the detection height
  kFaultRaised = 12,        ///< measurement: the safety monitor latched a fault
};
/// Number of Event values.
inline constexpr int kEventCount = 13;

/// Guard evaluated before a transition.
enum class Guard : std::uint8_t {
  kNone = 0,               ///< always allowed
  kAssistanceAllowed = 1,  ///< strap load within HS capacity, mass known, in range and within
                           ///< the brake's capacity, output (nearly) still
  kTransferAllowed = 2,    ///< strap load within what the closed brake and EM1 hold
  kUnloadingInRange = 3,   ///< requested unloading force within [0, HS capacity]
  kMassInRange = 4,        ///< entered patient mass within [mass_min, mass_max]
  kFaultCleared = 5,       ///< the fault's cause is no longer present
};

/// One row of the transition table.
struct Transition {
  Mode from;    ///< state the row applies to
  Event event;  ///< event that triggers it
  Guard guard;  ///< condition checked first
  Mode to;      ///< state after the transition (may equal `from`: an internal transition)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings). `from` and `to` are named `from_mode` and `to_mode` (`from` is a Python
  /// keyword). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("from_mode", &Transition::from, "-", "state the row applies to");
    v("event", &Transition::event, "-", "event that triggers it");
    v("guard", &Transition::guard, "-", "condition checked first");
    v("to_mode", &Transition::to, "-",
      "state after the transition (may equal from_mode: an internal transition)");
  }
};

/// The transition table. Any (mode, event) pair not listed is refused (kNotAllowedInMode, or
/// kAlreadyInMode for a request of the current mode). Rendered by write_mermaid().
inline constexpr Transition kTransitions[] = {
    {Mode::kTransfer, Event::kUp, Guard::kNone, Mode::kTransfer},
    {Mode::kTransfer, Event::kDown, Guard::kNone, Mode::kTransfer},
    {Mode::kTransfer, Event::kStop, Guard::kNone, Mode::kTransfer},
    {Mode::kTransfer, Event::kSwitchToAssistance, Guard::kAssistanceAllowed, Mode::kAssistance},
    {Mode::kTransfer, Event::kSetUnloadingForce, Guard::kUnloadingInRange, Mode::kTransfer},
    {Mode::kTransfer, Event::kSetPatientMass, Guard::kMassInRange, Mode::kTransfer},
    {Mode::kTransfer, Event::kFaultRaised, Guard::kNone, Mode::kFault},
    {Mode::kAssistance, Event::kStop, Guard::kTransferAllowed, Mode::kTransfer},
    {Mode::kAssistance, Event::kSwitchToTransfer, Guard::kTransferAllowed, Mode::kTransfer},
    {Mode::kAssistance, Event::kSetUnloadingForce, Guard::kUnloadingInRange, Mode::kAssistance},
    {Mode::kAssistance, Event::kFallDetected, Guard::kNone, Mode::kFallArrest},
    {Mode::kAssistance, Event::kFaultRaised, Guard::kNone, Mode::kFault},
    {Mode::kFallArrest, Event::kEm2Stopped, Guard::kNone, Mode::kFallArrest},
    {Mode::kFallArrest, Event::kAtRest, Guard::kNone, Mode::kFallRecovery},
    {Mode::kFallArrest, Event::kFaultRaised, Guard::kNone, Mode::kFault},
    {Mode::kFallRecovery, Event::kStop, Guard::kNone, Mode::kTransfer},
    {Mode::kFallRecovery, Event::kRecoveryDone, Guard::kNone, Mode::kTransfer},
    {Mode::kFallRecovery, Event::kFaultRaised, Guard::kNone, Mode::kFault},
    {Mode::kFault, Event::kStop, Guard::kNone, Mode::kFault},
    {Mode::kFault, Event::kReset, Guard::kFaultCleared, Mode::kTransfer},
    {Mode::kFault, Event::kFaultRaised, Guard::kNone, Mode::kFault},
};
/// Number of rows of kTransitions.
inline constexpr std::size_t kTransitionCount = sizeof(kTransitions) / sizeof(kTransitions[0]);

/// Name of a mode ("Transfer", ...).
constexpr const char* to_string(Mode m) noexcept {
  switch (m) {
    case Mode::kTransfer:
      return "Transfer";
    case Mode::kAssistance:
      return "Assistance";
    case Mode::kFallArrest:
      return "FallArrest";
    case Mode::kFallRecovery:
      return "FallRecovery";
    case Mode::kFault:
      return "Fault";
  }
  return "?";
}
/// Name of an event ("SwitchToAssistance", ...).
constexpr const char* to_string(Event e) noexcept {
  switch (e) {
    case Event::kUp:
      return "Up";
    case Event::kDown:
      return "Down";
    case Event::kStop:
      return "Stop";
    case Event::kSwitchToAssistance:
      return "SwitchToAssistance";
    case Event::kSwitchToTransfer:
      return "SwitchToTransfer";
    case Event::kSetUnloadingForce:
      return "SetUnloadingForce";
    case Event::kSetPatientMass:
      return "SetPatientMass";
    case Event::kReset:
      return "Reset";
    case Event::kFallDetected:
      return "FallDetected";
    case Event::kEm2Stopped:
      return "Em2Stopped";
    case Event::kAtRest:
      return "AtRest";
    case Event::kRecoveryDone:
      return "RecoveryDone";
    case Event::kFaultRaised:
      return "FaultRaised";
  }
  return "?";
}
/// Name of a guard ("assistance_allowed", ...).
constexpr const char* to_string(Guard g) noexcept {
  switch (g) {
    case Guard::kNone:
      return "none";
    case Guard::kAssistanceAllowed:
      return "assistance_allowed";
    case Guard::kTransferAllowed:
      return "transfer_allowed";
    case Guard::kUnloadingInRange:
      return "unloading_in_range";
    case Guard::kMassInRange:
      return "mass_in_range";
    case Guard::kFaultCleared:
      return "fault_cleared";
  }
  return "?";
}

/// The row for (`from`, `event`), or nullptr when the table has none.
constexpr const Transition* find_transition(Mode from, Event event) noexcept {
  for (const Transition& t : kTransitions) {
    if (t.from == from && t.event == event) return &t;
  }
  return nullptr;
}

/// Why a request was refused.
enum class RefusalCode : std::uint8_t {
  kNone = 0,                 ///< not refused
  kNotAllowedInMode = 1,     ///< the table has no row for this event in this mode
  kAlreadyInMode = 2,        ///< a switch to the current mode
  kStrapLoadExceedsHs = 3,   ///< strap load (value) above the HS line's continuous capacity
  kMassUnknown = 4,          ///< no valid patient mass (weighing or operator entry)
  kMassExceedsBrake = 5,     ///< patient weight m g (value) above the brake's capacity (limit)
  kOutputMoving = 6,         ///< |v0| (value) above the speed allowed for a mode change
  kLoadExceedsHold = 7,      ///< strap load (value) above what brake + EM1 hold (limit)
  kUnloadingOutOfRange = 8,  ///< unloading force (value) outside [lo, limit]
  kMassOutOfRange = 9,       ///< patient mass (value) outside [lo, limit]
  kFaultPersists = 10,       ///< the fault's cause is still present (value vs limit)
  kArrestInfeasible = 11,    ///< a fall of this mass (value [kg]) could not be arrested within
                             ///< the height budget at the tolerable deceleration; limit = the
                             ///< largest mass that could [kg], lo = the distance needed [m]
  kInvalidRequest = 12,      ///< the request code is not a Request value (value = the code)
};

/// Name of a refusal code.
constexpr const char* to_string(RefusalCode c) noexcept {
  switch (c) {
    case RefusalCode::kNone:
      return "none";
    case RefusalCode::kNotAllowedInMode:
      return "not_allowed_in_mode";
    case RefusalCode::kAlreadyInMode:
      return "already_in_mode";
    case RefusalCode::kStrapLoadExceedsHs:
      return "strap_load_exceeds_hs";
    case RefusalCode::kMassUnknown:
      return "mass_unknown";
    case RefusalCode::kMassExceedsBrake:
      return "mass_exceeds_brake";
    case RefusalCode::kOutputMoving:
      return "output_moving";
    case RefusalCode::kLoadExceedsHold:
      return "load_exceeds_hold";
    case RefusalCode::kUnloadingOutOfRange:
      return "unloading_out_of_range";
    case RefusalCode::kMassOutOfRange:
      return "mass_out_of_range";
    case RefusalCode::kFaultPersists:
      return "fault_persists";
    case RefusalCode::kArrestInfeasible:
      return "arrest_infeasible";
    case RefusalCode::kInvalidRequest:
      return "invalid_request";
  }
  return "?";
}

/// A refused request: the reason and the numbers behind it.
struct Refusal {
  RefusalCode code = RefusalCode::kNone;  ///< reason
  Event event = Event::kStop;             ///< the refused event
  Mode mode = Mode::kTransfer;            ///< the mode it was refused in
  float value = 0.0f;                     ///< the offending quantity (units per code: N, kg, m/s)
  float limit = 0.0f;                     ///< the limit it violated (upper end for ranges)
  float lo = 0.0f;                        ///< lower end, for range refusals (per code)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("code", &Refusal::code, "-", "reason");
    v("event", &Refusal::event, "-", "the refused event");
    v("mode", &Refusal::mode, "-", "the mode it was refused in");
    v("value", &Refusal::value, "-", "the offending quantity (units per code: N, kg, m/s)");
    v("limit", &Refusal::limit, "-", "the limit it violated (upper end for ranges)");
    v("lo", &Refusal::lo, "-", "lower end, for range refusals (per code)");
  }

  /// True when this is a refusal (code != kNone).
  constexpr bool refused() const noexcept { return code != RefusalCode::kNone; }

  /// Writes a one-line message, e.g. "strap load 702 N exceeds the HS line's 579 N capacity",
  /// into `buf` (no heap). Host-side (uses snprintf); the firmware reports the code and numbers
  /// and leaves the text to the host. @return the length the full message needs, like snprintf.
  int format(char* buf, std::size_t size) const noexcept {
    const double fv = static_cast<double>(this->value);
    const double fl = static_cast<double>(this->limit);
    const double flo = static_cast<double>(this->lo);
    switch (code) {
      case RefusalCode::kNone:
        return std::snprintf(buf, size, "accepted");
      case RefusalCode::kNotAllowedInMode:
        return std::snprintf(buf, size, "%s is not accepted in %s mode", to_string(event),
                             to_string(mode));
      case RefusalCode::kAlreadyInMode:
        return std::snprintf(buf, size, "%s refused: already in %s mode", to_string(event),
                             to_string(mode));
      case RefusalCode::kStrapLoadExceedsHs:
        return std::snprintf(buf, size, "strap load %.0f N exceeds the HS line's %.0f N capacity",
                             fv, fl);
      case RefusalCode::kMassUnknown:
        return std::snprintf(buf, size,
                             "patient mass unknown: weigh the patient (output still in Transfer) "
                             "or enter the mass");
      case RefusalCode::kMassExceedsBrake:
        return std::snprintf(buf, size,
                             "patient weight %.0f N exceeds the brake's %.0f N capacity: a fall "
                             "could not be arrested",
                             fv, fl);
      case RefusalCode::kOutputMoving:
        return std::snprintf(buf, size,
                             "output moving at %.3f m/s, faster than the %.3f m/s allowed for a "
                             "mode change",
                             fv, fl);
      case RefusalCode::kLoadExceedsHold:
        return std::snprintf(buf, size,
                             "strap load %.0f N exceeds the %.0f N the closed brake and EM1 hold",
                             fv, fl);
      case RefusalCode::kUnloadingOutOfRange:
        return std::snprintf(buf, size, "unloading force %.1f N outside [%.0f, %.0f] N", fv, flo,
                             fl);
      case RefusalCode::kMassOutOfRange:
        return std::snprintf(buf, size, "patient mass %.1f kg outside [%.0f, %.0f] kg", fv, flo,
                             fl);
      case RefusalCode::kFaultPersists:
        return std::snprintf(buf, size,
                             "reset refused: the fault's cause is still present (%.6g, limit "
                             "%.6g)",
                             fv, fl);
      case RefusalCode::kArrestInfeasible:
        return std::snprintf(buf, size,
                             "a fall of %.1f kg could not be arrested within the height budget at "
                             "the tolerable deceleration (needs %.3f m; at most %.1f kg with this "
                             "brake and servo)",
                             fv, flo, fl);
      case RefusalCode::kInvalidRequest:
        return std::snprintf(buf, size, "request code %.0f is not a valid request", fv);
    }
    return std::snprintf(buf, size, "unknown refusal");
  }
};

/// What a person tunes in the guards (the limits that follow from the actuator are FsmLimits).
template <typename S = double>
struct FsmConfig {
  S max_switch_speed = S(0.05);  ///< |v0| allowed when entering Assistance [m/s]
  S mass_min = S(20);            ///< lightest patient the lift accepts [kg]
  S mass_max = S(272);           ///< heaviest patient (transfer requirement) [kg]; the limit in
                                 ///< use is min(mass_max, what the HF line lifts)

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "max_switch_speed", max_switch_speed, 0.0, 1.0);
    v.range(section, "mass_min", mass_min, 1.0, 500.0, false, false);
    v.range(section, "mass_max", mass_max, mass_min, 1000.0, true, false,
            "must exceed mass_min and be at most 1000 kg");
  }
  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v;
    validate(v, "fsm");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("max_switch_speed", &FsmConfig::max_switch_speed, "m/s",
      "|v0| allowed when entering Assistance");
    v("mass_min", &FsmConfig::mass_min, "kg", "lightest patient the lift accepts");
    v("mass_max", &FsmConfig::mass_max, "kg",
      "heaviest patient (transfer requirement); the limit in use is min(mass_max, what the HF line "
      "lifts)");
  }
};

/// Limits the guards use that follow from the actuator: derived once (FsmLimits::for_actuator,
/// done by LiftModel for the lift), never tuned by hand.
template <typename S = double>
struct FsmLimits {
  S hs_capacity = S(580.5);     ///< HS line's continuous force R2 tau2_cont / r [N]
  S hold_capacity = S(3118.2);  ///< min(HF max force, static brake force) [N]
  S brake_force = S(2700);      ///< kinetic brake force R2 tau_B,max / r [N]
  S mass_max = S(272);          ///< min(FsmConfig::mass_max, HF max force / g) [kg]
  S g = kGravity<S>;            ///< gravitational acceleration (the actuator's) [m/s^2]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("hs_capacity", &FsmLimits::hs_capacity, "N", "HS line's continuous force R2 tau2_cont / r");
    v("hold_capacity", &FsmLimits::hold_capacity, "N", "min(HF max force, static brake force)");
    v("brake_force", &FsmLimits::brake_force, "N", "kinetic brake force R2 tau_B,max / r");
    v("mass_max", &FsmLimits::mass_max, "kg", "min(FsmConfig::mass_max, HF max force / g)");
    v("g", &FsmLimits::g, "m/s^2", "gravitational acceleration (the actuator's)");
  }

  /// Limits for actuator `p` and tuning `cfg`. HS capacity uses EM2's CONTINUOUS torque: the
  /// strap load in Assistance is held for minutes, and the peak torque is only available for
  /// short transients.
  static FsmLimits for_actuator(const ActuatorParams<S>& p,
                                const FsmConfig<S>& cfg = FsmConfig<S>{}) noexcept {
    const Capabilities<S> c = capabilities(p);
    FsmLimits f;
    f.hs_capacity = c.hs_nominal_force;
    f.brake_force = c.brake_max_force;
    const S hold = c.brake_max_force * p.brake.static_ratio;
    f.hold_capacity = hold < c.hf_max_force ? hold : c.hf_max_force;
    f.g = p.g;
    const S m_hf = c.hf_max_force / p.g;
    f.mass_max = m_hf < cfg.mass_max ? m_hf : cfg.mass_max;
    return f;
  }
};

/// The measured and requested quantities the guards look at.
template <typename S = double>
struct GuardInputs {
  S strap_force = S(0);         ///< newest load-cell value [N]
  S v0 = S(0);                  ///< output speed [m/s]
  S mass = S(0);                ///< patient mass in use [kg]
  bool mass_known = false;      ///< true when `mass` comes from a valid weighing or entry
  S value = S(0);               ///< the request's value (unloading force [N], mass [kg])
  bool fault_present = false;   ///< the safety monitor still sees a cause
  S fault_value = S(0);         ///< that cause's value (for the message)
  S fault_limit = S(0);         ///< that cause's limit (for the message)
  bool arrest_checked = false;  ///< the fall-arrest interlock evaluated `mass` (see below)
  bool arrest_feasible = true;  ///< a fall of `mass` can be arrested within the budget
  S arrest_distance = S(0);     ///< distance it would need at the tolerable deceleration [m]
  S arrest_max_mass = S(0);     ///< largest mass that can be arrested within the budget [kg]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("strap_force", &GuardInputs::strap_force, "N", "newest load-cell value");
    v("v0", &GuardInputs::v0, "m/s", "output speed");
    v("mass", &GuardInputs::mass, "kg", "patient mass in use");
    v("mass_known", &GuardInputs::mass_known, "-",
      "true when `mass` comes from a valid weighing or entry");
    v("value", &GuardInputs::value, "kg", "the request's value (unloading force [N], mass)");
    v("fault_present", &GuardInputs::fault_present, "-", "the safety monitor still sees a cause");
    v("fault_value", &GuardInputs::fault_value, "-", "that cause's value (for the message)");
    v("fault_limit", &GuardInputs::fault_limit, "-", "that cause's limit (for the message)");
    v("arrest_checked", &GuardInputs::arrest_checked, "-",
      "the fall-arrest interlock evaluated `mass` (see below)");
    v("arrest_feasible", &GuardInputs::arrest_feasible, "-",
      "a fall of `mass` can be arrested within the budget");
    v("arrest_distance", &GuardInputs::arrest_distance, "m",
      "distance it would need at the tolerable deceleration");
    v("arrest_max_mass", &GuardInputs::arrest_max_mass, "kg",
      "largest mass that can be arrested within the budget");
  }
};

/// Result of ModeFsm::handle().
struct FsmOutcome {
  bool accepted = false;        ///< the transition was taken
  Mode from = Mode::kTransfer;  ///< mode before
  Mode to = Mode::kTransfer;    ///< mode after (== from when refused)
  Refusal refusal{};            ///< why not (code kNone when accepted)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("accepted", &FsmOutcome::accepted, "-", "the transition was taken");
    v("from_mode", &FsmOutcome::from, "-", "mode before");
    v("to_mode", &FsmOutcome::to, "-", "mode after (== from when refused)");
    v("refusal", &FsmOutcome::refusal, "-", "why not (code kNone when accepted)");
  }
};

/// The mode state machine: looks the (mode, event) pair up in kTransitions, evaluates the guard
/// and moves. Pure logic: the actions (brake, motors) belong to LiftController.
template <typename S = double>
class ModeFsm {
 public:
  /// Uses the prototype's limits.
  ModeFsm() noexcept = default;
  /// Uses tuning `cfg` (should validate) and the actuator's `limits`.
  ModeFsm(const FsmConfig<S>& cfg, const FsmLimits<S>& limits) noexcept : cfg_(cfg), lim_(limits) {}
  /// Sets the mode to `m` (Transfer: the power-up mode).
  void reset(Mode m = Mode::kTransfer) noexcept { mode_ = m; }
  /// Current mode.
  Mode mode() const noexcept { return mode_; }
  /// The tuning.
  const FsmConfig<S>& config() const noexcept { return cfg_; }
  /// The limits derived from the actuator.
  const FsmLimits<S>& limits() const noexcept { return lim_; }

  /// Handles `event` with guard inputs `in`. @rt_safe
  FsmOutcome handle(Event event, const GuardInputs<S>& in) noexcept {
    FsmOutcome o;
    o.from = mode_;
    o.to = mode_;
    const Transition* t = find_transition(mode_, event);
    if (t == nullptr) {
      const bool already = (event == Event::kSwitchToAssistance && mode_ == Mode::kAssistance) ||
                           (event == Event::kSwitchToTransfer && mode_ == Mode::kTransfer);
      o.refusal = make(already ? RefusalCode::kAlreadyInMode : RefusalCode::kNotAllowedInMode,
                       event, 0, 0, 0);
      return o;
    }
    o.refusal = check(t->guard, event, in);
    if (o.refusal.refused()) return o;
    o.accepted = true;
    mode_ = t->to;
    o.to = mode_;
    return o;
  }

  /// Evaluates guard `g` for `event` in the current mode; code kNone when it passes. @rt_safe
  Refusal check(Guard g, Event event, const GuardInputs<S>& in) const noexcept {
    const float F = static_cast<float>(in.strap_force);
    switch (g) {
      case Guard::kNone:
        break;
      case Guard::kAssistanceAllowed: {
        // NaN-safe: every comparison is written so that NaN refuses.
        if (!(in.strap_force <= lim_.hs_capacity)) {
          return make(RefusalCode::kStrapLoadExceedsHs, event, F, lim_.hs_capacity, 0);
        }
        if (!in.mass_known) {
          return make(RefusalCode::kMassUnknown, event, static_cast<float>(in.mass), 0, 0);
        }
        if (!(in.mass >= cfg_.mass_min && in.mass <= lim_.mass_max)) {
          return make(RefusalCode::kMassOutOfRange, event, static_cast<float>(in.mass),
                      lim_.mass_max, cfg_.mass_min);
        }
        if (!(in.mass * lim_.g <= lim_.brake_force)) {
          return make(RefusalCode::kMassExceedsBrake, event, static_cast<float>(in.mass * lim_.g),
                      lim_.brake_force, 0);
        }
        if (!(std::abs(in.v0) <= cfg_.max_switch_speed)) {
          return make(RefusalCode::kOutputMoving, event, static_cast<float>(in.v0),
                      cfg_.max_switch_speed, 0);
        }
        if (in.arrest_checked && !in.arrest_feasible) {
          return make(RefusalCode::kArrestInfeasible, event, static_cast<float>(in.mass),
                      in.arrest_max_mass, in.arrest_distance);
        }
        break;
      }
      case Guard::kTransferAllowed:
        if (!(in.strap_force <= lim_.hold_capacity)) {
          return make(RefusalCode::kLoadExceedsHold, event, F, lim_.hold_capacity, 0);
        }
        break;
      case Guard::kUnloadingInRange:
        if (!(in.value >= S(0) && in.value <= lim_.hs_capacity)) {
          return make(RefusalCode::kUnloadingOutOfRange, event, static_cast<float>(in.value),
                      lim_.hs_capacity, 0);
        }
        break;
      case Guard::kMassInRange:
        if (!(in.value >= cfg_.mass_min && in.value <= lim_.mass_max)) {
          return make(RefusalCode::kMassOutOfRange, event, static_cast<float>(in.value),
                      lim_.mass_max, cfg_.mass_min);
        }
        break;
      case Guard::kFaultCleared:
        if (in.fault_present) {
          return make(RefusalCode::kFaultPersists, event, static_cast<float>(in.fault_value),
                      static_cast<float>(in.fault_limit), 0);
        }
        break;
    }
    return Refusal{};
  }

 private:
  Refusal make(RefusalCode c, Event e, float value, S limit, S lo) const noexcept {
    Refusal r;
    r.code = c;
    r.event = e;
    r.mode = mode_;
    r.value = value;
    r.limit = static_cast<float>(limit);
    r.lo = static_cast<float>(lo);
    return r;
  }

  FsmConfig<S> cfg_{};
  FsmLimits<S> lim_{};
  Mode mode_ = Mode::kTransfer;
};

/// Renders kTransitions as a Mermaid state diagram (the source of docs/fsm.mmd) into `buf`.
/// @return the length the full text needs, like snprintf (the text is complete when it is
/// smaller than `size`).
inline int write_mermaid(char* buf, std::size_t size) noexcept {
  std::size_t used = 0;
  int total = 0;
  auto put = [&](int n) {
    if (n < 0) return;
    total += n;
    used += static_cast<std::size_t>(n);
    if (used >= size && size > 0) used = size - 1;
  };
  auto room = [&]() -> std::size_t { return used < size ? size - used : 0; };
  auto dst = [&]() -> char* { return room() > 0 ? buf + used : nullptr; };
  put(std::snprintf(dst(), room(),
                    "%%%% Generated from dualmotor::kTransitions (include/dualmotor/control/"
                    "fsm.hpp)\n%%%% by dualmotor::write_mermaid(); tests/test_fsm.cpp checks it "
                    "is up to date.\nstateDiagram-v2\n  [*] --> Transfer\n"));
  for (const Transition& t : kTransitions) {
    if (t.guard == Guard::kNone) {
      put(std::snprintf(dst(), room(), "  %s --> %s : %s\n", to_string(t.from), to_string(t.to),
                        to_string(t.event)));
    } else {
      put(std::snprintf(dst(), room(), "  %s --> %s : %s [%s]\n", to_string(t.from),
                        to_string(t.to), to_string(t.event), to_string(t.guard)));
    }
  }
  return total;
}

}  // namespace dualmotor
