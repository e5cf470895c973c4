// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The lift controller: the mode FSM, the per-mode controllers (transfer, assistance force
/// control, fall arrest, fall recovery, safe hold), weighing and the safety monitor, composed
/// into one `step(measurements, operator input) -> command` per control period. Every command
/// leaves through one output stage that guarantees finiteness and limits and reports limiting.

#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/control/brake.hpp"
#include "dualmotor/control/fall.hpp"
#include "dualmotor/control/force_control.hpp"
#include "dualmotor/control/fsm.hpp"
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
};

/// Bits of LiftStatus::saturation: which command or set-point was limited this period.
enum SaturationFlag : std::uint32_t {
  kSatNone = 0,                   ///< nothing limited
  kSatEm2Torque = 1u << 0,        ///< output stage: |em2_torque| limited to em2.peak_torque
  kSatEm1Velocity = 1u << 1,      ///< output stage: |em1_velocity| limited to EM1 no-load speed
  kSatBrakeAngle = 1u << 2,       ///< output stage: brake angle limited to [open, max]
  kSatBrakeTorque = 1u << 3,      ///< output stage: brake torque limited to [0, max]
  kSatNonFinite = 1u << 4,        ///< output stage: a non-finite command replaced (safe state)
  kSatForceController = 1u << 5,  ///< the force controller limited its EM2 torque
  kSatBrakeLaw = 1u << 6,         ///< the brake law asked for more than the brake gives
  kSatArrestEm2 = 1u << 7,        ///< the arrest's EM2 speed loop hit EM2's peak torque
  kSatJog = 1u << 8,              ///< jog outside [-1, 1] or non-finite
  kSatRecoverySpeed = 1u << 9,    ///< the recovery position loop hit recovery_speed
  kSatEm1Torque = 1u << 10,       ///< output stage: |em1_torque| limited
};

/// Where the patient mass in use comes from.
enum class MassSource : std::uint8_t {
  kNone = 0,      ///< unknown
  kWeighed = 1,   ///< a valid weighing in Transfer, larger than any since reset / last entry
  kOperator = 2,  ///< entered with Request::kSetPatientMass
};

/// Everything the lift controller needs. Build one with prototype() and adjust.
template <typename S = double>
struct LiftConfig {
  ActuatorParams<S> actuator = prototype_params<S>();  ///< the actuator
  ForceAlgorithm algorithm = ForceAlgorithm::kDob;     ///< preset `force` was built from (reported)
  ForceControlConfig<S> force{};                       ///< assistance force controller
  BrakeCalibration<S> brake{};                         ///< servo angle <-> brake torque
  FallDetectorConfig<S> detector{};                    ///< fall detection
  FallArrestConfig<S> arrest{};                        ///< arrest sequence (a_d, EM2 gain k, ...)
  WeighingConfig<S> weighing{};                        ///< patient weighing in Transfer
  SafetyConfig<S> safety{};                            ///< measurement checks
  FsmConfig<S> fsm{};                                  ///< guard limits
  S transfer_speed = S(0.04);                          ///< Transfer speed at jog = 1 [m/s]
  S recovery_speed = S(0.04);                          ///< FallRecovery's speed limit [m/s]
  S recovery_gain = S(2);                              ///< FallRecovery position loop gain [1/s]
  S recovery_tolerance = S(0.005);                     ///< |x0 - target| counted as arrived [m]
  S recovery_settle = S(0.2);     ///< arrived and still for this long: RecoveryDone [s]
  S unloading_force = S(200);     ///< unloading force after reset [N] (paper: 200 N)
  S unloading_rate = S(400);      ///< rate limit of the unloading force set-point [N/s]
  S brake_settle_time = S(0.05);  ///< wait after the servo estimate reached its target [s]
  S em2_release_time = S(0.2);    ///< ramp of EM2's torque to 0 once the brake holds [s]

  /// The prototype: actuator, brake calibration, limits and the force-controller preset `a`.
  static LiftConfig prototype(ForceAlgorithm a = ForceAlgorithm::kDob) noexcept {
    LiftConfig c;
    c.algorithm = a;
    c.actuator = prototype_params<S>();
    c.force = ForceControlConfig<S>::preset(a, c.actuator);
    c.brake = BrakeCalibration<S>::for_brake(c.actuator.brake);
    c.arrest = FallArrestConfig<S>::for_actuator(c.actuator);
    c.safety = SafetyConfig<S>::for_actuator(c.actuator);
    c.fsm = FsmConfig<S>::for_actuator(c.actuator);
    c.weighing.g = c.actuator.g;
    return c;
  }

  /// Every invalid field of every part, plus cross-checks between parts.
  Validation validate() const noexcept {
    Validation v = actuator.validate();
    v.merge(force.validate());
    brake.validate(v, "lift.brake");
    detector.validate(v, "lift.detector");
    arrest.validate(v, "lift.arrest");
    weighing.validate(v, "lift.weighing");
    safety.validate(v, "lift.safety");
    fsm.validate(v, "lift.fsm");
    const S hf_speed = actuator.em1.no_load_speed() * actuator.r / actuator.R1;
    v.range("lift", "transfer_speed", transfer_speed, 0.0, static_cast<double>(hf_speed), true,
            false, "must not exceed EM1's no-load output speed");
    v.range("lift", "recovery_speed", recovery_speed, 0.0, static_cast<double>(hf_speed), true,
            false, "must not exceed EM1's no-load output speed");
    v.positive("lift", "recovery_gain", recovery_gain);
    v.positive("lift", "recovery_tolerance", recovery_tolerance);
    v.non_negative("lift", "recovery_settle", recovery_settle);
    v.range("lift", "unloading_force", unloading_force, 0.0, static_cast<double>(fsm.hs_capacity),
            false, false, "must lie in [0, fsm.hs_capacity]");
    v.positive("lift", "unloading_rate", unloading_rate);
    v.non_negative("lift", "brake_settle_time", brake_settle_time);
    v.positive("lift", "em2_release_time", em2_release_time);
    v.range("lift.arrest", "em1_speed", arrest.em1_speed, 0.0,
            static_cast<double>(actuator.em1.no_load_speed()), false, false,
            "must not exceed EM1's no-load speed");
    v.range("lift.weighing", "g", weighing.g, static_cast<double>(actuator.g),
            static_cast<double>(actuator.g), false, false, "must equal actuator.g");
    return v;
  }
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
  S recovery_target = S(0);                 ///< FallRecovery target height [m]
  bool engaging = false;                    ///< a mode change's brake sequence is in progress
  std::uint32_t saturation = kSatNone;      ///< SaturationFlag bits of this period
};

/// The lift controller (SPEC §5 "Lift controller").
///
/// Output position `x0 = r (theta1/R1 + theta2/R2)` relative to its value at the first valid
/// measurement after construction/reset(). Modes:
/// - Transfer (HF): brake at angle_max, EM1 velocity `jog * transfer_speed * R1 / r`, EM2 0,
///   weighing runs. Coming from Assistance, the brake closes first while the force controller
///   keeps EM2 assisting; once the servo estimate has reached angle_max (+ brake_settle_time),
///   EM2's torque ramps to 0 over em2_release_time, then EM1 obeys the jog.
/// - Assistance (HS): EM2 applies the open-loop torque of the (ramped) unloading force while
///   the servo opens; once the estimate is below contact the force controller starts (from
///   reset) and its EM2 torque and EM1 offset speed are commanded; the fall detector runs.
/// - FallArrest: the FallArrest block (brake law, EM2 loop, EM1 downward, hand-over).
/// - FallRecovery (HF): EM1 lifts back to the detection height (P loop, limited speed).
/// - Fault: the safe command.
template <typename S = double>
class LiftController {
 public:
  /// Builds the controller. `cfg` must validate; if it does not, the prototype configuration is
  /// used instead and the controller stays in Fault (status().config_valid == false) until
  /// configure() gets a valid one.
  explicit LiftController(const LiftConfig<S>& cfg) noexcept
      : cfg_(cfg),
        kin_(cfg.actuator),
        fsm_(cfg.fsm),
        safety_(cfg.safety, cfg.actuator),
        det_(cfg.detector),
        arrest_(cfg.arrest, cfg.actuator, cfg.brake),
        weighing_(cfg.weighing),
        force_(cfg.force, Kinematics<S>(cfg.actuator)),
        servo_(cfg.brake.angle_max, cfg.brake.servo.max_speed) {
    valid_ = cfg.validate().ok();
    if (!valid_) apply(LiftConfig<S>::prototype());
    reset();
  }

  /// Replaces the configuration if it validates (then resets); otherwise keeps the old one and
  /// returns the issues. Accepted only in Transfer or Fault mode (never mid-assistance/arrest).
  Validation configure(const LiftConfig<S>& cfg) noexcept {
    Validation v = cfg.validate();
    if (fsm_.mode() != Mode::kTransfer && fsm_.mode() != Mode::kFault) {
      v.add(Issue{"lift", "mode", static_cast<double>(fsm_.mode()), 0.0, 0.0, false, false,
                  "configure() is accepted only in Transfer (0) or Fault (4) mode"});
    }
    if (!v.ok()) return v;
    valid_ = true;
    apply(cfg);
    reset();
    return v;
  }

  /// Back to power-up: Transfer mode (Fault if the configuration was invalid), brake closed,
  /// fault latch and history cleared, mass unknown, x0 reference taken at the next step.
  void reset() noexcept {
    fsm_.reset(valid_ ? Mode::kTransfer : Mode::kFault);
    safety_.reset();
    det_.reset();
    arrest_.reset();
    weighing_.reset();
    force_.reset();
    servo_ = ServoTracker<S>(cfg_.brake.angle_max, cfg_.brake.servo.max_speed);
    status_ = LiftStatus<S>{};
    status_.mode = fsm_.mode();
    status_.controller = cfg_.algorithm;
    status_.config_valid = valid_;
    status_.brake_holds_without_power = cfg_.actuator.brake.normally_closed;
    status_.force_target = cfg_.unloading_force;
    if (!valid_) {
      SafetyFault f;
      f.cause = FaultCause::kInternal;
      safety_.raise(f);
      status_.fault = f;
    }
    have_ref_ = false;
    x0_ref_ = S(0);
    last_force_stamp_ = kNoStamp;
    have_force_stamp_ = false;
    dir_ = 0;
    engaging_ = false;
    engage_time_ = S(0);
    em2_hold_ = S(0);
    fd_ = S(0);
    mass_ = S(0);
    mass_valid_ = false;
    source_ = MassSource::kNone;
    recovery_target_ = S(0);
    recovery_time_ = S(0);
    last_em2_ = S(0);
  }

  /// One control period: measurements `m`, operator input `op`, period `dt` [s]. @rt_safe
  Command<S> step(const Measurements<S>& m, const OperatorInput<S>& op, S dt) noexcept {
    LiftStatus<S>& st = status_;
    st.saturation = kSatNone;
    st.request_accepted = false;
    st.time = m.time;
    const S h = (is_finite(dt) && dt > S(0)) ? dt : S(0);

    // Derived measurements (NaN-tolerant: the safety monitor faults on them below).
    const S v0 = kin_.output_speed(m.w1, m.w2);
    const S x_abs = kin_.r * (m.theta1 / kin_.R1 + m.theta2 / kin_.R2);
    if (!have_ref_ && is_finite(x_abs)) {
      x0_ref_ = x_abs;
      have_ref_ = true;
    }
    const S x0 = x_abs - x0_ref_;
    fresh_ = !have_force_stamp_ || m.force_stamp != last_force_stamp_;
    last_force_stamp_ = m.force_stamp;
    have_force_stamp_ = true;
    st.v0 = v0;
    st.x0 = x0;
    st.force_measured = m.force;

    // 1. Safety: any cause latches and moves to Fault.
    safety_.step(m, dt);
    st.fault_present = safety_.current().active();
    st.power_loss_hazard =
        (m.faults & kFaultPowerLoss) != 0u && !cfg_.actuator.brake.normally_closed;
    if (safety_.latched() && fsm_.mode() != Mode::kFault) event(Event::kFaultRaised, m, v0, op);

    // 2. The operator's request.
    if (op.request != Request::kNone) {
      const FsmOutcome o = event(to_event(op.request), m, v0, op);
      st.request_accepted = o.accepted;
      if (!o.accepted) st.refusal = o.refusal;
    }

    // 3. The mode's controller (measurement events may change the mode on the way).
    Command<S> c = safe_command(cfg_.brake);
    switch (fsm_.mode()) {
      case Mode::kTransfer:
        c = transfer(m, v0, op, h);
        break;
      case Mode::kAssistance:
        c = assistance(m, v0, x0, op, h);
        break;
      case Mode::kFallArrest:
        c = fall_arrest(m, v0, op, h);
        break;
      case Mode::kFallRecovery:
        c = fall_recovery(m, v0, x0, op, h);
        break;
      case Mode::kFault:
        break;
    }
    if (fsm_.mode() == Mode::kFault) c = safe_command(cfg_.brake);

    // 4. The one output stage.
    c = output_stage(c, m, v0, op);
    servo_.step(c.brake_angle, h);
    last_em2_ = c.em2_torque;
    st.mode = fsm_.mode();
    st.fault = safety_.fault();
    st.em2_torque = c.em2_torque;
    st.brake_torque_desired = c.brake_torque;
    st.brake_angle_estimate = servo_.angle();
    st.fall_phase = arrest_.phase();
    st.patient_mass = mass_;
    st.mass_valid = mass_valid_;
    st.mass_source = source_;
    st.weighing = weighing_.result();
    st.force_desired = fd_;
    st.engaging = engaging_;
    st.recovery_target = recovery_target_;
    return c;
  }

  /// This period's status.
  const LiftStatus<S>& status() const noexcept { return status_; }
  /// The configuration in use.
  const LiftConfig<S>& config() const noexcept { return cfg_; }

 private:
  void apply(const LiftConfig<S>& cfg) noexcept {
    cfg_ = cfg;
    kin_ = Kinematics<S>(cfg.actuator);
    fsm_ = ModeFsm<S>(cfg.fsm);
    safety_ = SafetyMonitor<S>(cfg.safety, cfg.actuator);
    det_ = FallDetector<S>(cfg.detector);
    arrest_ = FallArrest<S>(cfg.arrest, cfg.actuator, cfg.brake);
    weighing_ = Weighing<S>(cfg.weighing);
    force_ = ForceController<S>(cfg.force, Kinematics<S>(cfg.actuator));
  }

  static Event to_event(Request r) noexcept {
    switch (r) {
      case Request::kUp:
        return Event::kUp;
      case Request::kDown:
        return Event::kDown;
      case Request::kStop:
        return Event::kStop;
      case Request::kSwitchToAssistance:
        return Event::kSwitchToAssistance;
      case Request::kSwitchToTransfer:
        return Event::kSwitchToTransfer;
      case Request::kSetUnloadingForce:
        return Event::kSetUnloadingForce;
      case Request::kSetPatientMass:
        return Event::kSetPatientMass;
      case Request::kReset:
        return Event::kReset;
      case Request::kNone:
        break;
    }
    return Event::kStop;
  }

  // Runs `e` through the FSM and performs the entry/transition actions.
  FsmOutcome event(Event e, const Measurements<S>& m, S v0, const OperatorInput<S>& op) noexcept {
    GuardInputs<S> gi;
    gi.strap_force = m.force;
    gi.v0 = v0;
    gi.mass = mass_;
    gi.mass_known = mass_valid_;
    gi.value = op.value;
    gi.fault_present = safety_.current().active();
    gi.fault_value = static_cast<S>(safety_.current().value);
    gi.fault_limit = static_cast<S>(safety_.current().limit);
    const FsmOutcome o = fsm_.handle(e, gi);
    if (!o.accepted) return o;
    switch (e) {
      case Event::kUp:
        dir_ = 1;
        break;
      case Event::kDown:
        dir_ = -1;
        break;
      case Event::kStop:
        dir_ = 0;
        break;
      case Event::kSetUnloadingForce:
        status_.force_target = op.value;
        break;
      case Event::kSetPatientMass:
        mass_ = op.value;
        mass_valid_ = true;
        source_ = MassSource::kOperator;
        break;
      case Event::kReset:
        safety_.request_reset();
        break;
      default:
        break;
    }
    if (o.to != o.from) enter(o.from, o.to, m);
    return o;
  }

  void enter(Mode from, Mode to, const Measurements<S>& m) noexcept {
    dir_ = 0;
    engage_time_ = S(0);
    switch (to) {
      case Mode::kTransfer:
        // From Assistance: close the brake first while EM2 keeps its torque.
        engaging_ = from == Mode::kAssistance;
        em2_hold_ = last_em2_;
        weighing_.reset();
        det_.reset();
        break;
      case Mode::kAssistance: {
        engaging_ = true;  // the brake opens first, EM2 takes the load open-loop
        const S f = is_finite(m.force) ? m.force : S(0);
        fd_ = clamp(f, S(0), cfg_.fsm.hs_capacity);
        det_.reset();
        force_.reset();
        break;
      }
      case Mode::kFallArrest:
        engaging_ = false;
        status_.detection = det_.detection();
        arrest_.start(det_.detection().speed, mass_valid_ ? mass_ : S(-1), servo_.angle());
        break;
      case Mode::kFallRecovery:
        engaging_ = false;
        recovery_target_ = det_.detection().height;
        recovery_time_ = S(0);
        break;
      case Mode::kFault:
        engaging_ = false;
        break;
    }
  }

  Command<S> transfer(const Measurements<S>& m, S v0, const OperatorInput<S>& op, S h) noexcept {
    Command<S> c = safe_command(cfg_.brake);
    // Weighing: mass in use = max(last operator entry, valid still weighings since reset or
    // that entry). A patient partly supported by the floor weighs less, never more, and an
    // over-estimate only brakes harder (the safe side); an under-estimate lengthens a fall.
    const WeighingResult<S>& w = weighing_.step(v0, m.force, fresh_, h);
    if (w.valid && is_finite(w.mass) && (!mass_valid_ || w.mass > mass_)) {
      mass_ = w.mass;
      mass_valid_ = true;
      source_ = MassSource::kWeighed;
    }
    if (engaging_) {
      // Brake closing: hold EM2's last torque until the servo has arrived, then ramp it out.
      const bool closed = servo_.angle() >= cfg_.brake.angle_max;
      if (closed) engage_time_ += h;
      const S t_rel = engage_time_ - cfg_.brake_settle_time;
      S k = S(1);
      if (t_rel > S(0)) k = S(1) - t_rel / cfg_.em2_release_time;
      if (k <= S(0)) {
        k = S(0);
        engaging_ = false;
      }
      c.em2_torque = em2_hold_ * k;
      c.em1_velocity = S(0);
      return c;
    }
    S jog = op.jog;
    if (!is_finite(jog)) {
      jog = S(0);
      status_.saturation |= kSatJog;
    } else if (jog > S(1) || jog < S(-1)) {
      jog = clamp(jog, S(-1), S(1));
      status_.saturation |= kSatJog;
    }
    const S dir = dir_ != 0 ? static_cast<S>(dir_) : jog;
    c.em1_velocity = dir * cfg_.transfer_speed * kin_.R1 / kin_.r;
    return c;
  }

  Command<S> assistance(const Measurements<S>& m, S v0, S x0, const OperatorInput<S>& op,
                        S h) noexcept {
    // Fall detection first: a fall this period goes straight to the arrest.
    if (det_.step(v0, x0, m.time, h)) {
      event(Event::kFallDetected, m, v0, op);
      return fall_arrest(m, v0, op, h);
    }
    // Unloading set-point, rate limited.
    const S target = clamp(status_.force_target, S(0), cfg_.fsm.hs_capacity);
    const S df = cfg_.unloading_rate * h;
    fd_ = fd_ < target - df ? fd_ + df : (fd_ > target + df ? fd_ - df : target);
    Command<S> c;
    c.em1_mode = Em1Mode::kVelocity;
    c.brake_angle = cfg_.brake.angle_open;
    c.brake_torque = S(0);
    if (engaging_) {
      c.em2_torque = kin_.tau2_for_force(fd_);
      c.em1_velocity = S(0);
      if (servo_.angle() <= cfg_.brake.angle_contact) {
        engaging_ = false;
        force_.reset();
      }
      return c;
    }
    ForceControlInput<S> in;
    in.force_desired = fd_;
    in.force_measured = m.force;
    in.force_age = m.force_stamp == kNoStamp ? S(1e6) : to_seconds<S>(m.time - m.force_stamp);
    in.force_new = fresh_;
    in.v0 = v0;
    in.w1 = m.w1;
    in.w2 = m.w2;
    const ForceControlOutput<S> o = force_.step(in, h);
    if (o.saturated) status_.saturation |= kSatForceController;
    status_.em2_friction_torque = o.friction_torque;
    status_.em2_feedback_force = o.feedback_force;
    c.em2_torque = o.em2_torque;
    c.em1_velocity = o.em1_velocity;
    return c;
  }

  Command<S> fall_arrest(const Measurements<S>& m, S v0, const OperatorInput<S>& op, S h) noexcept {
    FallArrestInput<S> in;
    in.v0 = v0;
    in.w1 = m.w1;
    in.w2 = m.w2;
    const FallArrestOutput<S> o = arrest_.step(in, h);
    if (o.em2_saturated) status_.saturation |= kSatArrestEm2;
    if (o.brake_saturated) status_.saturation |= kSatBrakeLaw;
    status_.v_ref = o.v_ref;
    status_.em2_feedforward = o.em2_feedforward;
    Command<S> c;
    c.em1_mode = Em1Mode::kVelocity;
    c.em1_velocity = o.em1_velocity;
    c.em2_torque = o.em2_torque;
    c.brake_torque = o.brake_torque;
    c.brake_angle = o.brake_angle;
    if (o.phase_changed && o.phase == FallPhase::kHandOver) event(Event::kEm2Stopped, m, v0, op);
    if (o.phase_changed && o.phase == FallPhase::kStopped) event(Event::kAtRest, m, v0, op);
    return c;
  }

  Command<S> fall_recovery(const Measurements<S>& m, S v0, S x0, const OperatorInput<S>& op,
                           S h) noexcept {
    Command<S> c = safe_command(cfg_.brake);
    const S e = recovery_target_ - x0;
    S v = cfg_.recovery_gain * e;
    if (!is_finite(v)) v = S(0);
    if (v > cfg_.recovery_speed || v < -cfg_.recovery_speed) {
      v = clamp(v, -cfg_.recovery_speed, cfg_.recovery_speed);
      status_.saturation |= kSatRecoverySpeed;
    }
    c.em1_velocity = v * kin_.R1 / kin_.r;
    const bool arrived = std::abs(e) <= cfg_.recovery_tolerance && std::abs(v0) < S(0.01);
    recovery_time_ = arrived ? recovery_time_ + h : S(0);
    if (arrived && recovery_time_ >= cfg_.recovery_settle) {
      event(Event::kRecoveryDone, m, v0, op);
      c.em1_velocity = S(0);
    }
    return c;
  }

  Command<S> output_stage(Command<S> c, const Measurements<S>& m, S v0,
                          const OperatorInput<S>& op) noexcept {
    const bool finite = is_finite(c.em1_velocity) && is_finite(c.em1_torque) &&
                        is_finite(c.em2_torque) && is_finite(c.brake_torque) &&
                        is_finite(c.brake_angle);
    if (!finite) {
      status_.saturation |= kSatNonFinite;
      SafetyFault f;
      f.cause = FaultCause::kInternal;
      safety_.raise(f);
      if (fsm_.mode() != Mode::kFault) event(Event::kFaultRaised, m, v0, op);
      c = safe_command(cfg_.brake);
    }
    const S t2 = cfg_.actuator.em2.peak_torque;
    if (c.em2_torque > t2 || c.em2_torque < -t2) {
      c.em2_torque = clamp(c.em2_torque, -t2, t2);
      status_.saturation |= kSatEm2Torque;
    }
    const S w1 = cfg_.actuator.em1.no_load_speed();
    if (c.em1_velocity > w1 || c.em1_velocity < -w1) {
      c.em1_velocity = clamp(c.em1_velocity, -w1, w1);
      status_.saturation |= kSatEm1Velocity;
    }
    const S t1 = cfg_.actuator.em1.usable_peak_torque();
    if (c.em1_torque > t1 || c.em1_torque < -t1) {
      c.em1_torque = clamp(c.em1_torque, -t1, t1);
      status_.saturation |= kSatEm1Torque;
    }
    if (c.brake_angle < cfg_.brake.angle_open || c.brake_angle > cfg_.brake.angle_max) {
      c.brake_angle = clamp(c.brake_angle, cfg_.brake.angle_open, cfg_.brake.angle_max);
      status_.saturation |= kSatBrakeAngle;
    }
    const S tb = cfg_.brake.max_torque();
    if (c.brake_torque < S(0) || c.brake_torque > tb) {
      c.brake_torque = clamp(c.brake_torque, S(0), tb);
      status_.saturation |= kSatBrakeTorque;
    }
    c.em1_mode = Em1Mode::kVelocity;
    return c;
  }

  LiftConfig<S> cfg_;
  bool valid_ = true;
  Kinematics<S> kin_;
  ModeFsm<S> fsm_;
  SafetyMonitor<S> safety_;
  FallDetector<S> det_;
  FallArrest<S> arrest_;
  Weighing<S> weighing_;
  ForceController<S> force_;
  ServoTracker<S> servo_;
  LiftStatus<S> status_{};
  bool have_ref_ = false;
  S x0_ref_ = S(0);
  Tick last_force_stamp_ = kNoStamp;
  bool have_force_stamp_ = false;
  bool fresh_ = false;
  int dir_ = 0;
  bool engaging_ = false;
  S engage_time_ = S(0);
  S em2_hold_ = S(0);
  S fd_ = S(0);
  S mass_ = S(0);
  bool mass_valid_ = false;
  MassSource source_ = MassSource::kNone;
  S recovery_target_ = S(0);
  S recovery_time_ = S(0);
  S last_em2_ = S(0);
};

}  // namespace dualmotor
