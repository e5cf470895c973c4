// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Scenarios as data: the patient's motion (a sequence of phases), the operator's inputs (a
/// schedule of events), the controller's settings and the simulation's rates, in plain
/// fixed-size structs. No JSON and no I/O here: `dualmotor_sim` loads these from JSON files
/// (docs/scenarios.md documents the schema); this header validates them and turns the phases into
/// the imposed centre-of-mass trajectory of sim::Patient.
///
/// Conventions: heights are centre-of-mass heights above the floor [m], positive up; times are
/// from the start of the scenario [s]; forces at the strap [N].

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "dualmotor/control/force_control.hpp"
#include "dualmotor/core/validation.hpp"
#include "dualmotor/sim/patient.hpp"

namespace dualmotor::sim {

/// Most phases a scenario can hold.
inline constexpr std::size_t kScenarioMaxPhases = 48;
/// Most operator events a scenario can hold.
inline constexpr std::size_t kScenarioMaxEvents = 48;
/// Capacity of a scenario's name, including the terminating zero.
inline constexpr std::size_t kScenarioNameSize = 48;
/// Capacity of a scenario's description, including the terminating zero.
inline constexpr std::size_t kScenarioTextSize = 320;

/// What the patient's centre of mass does during one phase.
/// @ingroup sim
enum class PhaseKind : std::uint8_t {
  kHold = 0,        ///< stays at its height (sitting or standing still)
  kSitToStand = 1,  ///< rises by `height` in `duration` (minimum-jerk profile)
  kStandToSit = 2,  ///< lowers by `height` in `duration` (minimum-jerk profile)
  kWalk = 3,        ///< walks `distance` at `speed`: vertical oscillation once per step
  kMove = 4,        ///< generic minimum-jerk move by the signed `height` in `duration`
  kFall = 5,        ///< the legs give way at the phase's start; the body is then free
};

/// Name of a phase kind as used in the JSON files ("sit_to_stand", ...).
constexpr const char* to_string(PhaseKind k) noexcept {
  switch (k) {
    case PhaseKind::kHold:
      return "hold";
    case PhaseKind::kSitToStand:
      return "sit_to_stand";
    case PhaseKind::kStandToSit:
      return "stand_to_sit";
    case PhaseKind::kWalk:
      return "walk";
    case PhaseKind::kMove:
      return "move";
    case PhaseKind::kFall:
      return "fall";
  }
  return "?";
}

/// How a phase kind or an operator action uses a field (Phase::use(), OperatorEvent::use()):
/// the JSON loader accepts only the fields in use (and requires the required ones), the writer
/// writes only those.
/// @ingroup sim
enum class FieldUse : std::uint8_t {
  kUnused = 0,    ///< not part of this kind (refused in a file)
  kOptional = 1,  ///< may be given (its default otherwise)
  kRequired = 2,  ///< must be given
};

/// One phase of the patient's motion. Which fields matter depends on `kind` (the JSON loader
/// rejects fields that do not belong to the kind; see use()).
///
/// - hold, sit_to_stand, stand_to_sit, move, fall: `duration`.
/// - sit_to_stand, stand_to_sit: `height` (>= 0, the rise or the descent); move: signed `height`.
/// - walk: `distance`, `speed`, `step_length`, `amplitude`; its duration is distance / speed.
/// - fall: `residual_support`, `residual_time_constant` (the legs' force fading out).
/// @ingroup sim
struct Phase {
  PhaseKind kind = PhaseKind::kHold;     ///< what happens
  double duration = 1.0;                 ///< length of the phase (walk: computed) [s]
  double height = 0.0;                   ///< rise/descent (move: signed change) of the CoM [m]
  double distance = 4.0;                 ///< walk: distance walked [m]
  double speed = 0.6;                    ///< walk: gait speed (horizontal) [m/s]
  double step_length = 0.5;              ///< walk: step length [m]; step frequency = speed / it
  double amplitude = 0.02;               ///< walk: vertical CoM oscillation, half peak-to-peak [m]
  double residual_support = 0.3;         ///< fall: leg force at the instant / body weight [-]
  double residual_time_constant = 0.15;  ///< fall: decay time of that leg force [s]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("kind", &Phase::kind, "-", "what happens");
    v("duration", &Phase::duration, "s", "length of the phase (walk: computed)");
    v("height", &Phase::height, "m", "rise/descent (move: signed change) of the CoM");
    v("distance", &Phase::distance, "m", "walk: distance walked");
    v("speed", &Phase::speed, "m/s", "walk: gait speed (horizontal)");
    v("step_length", &Phase::step_length, "m", "walk: step length; step frequency = speed / it");
    v("amplitude", &Phase::amplitude, "m", "walk: vertical CoM oscillation, half peak-to-peak");
    v("residual_support", &Phase::residual_support, "-",
      "fall: leg force at the instant / body weight");
    v("residual_time_constant", &Phase::residual_time_constant, "s",
      "fall: decay time of that leg force");
  }

  /// How a phase of kind `k` uses the number field `f` (see FieldUse; `kind` itself is always
  /// required).
  static constexpr FieldUse use(PhaseKind k, double Phase::*f) noexcept {
    const bool walk = k == PhaseKind::kWalk;
    if (f == &Phase::duration) return walk ? FieldUse::kUnused : FieldUse::kRequired;
    if (f == &Phase::height) {
      return k == PhaseKind::kSitToStand || k == PhaseKind::kStandToSit || k == PhaseKind::kMove
                 ? FieldUse::kRequired
                 : FieldUse::kUnused;
    }
    if (f == &Phase::distance || f == &Phase::speed) {
      return walk ? FieldUse::kRequired : FieldUse::kUnused;
    }
    if (f == &Phase::step_length || f == &Phase::amplitude) {
      return walk ? FieldUse::kOptional : FieldUse::kUnused;
    }
    if (f == &Phase::residual_support || f == &Phase::residual_time_constant) {
      return k == PhaseKind::kFall ? FieldUse::kOptional : FieldUse::kUnused;
    }
    return FieldUse::kUnused;
  }

  /// Length of the phase [s]: `duration`, or `distance / speed` for a walk.
  double length() const noexcept {
    return kind == PhaseKind::kWalk ? (speed > 0.0 ? distance / speed : 0.0) : duration;
  }
  /// Signed change of the CoM height over the phase [m] (0 for hold, walk and fall).
  double height_change() const noexcept {
    switch (kind) {
      case PhaseKind::kSitToStand:
        return height;
      case PhaseKind::kStandToSit:
        return -height;
      case PhaseKind::kMove:
        return height;
      default:
        return 0.0;
    }
  }
  /// Step (vertical oscillation) frequency of a walk [Hz].
  double step_frequency() const noexcept { return step_length > 0.0 ? speed / step_length : 0.0; }
  /// Peak vertical CoM speed of a walk, `2 pi f amplitude` [m/s].
  double walk_peak_speed() const noexcept {
    return 2.0 * 3.14159265358979323846 * step_frequency() * amplitude;
  }
  /// Peak vertical speed of a minimum-jerk move, `1.875 |height| / duration` [m/s].
  double move_peak_speed() const noexcept {
    return duration > 0.0 ? 1.875 * std::abs(height_change()) / duration : 0.0;
  }

  /// Appends every invalid field of this phase (prefix `section`, e.g. "phases[2]").
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "kind", static_cast<int>(kind), 0.0, 5.0);
    if (kind == PhaseKind::kWalk) {
      v.range(section, "distance", distance, 0.0, 1000.0, true, false);
      v.range(section, "speed", speed, 0.0, 3.0, true, false);
      v.range(section, "step_length", step_length, 0.05, 2.0);
      v.range(section, "amplitude", amplitude, 0.0, 0.15);
      if (is_finite(distance) && is_finite(speed) && speed > 0.0 && distance / speed > 3600.0) {
        v.range(section, "distance", distance, 0.0, 3600.0 * speed, true, false,
                "the walk would last longer than an hour");
      }
    } else {
      v.range(section, "duration", duration, 0.0, 3600.0, true, false);
    }
    if (kind == PhaseKind::kSitToStand || kind == PhaseKind::kStandToSit) {
      v.range(section, "height", height, 0.0, 1.5);
    } else if (kind == PhaseKind::kMove) {
      v.range(section, "height", height, -1.5, 1.5);
    }
    if (kind == PhaseKind::kFall) {
      v.range(section, "residual_support", residual_support, 0.0, 1.0);
      v.range(section, "residual_time_constant", residual_time_constant, 0.0, 5.0, true, false);
    }
  }
};

/// What the operator does at an instant (the lift's remote control).
/// @ingroup sim
enum class OperatorAction : std::uint8_t {
  kAssist = 0,    ///< request Assistance with unloading force `value` [N] (or change it)
  kTransfer = 1,  ///< request Transfer
  kMove = 2,      ///< Transfer: move at `value` [m/s] (> 0 up, < 0 down, 0 stop)
  kStop = 3,      ///< stop (Transfer: stop moving; Assistance: go to Transfer)
  kSetMass = 4,   ///< enter the patient mass `value` [kg] by hand
  kReset = 5,     ///< reset a latched fault
};

/// Name of an operator action as used in the JSON files ("assist", ...).
constexpr const char* to_string(OperatorAction a) noexcept {
  switch (a) {
    case OperatorAction::kAssist:
      return "assist";
    case OperatorAction::kTransfer:
      return "transfer";
    case OperatorAction::kMove:
      return "move";
    case OperatorAction::kStop:
      return "stop";
    case OperatorAction::kSetMass:
      return "set_mass";
    case OperatorAction::kReset:
      return "reset";
  }
  return "?";
}

/// One operator event of the schedule.
/// @ingroup sim
struct OperatorEvent {
  double time = 0.0;                                ///< when it happens [s]
  OperatorAction action = OperatorAction::kAssist;  ///< what happens
  double value = 0.0;  ///< force [N], speed [m/s] or mass [kg], by action (else unused)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("time", &OperatorEvent::time, "s", "when it happens");
    v("action", &OperatorEvent::action, "-", "what happens");
    v("value", &OperatorEvent::value, "-", "force [N], speed [m/s] or mass [kg], by action");
  }

  /// True when action `a` takes a `value`.
  static constexpr bool has_value(OperatorAction a) noexcept {
    return a == OperatorAction::kAssist || a == OperatorAction::kMove ||
           a == OperatorAction::kSetMass;
  }
  /// How an event of action `a` uses the number field `f` (see FieldUse; `action` itself is
  /// always required).
  static constexpr FieldUse use(OperatorAction a, double OperatorEvent::*f) noexcept {
    if (f == &OperatorEvent::time) return FieldUse::kRequired;
    if (f == &OperatorEvent::value) return has_value(a) ? FieldUse::kRequired : FieldUse::kUnused;
    return FieldUse::kUnused;
  }

  /// Appends every invalid field (prefix `section`, e.g. "events[1]").
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "time", time, 0.0, 3600.0);
    v.range(section, "action", static_cast<int>(action), 0.0, 5.0);
    if (action == OperatorAction::kAssist) {
      v.range(section, "value", value, 0.0, 2000.0, false, false, "unloading force [N]");
    } else if (action == OperatorAction::kMove) {
      v.range(section, "value", value, -0.5, 0.5, false, false, "transfer speed [m/s]");
    } else if (action == OperatorAction::kSetMass) {
      v.range(section, "value", value, 0.0, 500.0, true, false, "patient mass [kg]");
    }
  }
};

/// The patient in a scenario.
/// @ingroup sim
struct PatientSpec {
  double mass = 70.0;            ///< body mass [kg]
  double initial_height = 0.58;  ///< CoM height at t = 0 [m] (0.58 seated, 0.98 standing)
  bool hanging = false;          ///< true: a free body from t = 0 (resting on the contact or in
                                 ///< the harness; a weight test); false: follows the phases
  double contact_height = 0.45;  ///< CoM height at which floor/seat/bed contact starts [m]
  bool contact = true;           ///< false: no contact at all (a weight hanging in the air)
  double initial_strap_force = -1.0;  ///< strap tension at t = 0 [N]; < 0: the whole body
                                      ///< weight (the patient hangs in the harness, e.g. to be
                                      ///< weighed in Transfer before assistance starts)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("mass", &PatientSpec::mass, "kg", "body mass");
    v("initial_height", &PatientSpec::initial_height, "m",
      "CoM height at t = 0 (0.58 seated, 0.98 standing)");
    v("hanging", &PatientSpec::hanging, "-",
      "true: a free body from t = 0 (resting on the contact or in the harness; a weight test); "
      "false: follows the phases");
    v("contact_height", &PatientSpec::contact_height, "m",
      "CoM height at which floor/seat/bed contact starts");
    v("contact", &PatientSpec::contact, "-",
      "false: no contact at all (a weight hanging in the air)");
    v("initial_strap_force", &PatientSpec::initial_strap_force, "N",
      "strap tension at t = 0; < 0: the whole body weight (the patient hangs in the harness, e.g. "
      "to be weighed in Transfer before assistance starts)");
  }

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "mass", mass, 20.0, 300.0);
    v.range(section, "initial_height", initial_height, 0.0, 3.0);
    v.range(section, "contact_height", contact_height, -1.0, 3.0);
    if (!(initial_strap_force < 0.0)) {
      v.range(section, "initial_strap_force", initial_strap_force, 0.0, 5000.0, false, false,
              "or < 0 for the body weight");
    }
  }
};

/// The lift controller's settings in a scenario.
/// @ingroup sim
struct ControllerSpec {
  ForceAlgorithm algorithm = ForceAlgorithm::kDob;  ///< assistance force controller
  double fall_deceleration = 1.0;                   ///< desired fall deceleration a_d [m/s^2]
  bool fall_max_force = false;     ///< true: brake at its maximum instead of the law
  double fall_detect_speed = 0.9;  ///< downward speed that signals a fall [m/s]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("algorithm", &ControllerSpec::algorithm, "-", "assistance force controller");
    v("fall_deceleration", &ControllerSpec::fall_deceleration, "m/s^2",
      "desired fall deceleration a_d");
    v("fall_max_force", &ControllerSpec::fall_max_force, "-",
      "true: brake at its maximum instead of the law");
    v("fall_detect_speed", &ControllerSpec::fall_detect_speed, "m/s",
      "downward speed that signals a fall");
  }

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "algorithm", static_cast<int>(algorithm), 0.0, 5.0);
    v.range(section, "fall_deceleration", fall_deceleration, 0.0, 20.0, true, false);
    v.range(section, "fall_detect_speed", fall_detect_speed, 0.05, 5.0);
  }
};

/// Rates, length and seed of the simulation.
/// @ingroup sim
struct SimSpec {
  double duration = 10.0;         ///< simulated time [s]
  double control_rate = 250.0;    ///< controller rate [Hz] (the prototype's Arduino: 250 Hz)
  double physics_rate = 10000.0;  ///< physics integration rate [Hz], a multiple of control_rate
  std::uint64_t seed = 1;         ///< sensor-noise seed

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("duration", &SimSpec::duration, "s", "simulated time");
    v("control_rate", &SimSpec::control_rate, "Hz",
      "controller rate (the prototype's Arduino: 250 Hz)");
    v("physics_rate", &SimSpec::physics_rate, "Hz",
      "physics integration rate, a multiple of control_rate");
    v("seed", &SimSpec::seed, "-", "sensor-noise seed");
  }

  /// Number of physics steps per control period (rounded).
  int substeps() const noexcept {
    return control_rate > 0.0 ? static_cast<int>(std::lround(physics_rate / control_rate)) : 0;
  }
  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "duration", duration, 0.0, 3600.0, true, false);
    v.range(section, "control_rate", control_rate, 10.0, 20000.0);
    v.range(section, "physics_rate", physics_rate, 100.0, 1e6);
    if (is_finite(control_rate) && is_finite(physics_rate) && control_rate > 0.0) {
      const double ratio = physics_rate / control_rate;
      if (!(ratio >= 1.0 - 1e-9) ||
          std::abs(ratio - std::round(ratio)) > 1e-6 * (ratio > 1.0 ? ratio : 1.0)) {
        v.add(Issue{section, "physics_rate", physics_rate, control_rate, 1e6, false, false,
                    "must be an integer multiple of control_rate"});
      }
    }
  }
};

namespace detail {
/// "prefix[0]" ... "prefix[N-1]" as static strings, for Issue::section (static storage).
template <std::size_t N>
struct IndexedNames {
  char names[N][24] = {};
  /// Builds the names from `prefix` (at most 16 characters).
  constexpr explicit IndexedNames(const char* prefix) {
    for (std::size_t i = 0; i < N; ++i) {
      std::size_t k = 0;
      for (; prefix[k] != '\0' && k < 16; ++k) names[i][k] = prefix[k];
      names[i][k++] = '[';
      char digits[8] = {};
      std::size_t nd = 0;
      std::size_t x = i;
      do {
        digits[nd++] = static_cast<char>('0' + x % 10);
        x /= 10;
      } while (x != 0 && nd < 7);
      while (nd > 0) names[i][k++] = digits[--nd];
      names[i][k++] = ']';
      names[i][k] = '\0';
    }
  }
};
inline constexpr IndexedNames<kScenarioMaxPhases> kPhaseSections{"phases"};
inline constexpr IndexedNames<kScenarioMaxEvents> kEventSections{"events"};

inline void copy_text(char* dst, std::size_t cap, const char* src) noexcept {
  std::size_t i = 0;
  if (src != nullptr) {
    for (; src[i] != '\0' && i + 1 < cap; ++i) dst[i] = src[i];
  }
  dst[i] = '\0';
}
}  // namespace detail

/// A complete scenario: who, what they do, what the operator does, how it is simulated.
/// @ingroup sim
struct Scenario {
  std::array<char, kScenarioNameSize> name{};              ///< short identifier, e.g. "fall"
  std::array<char, kScenarioTextSize> description{};       ///< one or two sentences
  PatientSpec patient{};                                   ///< the patient
  ControllerSpec controller{};                             ///< controller settings
  SimSpec sim{};                                           ///< rates, length, seed
  std::array<Phase, kScenarioMaxPhases> phases{};          ///< the motion, in order
  std::size_t phase_count = 0;                             ///< phases in use
  std::array<OperatorEvent, kScenarioMaxEvents> events{};  ///< operator schedule, by time
  std::size_t event_count = 0;                             ///< events in use

  /// The sections that are plain field-list structs: `v(name, member pointer, doc)` for each,
  /// in file order (the JSON loader and writer, the bindings). The other parts (name,
  /// description, phases, events) have their own formats. Never called in a control step.
  template <typename V>
  static void visit_sections(V&& v) {
    v("patient", &Scenario::patient, "the patient (PatientSpec)");
    v("controller", &Scenario::controller, "controller settings (ControllerSpec)");
    v("sim", &Scenario::sim, "rates, length, seed (SimSpec)");
  }

  /// Sets the name (truncated to the capacity).
  void set_name(const char* s) noexcept { detail::copy_text(name.data(), name.size(), s); }
  /// Sets the description (truncated to the capacity).
  void set_description(const char* s) noexcept {
    detail::copy_text(description.data(), description.size(), s);
  }
  /// Appends a phase. @return false when full.
  bool add_phase(const Phase& p) noexcept {
    if (phase_count >= phases.size()) return false;
    phases[phase_count++] = p;
    return true;
  }
  /// Appends an operator event. @return false when full.
  bool add_event(const OperatorEvent& e) noexcept {
    if (event_count >= events.size()) return false;
    events[event_count++] = e;
    return true;
  }
  /// Start time of phase `i` [s] (sum of the previous phases' lengths).
  double phase_start(std::size_t i) const noexcept {
    double t = 0.0;
    for (std::size_t k = 0; k < i && k < phase_count; ++k) t += phases[k].length();
    return t;
  }
  /// Time at which the legs give way (start of the first fall phase) [s]; +inf when none.
  double fall_time() const noexcept {
    for (std::size_t k = 0; k < phase_count; ++k) {
      if (phases[k].kind == PhaseKind::kFall) return phase_start(k);
    }
    return std::numeric_limits<double>::infinity();
  }
  /// The fall phase, or null when the scenario has none.
  const Phase* fall_phase() const noexcept {
    for (std::size_t k = 0; k < phase_count; ++k) {
      if (phases[k].kind == PhaseKind::kFall) return &phases[k];
    }
    return nullptr;
  }

  /// Every invalid field, each named by its path ("phases[2].duration", "patient.mass", ...)
  /// with its value and valid range. Also checks the cross-field rules: events in time order and
  /// within the duration, the phases within sim.duration, nothing after a fall phase, a hanging
  /// patient has no phases.
  Validation validate() const noexcept {
    Validation v;
    patient.validate(v, "patient");
    controller.validate(v, "controller");
    sim.validate(v, "sim");
    v.range("scenario", "phase_count", static_cast<double>(phase_count), 0.0,
            static_cast<double>(kScenarioMaxPhases));
    v.range("scenario", "event_count", static_cast<double>(event_count), 0.0,
            static_cast<double>(kScenarioMaxEvents));
    if (patient.hanging && phase_count > 0) {
      v.range("scenario", "phase_count", static_cast<double>(phase_count), 0.0, 0.0, false, false,
              "a hanging patient (patient.hanging = true) cannot have motion phases");
    }
    const std::size_t np = phase_count < kScenarioMaxPhases ? phase_count : kScenarioMaxPhases;
    for (std::size_t i = 0; i < np; ++i) {
      const char* sec = detail::kPhaseSections.names[i];
      phases[i].validate(v, sec);
      if (phases[i].kind == PhaseKind::kFall && i + 1 < np) {
        v.range("scenario", "phase_count", static_cast<double>(np), 0.0, static_cast<double>(i + 1),
                false, false, "no phase can follow a fall: the body is free after it");
      }
    }
    const double motion = phase_start(np);
    if (is_finite(motion) && is_finite(sim.duration) && motion > sim.duration * (1.0 + 1e-12)) {
      v.range("sim", "duration", sim.duration, motion, 3600.0, false, false,
              "shorter than the phases");
    }
    const std::size_t ne = event_count < kScenarioMaxEvents ? event_count : kScenarioMaxEvents;
    for (std::size_t i = 0; i < ne; ++i) {
      const char* sec = detail::kEventSections.names[i];
      events[i].validate(v, sec);
      if (is_finite(events[i].time) && is_finite(sim.duration) && events[i].time > sim.duration) {
        v.range(sec, "time", events[i].time, 0.0, sim.duration, false, false,
                "must be within sim.duration");
      }
      if (i > 0 && events[i].time < events[i - 1].time) {
        v.range(sec, "time", events[i].time, events[i - 1].time, sim.duration, false, false,
                "events must be in time order");
      }
    }
    return v;
  }
};

/// Knots used per minimum-jerk phase (the cubic Hermite through exact position and speed at
/// 16 knots is within 0.1 mm and 1 mm/s of the quintic).
inline constexpr int kMinJerkKnots = 16;
/// Knots used per walking step (vertical oscillation cycle).
inline constexpr int kWalkKnotsPerStep = 8;

/// Why build_trajectory() failed.
/// @ingroup sim
struct TrajectoryBuild {
  bool ok = false;               ///< true when every phase fitted into the trajectory
  std::size_t failed_phase = 0;  ///< the phase that did not fit (when !ok)
  std::size_t knots = 0;         ///< knots written
  double end_time = 0.0;         ///< time the motion ends (start of a fall, else the last
                                 ///< phase's end) [s]
  double min_height = 0.0;       ///< lowest CoM height of the imposed motion [m]
  double max_height = 0.0;       ///< highest CoM height of the imposed motion [m]
  double peak_speed = 0.0;       ///< largest |vertical speed| at the knots [m/s]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("ok", &TrajectoryBuild::ok, "-", "true when every phase fitted into the trajectory");
    v("failed_phase", &TrajectoryBuild::failed_phase, "-", "the phase that did not fit (when !ok)");
    v("knots", &TrajectoryBuild::knots, "-", "knots written");
    v("end_time", &TrajectoryBuild::end_time, "s",
      "time the motion ends (start of a fall, else the last phase's end)");
    v("min_height", &TrajectoryBuild::min_height, "m", "lowest CoM height of the imposed motion");
    v("max_height", &TrajectoryBuild::max_height, "m", "highest CoM height of the imposed motion");
    v("peak_speed", &TrajectoryBuild::peak_speed, "m/s", "largest |vertical speed| at the knots");
  }
};

/// Turns the scenario's phases into the imposed CoM trajectory (cubic Hermite knots with the
/// exact position and speed of each phase's profile):
///
/// - minimum jerk for sit-to-stand, stand-to-sit and move: `y = y0 + h (10 s^3 - 15 s^4 + 6 s^5)`
///   with `s = t / T`, peak speed `1.875 h / T` at mid-phase, zero speed and acceleration at both
///   ends;
/// - walking: `y = y0 - A e(t) (1 - cos(2 pi f t))` with `f = speed / step_length` and an envelope
///   `e` that ramps from 0 to 1 over the first step and back over the last one (zero speed at both
///   ends, peak vertical speed about `2 pi f A`; the CoM dips by up to 2 A, as in gait, where the
///   CoM is highest at mid-stance);
/// - hold: one knot at the end; fall: the motion ends (the body is free from then on).
/// Not real-time (O(knots)), allocation-free.
inline TrajectoryBuild build_trajectory(const Scenario& s, Trajectory& out) noexcept {
  TrajectoryBuild b;
  out.clear();
  double t = 0.0;
  double y = s.patient.initial_height;
  b.min_height = b.max_height = y;
  auto add = [&](double tk, double yk, double vk) {
    if (!out.add(tk, yk, vk)) return false;
    if (yk < b.min_height) b.min_height = yk;
    if (yk > b.max_height) b.max_height = yk;
    if (std::abs(vk) > b.peak_speed) b.peak_speed = std::abs(vk);
    return true;
  };
  if (!add(0.0, y, 0.0)) return b;
  const double kTwoPi = 2.0 * 3.14159265358979323846;
  for (std::size_t i = 0; i < s.phase_count && i < kScenarioMaxPhases; ++i) {
    const Phase& p = s.phases[i];
    b.failed_phase = i;
    if (p.kind == PhaseKind::kFall) break;
    const double T = p.length();
    if (!(T > 0.0) || !is_finite(T)) return b;
    switch (p.kind) {
      case PhaseKind::kHold:
        if (!add(t + T, y, 0.0)) return b;
        break;
      case PhaseKind::kSitToStand:
      case PhaseKind::kStandToSit:
      case PhaseKind::kMove: {
        const double h = p.height_change();
        for (int k = 1; k <= kMinJerkKnots; ++k) {
          const double sk = static_cast<double>(k) / kMinJerkKnots;
          const double s2 = sk * sk, s3 = s2 * sk;
          const double pos = 10.0 * s3 - 15.0 * s3 * sk + 6.0 * s3 * s2;
          const double vel = (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / T;
          if (!add(t + sk * T, y + h * pos, h * vel)) return b;
        }
        y += h;
        break;
      }
      case PhaseKind::kWalk: {
        const double f = p.step_frequency();
        const double steps = T * f;  // number of oscillation cycles
        const int n = static_cast<int>(std::ceil(steps * kWalkKnotsPerStep));
        const double ramp = f > 0.0 ? (T < 2.0 / f ? 0.5 * T : 1.0 / f) : 0.5 * T;
        for (int k = 1; k <= n; ++k) {
          const double tau = T * static_cast<double>(k) / n;
          // Envelope e and its derivative: half-cosine ramps at both ends.
          double e = 1.0, de = 0.0;
          if (tau < ramp) {
            e = 0.5 * (1.0 - std::cos(3.14159265358979323846 * tau / ramp));
            de =
                0.5 * 3.14159265358979323846 / ramp * std::sin(3.14159265358979323846 * tau / ramp);
          } else if (tau > T - ramp) {
            const double u = (T - tau) / ramp;
            e = 0.5 * (1.0 - std::cos(3.14159265358979323846 * u));
            de = -0.5 * 3.14159265358979323846 / ramp * std::sin(3.14159265358979323846 * u);
          }
          const double c = 1.0 - std::cos(kTwoPi * f * tau);
          const double dc = kTwoPi * f * std::sin(kTwoPi * f * tau);
          const double pos = y - p.amplitude * e * c;
          const double vel = -p.amplitude * (de * c + e * dc);
          if (!add(t + tau, pos, k == n ? 0.0 : vel)) return b;
        }
        break;
      }
      case PhaseKind::kFall:
        break;
    }
    t += T;
  }
  b.ok = true;
  b.failed_phase = 0;
  b.knots = out.size();
  b.end_time = t;
  return b;
}

/// Named ForceAlgorithm values as used in the JSON files and on the command line.
/// @ingroup sim
struct AlgorithmName {
  ForceAlgorithm algorithm;  ///< the controller
  const char* name;          ///< its identifier ("open_loop", ...)
  const char* label;         ///< the paper's label ("a) current", ...)
};
/// The table of AlgorithmName, in the paper's order (a-e, then the combination).
inline constexpr AlgorithmName kAlgorithmNames[] = {
    {ForceAlgorithm::kOpenLoop, "open_loop", "a) current"},
    {ForceAlgorithm::kFrictionComp, "friction_comp", "b) friction comp."},
    {ForceAlgorithm::kFrictionCompOffset, "friction_comp_offset", "c) friction comp. + EM1"},
    {ForceAlgorithm::kPid, "pid", "d) PID"},
    {ForceAlgorithm::kDob, "dob", "e) DOB"},
    {ForceAlgorithm::kFrictionOffsetDob, "friction_offset_dob", "b+c+e combined"},
};

/// Identifier of `a` ("dob", ...) (named so as not to collide with a core `to_string`).
constexpr const char* algorithm_name(ForceAlgorithm a) noexcept {
  for (const AlgorithmName& n : kAlgorithmNames) {
    if (n.algorithm == a) return n.name;
  }
  return "?";
}

}  // namespace dualmotor::sim
