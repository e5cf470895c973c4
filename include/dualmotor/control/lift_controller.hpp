// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The lift controller: the safety monitor, the mode FSM and the mode blocks (lift_modes.hpp),
/// composed into one `step(measurements, operator input) -> command` per control period, over a
/// constant LiftModel derived once from the configuration (lift_model.hpp). Every command
/// leaves through one output stage that guarantees finiteness and limits and reports limiting.

#include <cstddef>
#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/control/brake.hpp"
#include "dualmotor/control/config_checksum.hpp"
#include "dualmotor/control/fall.hpp"
#include "dualmotor/control/force_control.hpp"
#include "dualmotor/control/fsm.hpp"
#include "dualmotor/control/lift_model.hpp"
#include "dualmotor/control/lift_modes.hpp"
#include "dualmotor/control/safety.hpp"
#include "dualmotor/control/weighing.hpp"
#include "dualmotor/core/kinematics.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// Operator requests (remote buttons, UI).
enum class Request : std::uint8_t {
  kNone = 0,                ///< nothing this period
  kUp = 1,                  ///< Transfer: move up at transfer speed until Stop
  kDown = 2,                ///< Transfer: move down at transfer speed until Stop
  kStop = 3,                ///< stop moving / hold (Assistance and FallRecovery go to Transfer)
  kSwitchToAssistance = 4,  ///< Transfer -> Assistance
  kSwitchToTransfer = 5,    ///< Assistance -> Transfer (brake closes first)
  kSetUnloadingForce = 6,   ///< `value` = unloading force [N]
  kSetPatientMass = 7,      ///< `value` = patient mass [kg], entered by hand
  kReset = 8,               ///< leave Fault once the cause is gone
};

/// One period's operator input.
template <typename S = double>
struct OperatorInput {
  Request request = Request::kNone;  ///< request, handled once in the period it is given
  S value = S(0);                    ///< the request's value (N or kg), see Request
  S jog = S(0);  ///< Transfer dead-man jog in [-1, 1] (fraction of transfer_speed, + = up);
                 ///< used while no Up/Down is latched; outside the range it is limited

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("request", &OperatorInput::request, "-", "request, handled once in the period it is given");
    v("value", &OperatorInput::value, "-", "the request's value (N or kg), see Request");
    v("jog", &OperatorInput::jog, "-",
      "Transfer dead-man jog in [-1, 1] (fraction of transfer_speed, + = up); used while no "
      "Up/Down is latched; outside the range it is limited");
  }
};

/// Where the patient mass in use comes from.
enum class MassSource : std::uint8_t {
  kNone = 0,      ///< unknown
  kWeighed = 1,   ///< a valid weighing in Transfer, larger than any since reset / last entry
  kOperator = 2,  ///< entered with Request::kSetPatientMass
};

/// What the controller did this period, for the UI and for logging.
template <typename S = double>
struct LiftStatus {
  Mode mode = Mode::kTransfer;                       ///< mode after this period
  ForceAlgorithm controller = ForceAlgorithm::kDob;  ///< configured assistance algorithm
  bool config_valid = true;                ///< false: the constructor's config was invalid (Fault)
  SafetyFault fault{};                     ///< latched fault (cause, value, limit)
  bool fault_present = false;              ///< the safety check failed this period
  bool power_loss_hazard = false;          ///< power loss with a brake that opens without power
  bool brake_holds_without_power = false;  ///< BrakeParams::normally_closed
  Refusal refusal{};                       ///< the last refused request (kept until the next one)
  bool request_accepted = false;           ///< this period's request was accepted
  S patient_mass = S(0);                   ///< patient mass in use [kg]
  bool mass_valid = false;                 ///< the mass is known
  MassSource mass_source = MassSource::kNone;  ///< where it comes from
  WeighingResult<S> weighing{};                ///< the weighing block's current result
  Tick time = 0;                               ///< measurement time of this period [us]
  S x0 = S(0);                                 ///< output position relative to reset [m]
  S v0 = S(0);                                 ///< output speed [m/s]
  S force_desired = S(0);                      ///< unloading force set-point in use (ramped) [N]
  S force_target = S(0);                       ///< unloading force requested [N]
  S force_measured = S(0);                     ///< load-cell value [N]
  S em2_torque = S(0);                         ///< EM2 torque commanded [N m]
  S em2_friction_torque = S(0);                ///< Assistance: friction compensation part [N m]
  S em2_feedback_force = S(0);                 ///< Assistance: PID correction / DOB estimate [N]
  S em2_feedforward = S(0);                    ///< FallArrest: EM2 feedforward part [N m]
  S v_ref = S(0);                              ///< FallArrest: EM2 loop speed reference [m/s]
  S brake_torque_desired = S(0);               ///< brake torque intent [N m]
  S brake_angle_estimate = S(0);            ///< servo angle estimate (rate-limited commands) [rad]
  FallPhase fall_phase = FallPhase::kIdle;  ///< arrest phase
  FallDetection<S> detection{};             ///< the last fall detection (kept until reset())
  FallRule detection_rule = FallRule::kNone;  ///< the rule that fired it
  S detection_height_lost = S(0);  ///< height lost from the fall's onset to the detection [m]
  ArrestStatus arrest_status = ArrestStatus::kInvalidInput;  ///< planner law: this period's plan
  S arrest_a_d = S(0);                  ///< planner law: planned deceleration [m/s^2]
  S arrest_stop_distance = S(0);        ///< planner law: predicted stop from the onset [m]
  S recovery_target = S(0);             ///< FallRecovery target height [m]
  bool engaging = false;                ///< a mode change's brake sequence is in progress
  std::uint32_t saturation = kSatNone;  ///< SaturationFlag bits of this period

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("mode", &LiftStatus::mode, "-", "mode after this period");
    v("controller", &LiftStatus::controller, "-", "configured assistance algorithm");
    v("config_valid", &LiftStatus::config_valid, "-",
      "false: the constructor's config was invalid (Fault)");
    v("fault", &LiftStatus::fault, "-", "latched fault (cause, value, limit)");
    v("fault_present", &LiftStatus::fault_present, "-", "the safety check failed this period");
    v("power_loss_hazard", &LiftStatus::power_loss_hazard, "-",
      "power loss with a brake that opens without power");
    v("brake_holds_without_power", &LiftStatus::brake_holds_without_power, "-",
      "BrakeParams::normally_closed");
    v("refusal", &LiftStatus::refusal, "-", "the last refused request (kept until the next one)");
    v("request_accepted", &LiftStatus::request_accepted, "-", "this period's request was accepted");
    v("patient_mass", &LiftStatus::patient_mass, "kg", "patient mass in use");
    v("mass_valid", &LiftStatus::mass_valid, "-", "the mass is known");
    v("mass_source", &LiftStatus::mass_source, "-", "where it comes from");
    v("weighing", &LiftStatus::weighing, "-", "the weighing block's current result");
    v("time", &LiftStatus::time, "us", "measurement time of this period");
    v("x0", &LiftStatus::x0, "m", "output position relative to reset");
    v("v0", &LiftStatus::v0, "m/s", "output speed");
    v("force_desired", &LiftStatus::force_desired, "N",
      "unloading force set-point in use (ramped)");
    v("force_target", &LiftStatus::force_target, "N", "unloading force requested");
    v("force_measured", &LiftStatus::force_measured, "N", "load-cell value");
    v("em2_torque", &LiftStatus::em2_torque, "N m", "EM2 torque commanded");
    v("em2_friction_torque", &LiftStatus::em2_friction_torque, "N m",
      "Assistance: friction compensation part");
    v("em2_feedback_force", &LiftStatus::em2_feedback_force, "N",
      "Assistance: PID correction / DOB estimate");
    v("em2_feedforward", &LiftStatus::em2_feedforward, "N m", "FallArrest: EM2 feedforward part");
    v("v_ref", &LiftStatus::v_ref, "m/s", "FallArrest: EM2 loop speed reference");
    v("brake_torque_desired", &LiftStatus::brake_torque_desired, "N m", "brake torque intent");
    v("brake_angle_estimate", &LiftStatus::brake_angle_estimate, "rad",
      "servo angle estimate (rate-limited commands)");
    v("fall_phase", &LiftStatus::fall_phase, "-", "arrest phase");
    v("detection", &LiftStatus::detection, "-", "the last fall detection (kept until reset())");
    v("detection_rule", &LiftStatus::detection_rule, "-", "the rule that fired it");
    v("detection_height_lost", &LiftStatus::detection_height_lost, "m",
      "height lost from the fall's onset to the detection");
    v("arrest_status", &LiftStatus::arrest_status, "-", "planner law: this period's plan");
    v("arrest_a_d", &LiftStatus::arrest_a_d, "m/s^2", "planner law: planned deceleration");
    v("arrest_stop_distance", &LiftStatus::arrest_stop_distance, "m",
      "planner law: predicted stop from the onset");
    v("recovery_target", &LiftStatus::recovery_target, "m", "FallRecovery target height");
    v("engaging", &LiftStatus::engaging, "-", "a mode change's brake sequence is in progress");
    v("saturation", &LiftStatus::saturation, "-", "SaturationFlag bits of this period");
  }
};

/// The lift controller (SPEC §5 "Lift controller").
///
/// Output position `x0 = r (theta1/R1 + theta2/R2)` relative to its value at the first valid
/// measurement after construction/reset(). Each period, in this order:
///  1. the safety monitor (a latched fault moves to Fault);
///  2. the operator's request (one FSM event, its guard with a reason and the numbers);
///  3. the active mode block (TransferMode, AssistanceMode, FallArrestMode, FallRecoveryMode;
///     Fault is the safe command), which returns its command and at most one event;
///  4. that event applied once (a fall detected is acted on in the same period: the arrest block
///     produces the period's command);
///  5. the output stage (finite, within the model's limits, limiting reported).
/// State lives in the blocks and in one State struct, reset as a whole; LiftStatus is assembled
/// from them. There is one servo estimate (ServoTracker), read by the blocks.
///
/// Configuration: the constructor derives the LiftModel from a configuration that validates. An
/// invalid configuration never runs with another configuration's values: the controller stays
/// unconfigured (status().config_valid false, Fault with cause kInvalidConfig) and its only
/// output is the safe command of the GIVEN robot's brake calibration (see safe_command_for()).
template <typename S = double>
class LiftController {
 public:
  /// The per-period state that is not a block's (reset as a whole).
  struct State {
    bool have_ref = false;                  ///< x0's reference is taken
    S x0_ref = S(0);                        ///< absolute output position at reset [m]
    Tick last_force_stamp = kNoStamp;       ///< stamp of the last load-cell sample seen
    bool have_force_stamp = false;          ///< a sample was seen
    S mass = S(0);                          ///< patient mass in use [kg]
    bool mass_valid = false;                ///< the mass is known
    MassSource source = MassSource::kNone;  ///< where it comes from
    S force_target = S(0);                  ///< unloading force requested [N]
    S last_em2 = S(0);                      ///< EM2 torque of the last period [N m]
    S last_w1 = S(0);                       ///< EM1 velocity command of the last period [rad/s]
  };

  /// Builds the controller from `cfg` (see the class comment for an invalid one).
  explicit LiftController(const LiftConfig<S>& cfg = LiftConfig<S>::prototype()) noexcept {
    configure_unchecked(cfg, cfg.validate());
  }
  /// Builds the controller from `cfg` only if config_checksum(cfg) equals `expected_checksum`
  /// (the checksum the configuration was released with); otherwise it stays unconfigured (Fault,
  /// kInvalidConfig, the safe command only) with the issue "lift.checksum".
  LiftController(const LiftConfig<S>& cfg, std::uint32_t expected_checksum) noexcept {
    Validation v = cfg.validate();
    check_config_checksum(cfg, expected_checksum, v);
    configure_unchecked(cfg, v);
  }

  /// Replaces the configuration if it validates (then resets); otherwise keeps the old one and
  /// returns the issues. Accepted only in Transfer or Fault mode (never mid-assistance/arrest).
  Validation configure(const LiftConfig<S>& cfg) noexcept {
    Validation v = cfg.validate();
    if (fsm_.mode() != Mode::kTransfer && fsm_.mode() != Mode::kFault) {
      v.add(Issue{"lift", "mode", detail::widen_int(static_cast<int>(fsm_.mode())), 0.0, 0.0, false,
                  false, "configure() is accepted only in Transfer (0) or Fault (4) mode"});
    }
    if (!v.ok()) return v;
    configure_unchecked(cfg, v);
    return v;
  }

  /// Back to power-up: Transfer mode (Fault if the configuration was invalid), brake closed,
  /// fault latch and history cleared, mass unknown, x0 reference taken at the next step.
  void reset() noexcept {
    fsm_.reset(valid_ ? Mode::kTransfer : Mode::kFault);
    safety_.reset();
    st_ = State{};
    st_.force_target = cfg_.unloading_force;
    servo_ = ServoTracker<S>(cfg_.brake.angle_max, cfg_.brake.servo.max_speed);
    transfer_.enter(Mode::kTransfer, S(0));
    assistance_.reset();
    arrest_.reset();
    recovery_.reset();
    assemble_all_ = true;
    status_ = LiftStatus<S>{};
    status_.mode = fsm_.mode();
    status_.controller = cfg_.algorithm;
    status_.config_valid = valid_;
    status_.brake_holds_without_power = cfg_.actuator.brake.normally_closed;
    status_.force_target = st_.force_target;
    if (!valid_) {
      SafetyFault f;
      f.cause = FaultCause::kInvalidConfig;
      f.value = static_cast<float>(issues_.size());
      safety_.raise(f);
      status_.fault = f;
    }
  }

  /// One control period: measurements `raw` (screened by the safety monitor first), operator
  /// input `op`, period `dt` [s]. @rt_safe
  Command<S> step(const Measurements<S>& raw, const OperatorInput<S>& op, S dt) noexcept {
    // Plausibility screening of the raw samples (one-sample spikes, dropped NaN samples).
    const Measurements<S> m = safety_.screen(raw);
    LiftStatus<S>& st = status_;
    st.saturation = kSatNone;
    st.request_accepted = false;
    st.time = m.time;
    Command<S> c;  // the one returned object (built in the caller's return slot)
    if (!valid_) {
      c = unconfigured_step(m);
      return c;
    }

    ModeInput<S> in = inputs(m, op, dt);

    // 1. Safety: any cause latches and moves to Fault. During an arrest the downward EM2 speed
    // the fall's own motion explains is not an overspeed (em2_fall_allowance()). The allowance
    // can matter only when EM2 turns downward faster than w2_limit() (the down limit is never
    // below it), so it is computed only then.
    const bool w2_fast_down = -m.w2 > safety_.w2_limit();
    safety_.set_em2_fall_allowance(
        fsm_.mode() == Mode::kFallArrest && w2_fast_down ? em2_fall_allowance(m, in) : S(0));
    Supervision<S> sup;
    const Mode mode = fsm_.mode();
    sup.em1_supervised =
        mode == Mode::kTransfer || mode == Mode::kFallRecovery || mode == Mode::kFault;
    sup.w1_command = st_.last_w1;
    sup.w1 = m.w1;
    sup.assisting = mode == Mode::kAssistance;
    sup.force = m.force;
    sup.force_desired = assistance_.force_desired();
    sup.force_new = in.force_new;
    safety_.supervise(sup, dt);
    // A saturated load cell is tolerated in Transfer only (TransferMode: no upward motion).
    safety_.tolerate_force_saturation(fsm_.mode() == Mode::kTransfer);
    safety_.step(m, dt);
    st.fault_present = safety_.current().active();
    st.power_loss_hazard =
        (m.faults & kFaultPowerLoss) != 0u && !cfg_.actuator.brake.normally_closed;
    if (safety_.latched() && fsm_.mode() != Mode::kFault) apply(Event::kFaultRaised, in, op);

    // 2. The operator's request.
    if (op.request != Request::kNone) {
      Event e = Event::kStop;
      if (!to_event(op.request, e)) {
        st.refusal = Refusal{};
        st.refusal.code = RefusalCode::kInvalidRequest;
        st.refusal.mode = fsm_.mode();
        st.refusal.value = static_cast<float>(static_cast<int>(op.request));
      } else {
        const FsmOutcome o = apply(e, in, op);
        st.request_accepted = o.accepted;
        if (!o.accepted) st.refusal = o.refusal;
      }
    }

    // 3-4. The mode's block, then its event (applied once).
    in.mass = st_.mass;
    in.mass_valid = st_.mass_valid;
    in.force_target = st_.force_target;
    // (In Fault there is no block: its output, the safe command without an event, is replaced
    // below anyway.)
    if (fsm_.mode() != Mode::kFault) c = run_mode(in, op);

    // 5. The one output stage.
    if (fsm_.mode() == Mode::kFault) c = safe_command(cfg_.brake);
    output_stage(c, in, op);
    servo_.advance(c.brake_angle, in.h);  // both finite (the output stage; inputs())
    st_.last_em2 = c.em2_torque;
    st_.last_w1 = c.em1_velocity;
    assemble_status(c);
    return c;
  }

  /// This period's status.
  const LiftStatus<S>& status() const noexcept { return status_; }
  /// status() with every block's part copied afresh from the blocks (the step copies only the
  /// active block's part; this full assembly is what tests compare it with).
  LiftStatus<S> assembled_status() const noexcept {
    LiftStatus<S> st = status_;
    if (valid_) assemble_parts(st);
    return st;
  }
  /// The configuration in use (when config_valid is false: the one given, which is not used).
  const LiftConfig<S>& config() const noexcept { return cfg_; }
  /// What follows from the configuration (meaningful when status().config_valid).
  const LiftModel<S>& model() const noexcept { return model_; }
  /// The issues of the configuration given to the constructor or to configure().
  const Validation& issues() const noexcept { return issues_; }
  /// The controller's state outside the blocks.
  const State& state() const noexcept { return st_; }
  /// The fall-arrest block (its phase, last output and the brake check's figures).
  const FallArrestMode<S>& arrest_block() const noexcept { return arrest_; }
  /// The safety monitor (its limits, derived from the actuator).
  const SafetyMonitor<S>& safety() const noexcept { return safety_; }

  /// The downward EM2 speed [rad/s] that a fall explains during FallArrest: gravity alone from
  /// the detection, `u = 1.1 sqrt(v_det^2 + 2 g max(0, x_det - x0)) + 0.1 m/s` (energy: no
  /// force but the weight pushes down; 10 % and 0.1 m/s for the encoders' noise and quantum),
  /// as EM2 speed `(R2/r) u + (R2/R1) |w1|` (EM1 turning shifts the split between the lines).
  /// EM2 faster than that is driven by something other than the fall (a runaway) and still
  /// faults. @rt_safe
  S em2_fall_allowance(const Measurements<S>& m, const ModeInput<S>& in) const noexcept {
    const S v_det = status_.detection.speed;
    const S drop = status_.detection.height - in.x0;
    const S e = v_det * v_det + S(2) * model_.g * (drop > S(0) ? drop : S(0));
    const S u = S(1.1) * std::sqrt(e > S(0) ? e : S(0)) + S(0.1);
    const S w1 = is_finite(m.w1) ? std::abs(m.w1) : S(0);
    const S w = model_.kin.R2 * u / model_.kin.r + model_.kin.R2 * w1 / model_.kin.R1;
    return is_finite(w) ? w : S(0);
  }

  /// The fall-arrest interlock for a patient of `mass` [kg] with this robot's brake, servo and
  /// detector: can every certified fall be arrested within the planner's budget at <= the
  /// tolerable deceleration? The same physics as the planner (ArrestPlanner with the declared
  /// brake tolerance, strap stiffness and mass margin), from the worst detection: falls of
  /// constant mean acceleration from planner.fall_accel_min to g (9 points), each detected by
  /// this detector's rules (model_detection(): thresholds, filter lag, debounce, then
  /// planner.detection_delay), after a stumble's dip of planner.dip_allowance. Returns the
  /// worst case (the first infeasible one, else the longest drop at the tolerable
  /// deceleration). (Used by the SwitchToAssistance guard with ArrestLaw::kPlanner.)
  ArrestFeasibility<S> arrest_feasibility_for(S mass) const noexcept {
    PredictiveFallDetectorConfig<S> d = cfg_.predictive;
    S debounce = d.debounce_time;
    if (cfg_.detector_kind != FallDetectorKind::kPredictive) {
      d = PredictiveFallDetectorConfig<S>::paper();
      d.v_detect = cfg_.detector.v_detect;
      debounce = cfg_.detector.debounce_time;
    }
    const ArrestPlannerTuning<S>& t = cfg_.planner;
    const int n = 9;
    const S a_lo = t.fall_accel_min < model_.g ? t.fall_accel_min : model_.g;
    ArrestFeasibility<S> worst{};
    bool have = false;
    for (int i = 0; i < n; ++i) {
      const S a = a_lo + (model_.g - a_lo) * static_cast<S>(i) / static_cast<S>(n - 1);
      const DetectionModel<S> det = model_detection(d, a, debounce, t.detection_delay);
      const ArrestFeasibility<S> f =
          arrest_feasibility(model_.planner, mass, det.speed, det.height_lost + t.dip_allowance);
      // The worst: the first infeasible case, else the longest drop at the tolerable limit;
      // the largest arrestable mass is the smallest over all cases.
      const bool worse = !have || (worst.feasible && !f.feasible) ||
                         (worst.feasible && f.distance_tolerable > worst.distance_tolerable);
      const S mm = have && worst.max_mass < f.max_mass ? worst.max_mass : f.max_mass;
      if (worse) worst = f;
      worst.max_mass = mm;
      have = true;
    }
    return worst;
  }

 private:
  void configure_unchecked(const LiftConfig<S>& cfg, const Validation& v) noexcept {
    cfg_ = cfg;
    issues_ = v;
    valid_ = v.ok();
    if (valid_) {
      model_ = LiftModel<S>::derive(cfg);
      safety_ = SafetyMonitor<S>(cfg.safety, cfg.actuator);
      safety_.set_force_full_scale(cfg.load_cell_full_scale);
      fsm_ = ModeFsm<S>(cfg.fsm, model_.fsm);
      typename TransferMode<S>::Config tc;
      tc.transfer_speed = cfg.transfer_speed;
      tc.top_travel = cfg.top_travel;
      tc.overload_factor = cfg.overload_factor;
      tc.load_cell_full_scale = cfg.load_cell_full_scale;
      tc.saturated_speed_fraction = cfg.saturated_speed_fraction;
      tc.engage.settle_time = cfg.brake_settle_time;
      tc.engage.release_time = cfg.em2_release_time;
      tc.weighing = cfg.weighing;
      transfer_ = TransferMode<S>(tc, model_, cfg.brake);
      typename AssistanceMode<S>::Config ac;
      ac.unloading_rate = cfg.unloading_rate;
      ac.detector_kind = cfg.detector_kind;
      ac.detector = cfg.detector;
      ac.predictive = cfg.predictive;
      assistance_ = AssistanceMode<S>(ac, cfg.force, model_, cfg.brake);
      arrest_ = FallArrestMode<S>(cfg.arrest, cfg.actuator, cfg.brake, model_, cfg.force.friction);
      typename RecoveryLoop<S>::Config rc;
      rc.speed = cfg.recovery_speed;
      rc.gain = cfg.recovery_gain;
      rc.tolerance = cfg.recovery_tolerance;
      rc.settle = cfg.recovery_settle;
      recovery_ = FallRecoveryMode<S>(rc, model_, cfg.brake);
    }
    reset();
  }

  // An unconfigured controller: the safe command of the given robot's brake, nothing else.
  Command<S> unconfigured_step(const Measurements<S>& m) noexcept {
    (void)m;
    const Command<S> c = safe_command_for(cfg_);
    status_.mode = Mode::kFault;
    status_.em2_torque = c.em2_torque;
    status_.brake_torque_desired = c.brake_torque;
    status_.brake_angle_estimate = c.brake_angle;
    return c;
  }

  DUALMOTOR_ALWAYS_INLINE ModeInput<S> inputs(const Measurements<S>& m, const OperatorInput<S>& op,
                                              S dt) noexcept {
    const S h = (is_finite(dt) && dt > S(0)) ? dt : S(0);
    const S v0 = model_.kin.output_speed(m.w1, m.w2);
    const S x_abs = model_.kin.r * (m.theta1 / model_.kin.R1 + m.theta2 / model_.kin.R2);
    if (!st_.have_ref && is_finite(x_abs)) {
      st_.x0_ref = x_abs;
      st_.have_ref = true;
    }
    const bool force_new = !st_.have_force_stamp || m.force_stamp != st_.last_force_stamp;
    st_.last_force_stamp = m.force_stamp;
    st_.have_force_stamp = true;
    // Every member given, in order (no zero fill of the whole struct first: a memset call per
    // period with -Os); mass, mass_valid and force_target are set by step() after the request.
    ModeInput<S> in{&m, v0, x_abs - st_.x0_ref, h, force_new, op.jog, S(0), false, S(0), &servo_};
    // The initialiser is positional: ModeInput must have exactly these members in this order (a
    // member added to it must be added here too).
    struct Members {
      const Measurements<S>* m;
      S v0, x0, h;
      bool force_new;
      S jog, mass;
      bool mass_valid;
      S force_target;
      const ServoTracker<S>* servo;
    };
    static_assert(sizeof(ModeInput<S>) == sizeof(Members) &&
                      offsetof(ModeInput<S>, v0) == offsetof(Members, v0) &&
                      offsetof(ModeInput<S>, x0) == offsetof(Members, x0) &&
                      offsetof(ModeInput<S>, h) == offsetof(Members, h) &&
                      offsetof(ModeInput<S>, force_new) == offsetof(Members, force_new) &&
                      offsetof(ModeInput<S>, jog) == offsetof(Members, jog) &&
                      offsetof(ModeInput<S>, mass) == offsetof(Members, mass) &&
                      offsetof(ModeInput<S>, mass_valid) == offsetof(Members, mass_valid) &&
                      offsetof(ModeInput<S>, force_target) == offsetof(Members, force_target) &&
                      offsetof(ModeInput<S>, servo) == offsetof(Members, servo),
                  "ModeInput's members changed: update LiftController::inputs()");
    status_.v0 = in.v0;
    status_.x0 = in.x0;
    status_.force_measured = m.force;
    return in;
  }

  static bool to_event(Request r, Event& e) noexcept {
    switch (r) {
      case Request::kUp:
        e = Event::kUp;
        return true;
      case Request::kDown:
        e = Event::kDown;
        return true;
      case Request::kStop:
        e = Event::kStop;
        return true;
      case Request::kSwitchToAssistance:
        e = Event::kSwitchToAssistance;
        return true;
      case Request::kSwitchToTransfer:
        e = Event::kSwitchToTransfer;
        return true;
      case Request::kSetUnloadingForce:
        e = Event::kSetUnloadingForce;
        return true;
      case Request::kSetPatientMass:
        e = Event::kSetPatientMass;
        return true;
      case Request::kReset:
        e = Event::kReset;
        return true;
      case Request::kNone:
        break;
    }
    return false;  // not a Request value: refused, never mapped to another request
  }

  // Runs event `e` through the FSM; on acceptance performs its action and the entry of the new
  // mode. The only place where modes change.
  FsmOutcome apply(Event e, const ModeInput<S>& in, const OperatorInput<S>& op) noexcept {
    const Measurements<S>& m = *in.m;
    GuardInputs<S> gi;
    gi.strap_force = m.force;
    gi.v0 = in.v0;
    gi.mass = st_.mass;
    gi.mass_known = st_.mass_valid;
    gi.value = op.value;
    gi.fault_present = safety_.current().active();
    gi.fault_value = static_cast<S>(safety_.current().value);
    gi.fault_limit = static_cast<S>(safety_.current().limit);
    if (e == Event::kSwitchToAssistance && cfg_.arrest.method == ArrestLaw::kPlanner &&
        st_.mass_valid) {
      const ArrestFeasibility<S> f = arrest_feasibility_for(st_.mass);
      gi.arrest_checked = true;
      gi.arrest_feasible = f.feasible;
      gi.arrest_distance = f.distance_tolerable;
      gi.arrest_max_mass = f.max_mass;
    }
    const FsmOutcome o = fsm_.handle(e, gi);
    if (!o.accepted) return o;
    assemble_all_ = true;  // the event may change any block's state
    switch (e) {
      case Event::kUp:
        transfer_.set_direction(1);
        break;
      case Event::kDown:
        transfer_.set_direction(-1);
        break;
      case Event::kStop:
        transfer_.set_direction(0);
        break;
      case Event::kSetUnloadingForce:
        st_.force_target = op.value;
        status_.force_target = op.value;
        break;
      case Event::kSetPatientMass:
        st_.mass = op.value;
        st_.mass_valid = true;
        st_.source = MassSource::kOperator;
        break;
      case Event::kReset:
        safety_.request_reset();
        break;
      default:
        break;
    }
    if (o.to != o.from) enter(o.from, o.to, m, in);
    return o;
  }

  void enter(Mode from, Mode to, const Measurements<S>& m, const ModeInput<S>& in) noexcept {
    (void)in;
    switch (to) {
      case Mode::kTransfer:
        transfer_.enter(from, st_.last_em2);
        break;
      case Mode::kAssistance:
        assistance_.enter(m.force);
        break;
      case Mode::kFallArrest: {
        const typename AssistanceMode<S>::Detection& d = assistance_.detection();
        status_.detection = d.paper;
        status_.detection_rule = d.rule;
        status_.detection_height_lost = d.height_lost;
        arrest_.enter(d.paper.speed, st_.mass_valid ? st_.mass : S(-1), d.paper.height,
                      d.height_lost);
        break;
      }
      case Mode::kFallRecovery:
        recovery_.enter(assistance_.detection().paper.height);
        break;
      case Mode::kFault:
        break;
    }
  }

  // The active mode's block; the output is constructed in place (no copies). Fault: the safe
  // command (replaced by the output stage's safe command anyway).
  DUALMOTOR_ALWAYS_INLINE ModeOutput<S> step_active(const ModeInput<S>& in) noexcept {
    switch (fsm_.mode()) {
      case Mode::kTransfer:
        return transfer_.step(in);
      case Mode::kAssistance:
        return assistance_.step(in);
      case Mode::kFallArrest:
        return arrest_.step(in);
      case Mode::kFallRecovery:
        return recovery_.step(in);
      case Mode::kFault:
        break;
    }
    ModeOutput<S> o;
    o.command = safe_command(cfg_.brake);
    return o;
  }

  DUALMOTOR_ALWAYS_INLINE Command<S> run_mode(const ModeInput<S>& in,
                                              const OperatorInput<S>& op) noexcept {
    const ModeOutput<S> o = step_active(in);
    if (fsm_.mode() == Mode::kTransfer) {
      // Weighing: mass in use = max(last operator entry, valid still weighings since reset or
      // that entry). A patient partly supported by the floor weighs less, never more, and an
      // over-estimate only brakes harder (the safe side); an under-estimate lengthens a fall.
      const WeighingResult<S>& w = transfer_.weighing();
      if (w.valid && is_finite(w.mass) && (!st_.mass_valid || w.mass > st_.mass)) {
        st_.mass = w.mass;
        st_.mass_valid = true;
        st_.source = MassSource::kWeighed;
      }
    }
    status_.saturation |= o.saturation;
    if (fsm_.mode() == Mode::kFallArrest && arrest_.last().brake_fault) {
      // The arrest gave up after an escalation: latch brake_ineffective, the safe command.
      SafetyFault f;
      f.cause = FaultCause::kBrakeIneffective;
      f.value = static_cast<float>(arrest_.arrest().brake_check_value());
      f.limit = static_cast<float>(arrest_.arrest().brake_check_limit());
      safety_.raise(f);
      apply(Event::kFaultRaised, in, op);
      return safe_command(cfg_.brake);
    }
    if (o.has_event) {
      const FsmOutcome t = apply(o.event, in, op);
      // A detected fall is acted on in the period it is detected.
      if (t.accepted && t.from != t.to && t.to == Mode::kFallArrest) {
        const ModeOutput<S> a = arrest_.step(in);
        status_.saturation |= a.saturation;
        if (a.has_event) apply(a.event, in, op);
        return a.command;
      }
    }
    return o.command;
  }

  DUALMOTOR_ALWAYS_INLINE void output_stage(Command<S>& c, const ModeInput<S>& in,
                                            const OperatorInput<S>& op) noexcept {
    // x - x is 0 for a finite x and NaN otherwise: one test for the five values.
    const S nf = ((c.em1_velocity - c.em1_velocity) + (c.em1_torque - c.em1_torque)) +
                 ((c.em2_torque - c.em2_torque) + (c.brake_torque - c.brake_torque)) +
                 (c.brake_angle - c.brake_angle);
    const bool finite = nf == S(0);
    if (!finite) {
      status_.saturation |= kSatNonFinite;
      SafetyFault f;
      f.cause = FaultCause::kInternal;
      safety_.raise(f);
      if (fsm_.mode() != Mode::kFault) apply(Event::kFaultRaised, in, op);
      c = safe_command(cfg_.brake);
    }
    // The values are finite here, so |x| > t is x > t || x < -t (for any t): one comparison.
    const S t2 = model_.em2_peak_torque;
    if (std::abs(c.em2_torque) > t2) {
      c.em2_torque = clamp(c.em2_torque, -t2, t2);
      status_.saturation |= kSatEm2Torque;
    }
    const S w1 = model_.em1_no_load_speed;
    if (std::abs(c.em1_velocity) > w1) {
      c.em1_velocity = clamp(c.em1_velocity, -w1, w1);
      status_.saturation |= kSatEm1Velocity;
    }
    const S t1 = model_.em1_peak_torque;
    if (std::abs(c.em1_torque) > t1) {
      c.em1_torque = clamp(c.em1_torque, -t1, t1);
      status_.saturation |= kSatEm1Torque;
    }
    if (c.brake_angle < cfg_.brake.angle_open || c.brake_angle > cfg_.brake.angle_max) {
      c.brake_angle = clamp(c.brake_angle, cfg_.brake.angle_open, cfg_.brake.angle_max);
      status_.saturation |= kSatBrakeAngle;
    }
    const S tb = model_.brake_max_torque;
    if (c.brake_torque < S(0) || c.brake_torque > tb) {
      c.brake_torque = clamp(c.brake_torque, S(0), tb);
      status_.saturation |= kSatBrakeTorque;
    }
    c.em1_mode = Em1Mode::kVelocity;
  }

  // LiftStatus from the blocks. A block's part changes only in its own step or through
  // apply()/reset() (which set assemble_all_), so each period copies the common part and the
  // active block's part; every part is copied when the mode changes (assembled_status() is the
  // full assembly, which tests compare with this). @rt_safe
  DUALMOTOR_ALWAYS_INLINE void assemble_status(const Command<S>& c) noexcept {
    LiftStatus<S>& st = status_;
    const Mode mode = fsm_.mode();
    const bool all = assemble_all_ || mode != st.mode;
    assemble_all_ = false;
    st.mode = mode;
    st.fault = safety_.fault();
    st.em2_torque = c.em2_torque;
    st.brake_torque_desired = c.brake_torque;
    st.brake_angle_estimate = servo_.angle();
    if (all) {
      assemble_parts(st);
      return;
    }
    switch (mode) {
      case Mode::kTransfer:
        assemble_mass(st);
        st.weighing = transfer_.weighing();
        st.engaging = transfer_.state().engage.st.active;
        break;
      case Mode::kAssistance:
        assemble_assistance(st);
        st.engaging = assistance_.state().releasing;
        break;
      case Mode::kFallArrest:
        assemble_arrest(st);
        break;
      case Mode::kFallRecovery:
        st.recovery_target = recovery_.target();
        break;
      case Mode::kFault:
        break;
    }
  }

  void assemble_mass(LiftStatus<S>& st) const noexcept {
    st.patient_mass = st_.mass;
    st.mass_valid = st_.mass_valid;
    st.mass_source = st_.source;
  }
  void assemble_assistance(LiftStatus<S>& st) const noexcept {
    st.force_desired = assistance_.force_desired();
    st.em2_friction_torque = assistance_.state().friction_torque;
    st.em2_feedback_force = assistance_.state().feedback_force;
  }
  void assemble_arrest(LiftStatus<S>& st) const noexcept {
    st.fall_phase = arrest_.phase();
    const FallArrestOutput<S>& a = arrest_.last();
    st.v_ref = a.v_ref;
    st.em2_feedforward = a.em2_feedforward;
    st.arrest_status = a.plan.status;
    st.arrest_a_d = a.plan.a_d;
    st.arrest_stop_distance = a.plan.stop_distance_from_onset;
  }
  // Every block's part (st.mode must be set).
  void assemble_parts(LiftStatus<S>& st) const noexcept {
    assemble_mass(st);
    st.weighing = transfer_.weighing();
    st.force_target = st_.force_target;
    assemble_assistance(st);
    assemble_arrest(st);
    st.engaging = (st.mode == Mode::kTransfer && transfer_.state().engage.st.active) ||
                  (st.mode == Mode::kAssistance && assistance_.state().releasing);
    st.recovery_target = recovery_.target();
  }

  LiftConfig<S> cfg_{};
  Validation issues_{};
  bool valid_ = false;
  LiftModel<S> model_{};
  ModeFsm<S> fsm_{};
  SafetyMonitor<S> safety_{SafetyConfig<S>{}, prototype_params<S>()};
  TransferMode<S> transfer_{};
  AssistanceMode<S> assistance_{};
  FallArrestMode<S> arrest_{};
  FallRecoveryMode<S> recovery_{};
  ServoTracker<S> servo_{};
  State st_{};
  LiftStatus<S> status_{};
  bool assemble_all_ = true;  // the next assemble_status() copies every block's part
};

}  // namespace dualmotor
