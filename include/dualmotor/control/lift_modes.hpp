// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The lift controller's mode blocks: Transfer, Assistance, FallArrest and FallRecovery (Fault
/// has no block: it is the safe command). Each is a Config + State + step() block that returns
/// its command and at most one event; none calls back into the FSM. LiftController applies the
/// events once per period. The three sequences that used to live in the controller are blocks
/// here too: BrakeEngage (close the brake, then hand EM2's torque over), RampLimiter (the
/// unloading-force set-point) and RecoveryLoop (the position loop back to the detection height).

#include <cstddef>
#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/control/brake.hpp"
#include "dualmotor/control/fall.hpp"
#include "dualmotor/control/fall_detection.hpp"
#include "dualmotor/control/force_control.hpp"
#include "dualmotor/control/fsm.hpp"
#include "dualmotor/control/lift_model.hpp"
#include "dualmotor/control/safety.hpp"
#include "dualmotor/control/weighing.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/time.hpp"

namespace dualmotor {

/// Bits of LiftStatus::saturation: which command or set-point was limited this period.
enum SaturationFlag : std::uint32_t {
  kSatNone = 0,                      ///< nothing limited
  kSatEm2Torque = 1u << 0,           ///< output stage: |em2_torque| limited to em2.peak_torque
  kSatEm1Velocity = 1u << 1,         ///< output stage: |em1_velocity| limited to EM1 no-load speed
  kSatBrakeAngle = 1u << 2,          ///< output stage: brake angle limited to [open, max]
  kSatBrakeTorque = 1u << 3,         ///< output stage: brake torque limited to [0, max]
  kSatNonFinite = 1u << 4,           ///< output stage: a non-finite command replaced (safe state)
  kSatForceController = 1u << 5,     ///< the force controller limited its EM2 torque
  kSatBrakeLaw = 1u << 6,            ///< the brake law asked for more than the brake gives
  kSatArrestEm2 = 1u << 7,           ///< the arrest's EM2 speed loop hit EM2's peak torque
  kSatJog = 1u << 8,                 ///< jog outside [-1, 1] or non-finite
  kSatRecoverySpeed = 1u << 9,       ///< the recovery position loop hit recovery_speed
  kSatEm1Torque = 1u << 10,          ///< output stage: |em1_torque| limited
  kSatOverload = 1u << 11,           ///< Transfer: upward motion refused, the strap load is above
                                     ///< overload_factor x the rated load (lowering allowed)
  kSatTopLimit = 1u << 12,           ///< Transfer: upward motion refused at the top travel limit
                                     ///< (LiftConfig::top_travel; lowering allowed)
  kSatLoadCellSaturated = 1u << 13,  ///< Transfer: the load cell reads its full scale: upward
                                     ///< motion refused, lowering at the slow saturated speed
  kSatBrakeIneffective = 1u << 14,   ///< alarm, FallArrest: the brake's deceleration was missing
                                     ///< at its expected time; EM2 and EM1 brake instead
                                     ///< (set every period of that arrest)
};

/// What every mode block sees in a period.
template <typename S = double>
struct ModeInput {
  const Measurements<S>* m = nullptr;      ///< this period's measurements (never null in step)
  S v0 = S(0);                             ///< output speed from the encoders [m/s]
  S x0 = S(0);                             ///< output position relative to reset [m]
  S h = S(0);                              ///< period, 0 when the given dt was invalid [s]
  bool force_new = false;                  ///< a new load-cell sample arrived this period
  S jog = S(0);                            ///< operator jog (Transfer) [-]
  S mass = S(0);                           ///< patient mass in use [kg]
  bool mass_valid = false;                 ///< the mass is known
  S force_target = S(0);                   ///< unloading force requested [N]
  const ServoTracker<S>* servo = nullptr;  ///< the one servo estimate (before this period)
};

/// What a mode block returns: its command, the saturation bits it caused, at most one event.
template <typename S = double>
struct ModeOutput {
  Command<S> command{};                 ///< the period's command (before the output stage)
  std::uint32_t saturation = kSatNone;  ///< SaturationFlag bits
  bool has_event = false;               ///< `event` is set
  Event event = Event::kStop;           ///< the event for the FSM (applied by the controller)
};

namespace detail {
/// A block's output with EM1 in velocity mode at `w1` (no EM1 torque), EM2 at `em2`, the brake
/// at `brake_torque` / `brake_angle`. Every member given, in order (no zero fill of the output
/// first: a memset call per period with -Os). @rt_safe
template <typename S>
ModeOutput<S> mode_output(S w1, S em2, S brake_torque, S brake_angle, std::uint32_t saturation,
                          bool has_event, Event event) noexcept {
  struct CommandMembers {
    Em1Mode mode;
    S w1, t1, t2, tb, angle;
  };
  struct OutputMembers {
    CommandMembers c;
    std::uint32_t saturation;
    bool has_event;
    Event event;
  };
  static_assert(sizeof(Command<S>) == sizeof(CommandMembers) &&
                    offsetof(Command<S>, em1_velocity) == offsetof(CommandMembers, w1) &&
                    offsetof(Command<S>, em1_torque) == offsetof(CommandMembers, t1) &&
                    offsetof(Command<S>, em2_torque) == offsetof(CommandMembers, t2) &&
                    offsetof(Command<S>, brake_torque) == offsetof(CommandMembers, tb) &&
                    offsetof(Command<S>, brake_angle) == offsetof(CommandMembers, angle) &&
                    sizeof(ModeOutput<S>) == sizeof(OutputMembers) &&
                    offsetof(ModeOutput<S>, saturation) == offsetof(OutputMembers, saturation) &&
                    offsetof(ModeOutput<S>, has_event) == offsetof(OutputMembers, has_event) &&
                    offsetof(ModeOutput<S>, event) == offsetof(OutputMembers, event),
                "Command's or ModeOutput's members changed: update detail::mode_output()");
  return ModeOutput<S>{Command<S>{Em1Mode::kVelocity, w1, S(0), em2, brake_torque, brake_angle},
                       saturation, has_event, event};
}
}  // namespace detail

/// A set-point rate limiter: moves towards its target by at most `rate * dt` per step.
template <typename S = double>
struct RampLimiter {
  S value = S(0);  ///< current set-point

  /// One step towards `target` at `rate` [unit/s] over `dt` [s]. @rt_safe
  S step(S target, S rate, S dt) noexcept {
    const S d = rate * dt;
    value = value < target - d ? value + d : (value > target + d ? value - d : target);
    return value;
  }
};

/// Closing the brake while EM2 still carries the load, then handing the load over: EM2 keeps
/// its last torque until the servo estimate reaches the closed angle and `settle_time` passed,
/// then its torque ramps to 0 over `release_time`.
template <typename S = double>
struct BrakeEngage {
  /// Parameters.
  struct Config {
    S settle_time = S(0.05);  ///< wait after the estimate reached angle_max [s]
    S release_time = S(0.2);  ///< ramp of EM2's torque to 0 [s], > 0
  };
  /// State.
  struct State {
    bool active = false;  ///< a hand-over is in progress
    S time = S(0);        ///< time since the estimate reached angle_max [s]
    S em2_hold = S(0);    ///< EM2 torque being handed over [N m]
  };
  State st{};  ///< the state

  /// Starts a hand-over of EM2 torque `em2` [N m] (or none when `active` is false).
  void start(bool active, S em2) noexcept {
    st = State{};
    st.active = active;
    st.em2_hold = em2;
  }
  /// One period: `closed` is true once the servo estimate reached angle_max. @return EM2's
  /// torque [N m]; st.active turns false when the hand-over is complete. @rt_safe
  S step(const Config& c, bool closed, S h) noexcept {
    if (closed) st.time += h;
    const S t_rel = st.time - c.settle_time;
    S k = S(1);
    if (t_rel > S(0)) k = S(1) - t_rel / c.release_time;
    if (k <= S(0)) {
      k = S(0);
      st.active = false;
    }
    return st.em2_hold * k;
  }
};

/// Transfer (HF): brake closed, EM1 moves the patient at the operator's jog or latched Up/Down,
/// EM2 off, weighing runs. Coming from Assistance the brake closes first (BrakeEngage).
template <typename S = double>
class TransferMode {
 public:
  /// Parameters.
  struct Config {
    S transfer_speed = S(0.04);            ///< speed at jog = 1 [m/s]
    S overload_factor = S(1.03);           ///< upward motion refused above this x the rated load
                                           ///< (FsmLimits::mass_max g) [-]
    S top_travel = S(2.0);                 ///< upward motion refused at x0 >= this [m]
    S load_cell_full_scale = S(5000);      ///< a reading at or above this is saturated [N]
    S saturated_speed_fraction = S(0.25);  ///< lowering speed on a saturated reading, of
                                           ///< transfer_speed [-]
    typename BrakeEngage<S>::Config engage{};  ///< brake hand-over
    WeighingConfig<S> weighing{};              ///< patient weighing
  };
  /// State (reset as a whole on entry).
  struct State {
    int dir = 0;              ///< latched Up (+1) / Down (-1) / none
    BrakeEngage<S> engage{};  ///< the brake hand-over
  };

  TransferMode() noexcept = default;
  /// The block with `cfg`, for the actuator's kinematics and brake calibration in `model`/`cal`.
  TransferMode(const Config& cfg, const LiftModel<S>& model,
               const BrakeCalibration<S>& cal) noexcept
      : cfg_(cfg),
        kin_(model.kin),
        cal_(cal),
        weighing_(cfg.weighing),
        overload_(cfg.overload_factor * model.fsm.mass_max * model.fsm.g) {}

  /// Entry from `from` with EM2's last torque `em2_last` [N m].
  void enter(Mode from, S em2_last) noexcept {
    st_ = State{};
    st_.engage.start(from == Mode::kAssistance, em2_last);
    weighing_.reset();
  }
  /// Latches a direction (+1 up, -1 down, 0 stop).
  void set_direction(int dir) noexcept { st_.dir = dir; }

  /// One period. @rt_safe
  ModeOutput<S> step(const ModeInput<S>& in) noexcept {
    ModeOutput<S> o;
    o.command = safe_command(cal_);
    // A saturated reading (the cell at its full scale) tells no load: it is not weighed.
    const bool saturated = in.m->force >= cfg_.load_cell_full_scale;
    weighing_.step(in.v0, in.m->force, in.force_new && !saturated, in.h);
    if (st_.engage.st.active) {
      const bool closed = in.servo != nullptr && in.servo->angle() >= cal_.angle_max;
      o.command.em2_torque = st_.engage.step(cfg_.engage, closed, in.h);
      o.command.em1_velocity = S(0);
      return o;
    }
    S jog = in.jog;
    if (!is_finite(jog)) {
      jog = S(0);
      o.saturation |= kSatJog;
    } else if (jog > S(1) || jog < S(-1)) {
      jog = clamp(jog, S(-1), S(1));
      o.saturation |= kSatJog;
    }
    S dir = st_.dir != 0 ? static_cast<S>(st_.dir) : jog;
    // Overload (or a NaN load): no upward motion; lowering and holding stay allowed.
    if (dir > S(0) && !(in.m->force <= overload_)) {
      dir = S(0);
      o.saturation |= kSatOverload;
    }
    // The top travel limit: no upward motion at or above it (NaN position: none either).
    if (dir > S(0) && !(in.x0 < cfg_.top_travel)) {
      dir = S(0);
      o.saturation |= kSatTopLimit;
    }
    S speed = cfg_.transfer_speed;
    if (saturated) {
      // The load is unknown: never up; lowering slowly (EM1 on its encoder), holding allowed.
      o.saturation |= kSatLoadCellSaturated;
      if (dir > S(0)) dir = S(0);
      speed = cfg_.saturated_speed_fraction * cfg_.transfer_speed;
    }
    o.command.em1_velocity = dir * speed * kin_.R1 / kin_.r;
    return o;
  }

  /// The weighing block's current result.
  const WeighingResult<S>& weighing() const noexcept { return weighing_.result(); }
  /// The state.
  const State& state() const noexcept { return st_; }

 private:
  Config cfg_{};
  Kinematics<S> kin_{};
  BrakeCalibration<S> cal_{};
  Weighing<S> weighing_{};
  S overload_ = S(2748);  // strap load above which upward motion is refused [N]
  State st_{};
};

/// Assistance (HS): EM2 applies the open-loop torque of the (ramped) unloading force while the
/// servo opens; once the estimate is below contact the force controller runs; the fall detector
/// runs every period and a detection is this block's event.
template <typename S = double>
class AssistanceMode {
 public:
  /// Parameters.
  struct Config {
    S unloading_rate = S(400);  ///< rate limit of the set-point [N/s]
    FallDetectorKind detector_kind = FallDetectorKind::kPaperSpeed;  ///< which detector
    FallDetectorConfig<S> detector{};                                ///< the paper's detector
    PredictiveFallDetectorConfig<S> predictive{};                    ///< the predictive detector
  };
  /// State (reset as a whole on entry).
  struct State {
    bool releasing = false;    ///< the brake is opening, EM2 open loop
    RampLimiter<S> force{};    ///< the unloading-force set-point [N]
    S friction_torque = S(0);  ///< friction compensation part of EM2's torque [N m]
    S feedback_force = S(0);   ///< PID correction / DOB estimate [N]
  };
  /// A detection, as both detectors report it.
  struct Detection {
    FallDetection<S> paper{};         ///< time, speed, height (both detectors fill it)
    FallRule rule = FallRule::kNone;  ///< the rule that fired (kSpeed for the paper detector)
    S height_lost = S(0);             ///< height lost between the onset and the detection [m]
  };

  AssistanceMode() noexcept = default;
  /// The block with `cfg` and the force controller `force` for the actuator in `model`.
  AssistanceMode(const Config& cfg, const ForceControlConfig<S>& force, const LiftModel<S>& model,
                 const BrakeCalibration<S>& cal) noexcept
      : cfg_(cfg),
        kin_(model.kin),
        cal_(cal),
        hs_capacity_(model.fsm.hs_capacity),
        force_(force, model.kin),
        det_(cfg.detector),
        pred_(cfg.predictive) {}

  /// Back to power-up (set-point 0, no detection).
  void reset() noexcept {
    st_ = State{};
    det_.reset();
    pred_.reset();
    det_rec_ = Detection{};
    have_peak_ = false;
    force_.reset();
  }
  /// Entry with the strap force `strap_force` [N] taken over by EM2 open loop. (The last
  /// friction/feedback figures are kept for the status until the force controller runs.)
  void enter(S strap_force) noexcept {
    const S friction = st_.friction_torque, feedback = st_.feedback_force;
    st_ = State{};
    st_.friction_torque = friction;
    st_.feedback_force = feedback;
    st_.releasing = true;
    const S f = is_finite(strap_force) ? strap_force : S(0);
    st_.force.value = clamp(f, S(0), hs_capacity_);
    det_.reset();
    pred_.reset();
    det_rec_ = Detection{};
    have_peak_ = false;
    force_.reset();
  }

  /// One period. Event kFallDetected when a fall is detected. @rt_safe
  ModeOutput<S> step(const ModeInput<S>& in) noexcept {
    const Measurements<S>& m = *in.m;
    if (detect(in)) {
      ModeOutput<S> o;
      o.has_event = true;
      o.event = Event::kFallDetected;
      return o;
    }
    const S target = clamp(in.force_target, S(0), hs_capacity_);
    const S fd = st_.force.step(target, cfg_.unloading_rate, in.h);
    if (st_.releasing) {
      const S em2 = kin_.tau2_for_force(fd);
      if (in.servo != nullptr && in.servo->angle() <= cal_.angle_contact) {
        st_.releasing = false;
        force_.reset();
      }
      return output(S(0), em2, kSatNone);
    }
    ForceControlInput<S> fi;
    fi.force_desired = fd;
    fi.force_measured = m.force;
    fi.force_age =
        m.force_stamp == kNoStamp ? S(1e6) : to_seconds<S>(tick_diff(m.time, m.force_stamp));
    fi.force_new = in.force_new;
    fi.v0 = in.v0;
    fi.w1 = m.w1;
    fi.w2 = m.w2;
    const ForceControlOutput<S> f = force_.step(fi, in.h);
    st_.friction_torque = f.friction_torque;
    st_.feedback_force = f.feedback_force;
    return output(f.em1_velocity, f.em2_torque, f.saturated ? kSatForceController : kSatNone);
  }

  /// The last detection (valid once detected).
  const Detection& detection() const noexcept { return det_rec_; }
  /// The unloading-force set-point in use [N].
  S force_desired() const noexcept { return st_.force.value; }
  /// The state.
  const State& state() const noexcept { return st_; }

 private:
  // The block's output without an event: EM1 in velocity mode at `w1`, EM2 at `em2`, the
  // brake open.
  ModeOutput<S> output(S w1, S em2, std::uint32_t saturation) const noexcept {
    return detail::mode_output(w1, em2, S(0), cal_.angle_open, saturation, false, Event::kStop);
  }

  bool detect(const ModeInput<S>& in) noexcept {
    const Measurements<S>& m = *in.m;
    if (cfg_.detector_kind == FallDetectorKind::kPredictive) {
      FallDetectionInput<S> di;
      di.v0 = in.v0;
      di.x0 = in.x0;
      di.mass = in.mass_valid ? in.mass : S(0);
      di.strap_force = m.force;
      di.strap_force_new = in.force_new;
      di.strap_force_age =
          m.force_stamp == kNoStamp ? S(1e6) : to_seconds<S>(tick_diff(m.time, m.force_stamp));
      const FallDetectionResult<S>& r = pred_.step(di, in.h);
      if (!r.detected) return false;
      det_rec_.paper.detected = true;
      det_rec_.paper.time = m.time;
      det_rec_.paper.crossing_time = tick_diff(m.time, to_ticks(r.onset_age));
      det_rec_.paper.speed = r.speed;
      det_rec_.paper.height = r.height;
      det_rec_.rule = r.rule;
      det_rec_.height_lost = r.height_lost;
      return true;
    }
    // The paper's detector knows no onset: the height lost is counted from the peak hold of x0
    // (the highest recent height, sinking at predictive.onset_decay), as the predictive
    // detector does.
    if (is_finite(in.x0)) {
      const S sunk = peak_x_ - cfg_.predictive.onset_decay * in.h;
      peak_x_ = (!have_peak_ || in.x0 > sunk) ? in.x0 : sunk;
      have_peak_ = true;
    }
    if (!det_.step(in.v0, in.x0, m.time, in.h)) return false;
    det_rec_.paper = det_.detection();
    det_rec_.rule = FallRule::kSpeed;
    const S lost = peak_x_ - det_rec_.paper.height;
    det_rec_.height_lost = lost > S(0) ? lost : S(0);
    return true;
  }

  Config cfg_{};
  Kinematics<S> kin_{};
  BrakeCalibration<S> cal_{};
  S hs_capacity_ = S(0);
  ForceController<S> force_{};
  FallDetector<S> det_{};
  PredictiveFallDetector<S> pred_{};
  Detection det_rec_{};
  S peak_x_ = S(0);         // paper detector: peak hold of x0 [m]
  bool have_peak_ = false;  // peak_x_ is set
  State st_{};
};

/// FallArrest: the FallArrest block (brake law or planner, EM2 loop, EM1 downward, hand-over).
/// Events: kEm2Stopped when EM2 stopped (hand-over to HF), kAtRest once at rest.
template <typename S = double>
class FallArrestMode {
 public:
  FallArrestMode() noexcept
      : arrest_(FallArrestConfig<S>{}, prototype_params<S>(), BrakeCalibration<S>{}) {}
  /// The block for the actuator `p`, calibration `cal` and the model's planner configuration.
  /// `em2_friction` is the EM2 line's friction model (the brake check counts it out).
  FallArrestMode(const FallArrestConfig<S>& cfg, const ActuatorParams<S>& p,
                 const BrakeCalibration<S>& cal, const LiftModel<S>& model,
                 const TanhFriction<S>& em2_friction = TanhFriction<S>{}) noexcept
      : arrest_(cfg, p, cal, model.planner, em2_friction) {}

  /// Entry: detection speed `v_detect` [m/s] at height `x_det` [m], `lost` [m] already lost
  /// since the onset, patient mass `mass` [kg] (<= 0: unknown).
  void enter(S v_detect, S mass, S x_det, S lost) noexcept {
    arrest_.start(v_detect, mass, x_det, lost);
  }
  /// Back to power-up (Idle).
  void reset() noexcept {
    arrest_.reset();
    last_ = FallArrestOutput<S>{};
  }
  /// One period. @rt_safe
  ModeOutput<S> step(const ModeInput<S>& in) noexcept {
    FallArrestInput<S> fi;
    fi.v0 = in.v0;
    fi.w1 = in.m->w1;
    fi.w2 = in.m->w2;
    fi.x0 = in.x0;
    fi.force = in.m->force;
    fi.force_new = in.force_new;
    fi.servo = in.servo;
    arrest_.step_into(fi, in.h, last_);  // in place: last_ holds the law's plan (see FallArrest)
    std::uint32_t sat = kSatNone;
    if (last_.em2_saturated) sat |= kSatArrestEm2;
    if (last_.brake_saturated) sat |= kSatBrakeLaw;
    if (last_.brake_ineffective) sat |= kSatBrakeIneffective;
    // A phase change to HandOver (EM2 stopped) or to Stopped (at rest) is the block's event.
    const bool has_event = last_.phase_changed && (last_.phase == FallPhase::kHandOver ||
                                                   last_.phase == FallPhase::kStopped);
    const Event event = last_.phase == FallPhase::kHandOver ? Event::kEm2Stopped : Event::kAtRest;
    return detail::mode_output(last_.em1_velocity, last_.em2_torque, last_.brake_torque,
                               last_.brake_angle, sat, has_event, event);
  }
  /// The arrest's phase.
  FallPhase phase() const noexcept { return arrest_.phase(); }
  /// The last output (v_ref, feedforward, plan).
  const FallArrestOutput<S>& last() const noexcept { return last_; }
  /// The arrest block (the brake check's figures).
  const FallArrest<S>& arrest() const noexcept { return arrest_; }

 private:
  FallArrest<S> arrest_;
  FallArrestOutput<S> last_{};
};

/// The recovery position loop: EM1 drives the output to a target height with a P loop and a
/// speed limit; arrival = within tolerance and still for `settle` seconds.
template <typename S = double>
struct RecoveryLoop {
  /// Parameters.
  struct Config {
    S speed = S(0.04);       ///< speed limit [m/s]
    S gain = S(2);           ///< position gain [1/s]
    S tolerance = S(0.005);  ///< |x0 - target| counted as arrived [m]
    S settle = S(0.2);       ///< arrived and still for this long [s]
  };
  /// State.
  struct State {
    S target = S(0);  ///< target height [m]
    S time = S(0);    ///< time arrived and still [s]
  };
  State st{};  ///< the state

  /// Output speed command [m/s] for position `x0` and speed `v0`; `limited` reports the speed
  /// limit; `done` turns true once arrived and settled. @rt_safe
  S step(const Config& c, S x0, S v0, S h, bool& limited, bool& done) noexcept {
    const S e = st.target - x0;
    S v = c.gain * e;
    if (!is_finite(v)) v = S(0);
    limited = false;
    if (v > c.speed || v < -c.speed) {
      v = clamp(v, -c.speed, c.speed);
      limited = true;
    }
    const bool arrived = std::abs(e) <= c.tolerance && std::abs(v0) < S(0.01);
    st.time = arrived ? st.time + h : S(0);
    done = arrived && st.time >= c.settle;
    return v;
  }
};

/// FallRecovery (HF): EM1 lifts the patient back to the detection height (RecoveryLoop), brake
/// closed. Event kRecoveryDone once there.
template <typename S = double>
class FallRecoveryMode {
 public:
  FallRecoveryMode() noexcept = default;
  /// The block with loop parameters `cfg` for the model's kinematics and calibration `cal`.
  FallRecoveryMode(const typename RecoveryLoop<S>::Config& cfg, const LiftModel<S>& model,
                   const BrakeCalibration<S>& cal) noexcept
      : cfg_(cfg), kin_(model.kin), cal_(cal) {}
  /// Back to power-up.
  void reset() noexcept { loop_.st = typename RecoveryLoop<S>::State{}; }
  /// Entry with the target height `target` [m].
  void enter(S target) noexcept {
    loop_.st = typename RecoveryLoop<S>::State{};
    loop_.st.target = target;
  }
  /// One period. @rt_safe
  ModeOutput<S> step(const ModeInput<S>& in) noexcept {
    ModeOutput<S> o;
    o.command = safe_command(cal_);
    bool limited = false, done = false;
    const S v = loop_.step(cfg_, in.x0, in.v0, in.h, limited, done);
    if (limited) o.saturation |= kSatRecoverySpeed;
    o.command.em1_velocity = v * kin_.R1 / kin_.r;
    if (done) {
      o.has_event = true;
      o.event = Event::kRecoveryDone;
      o.command.em1_velocity = S(0);
    }
    return o;
  }
  /// The target height [m].
  S target() const noexcept { return loop_.st.target; }

 private:
  typename RecoveryLoop<S>::Config cfg_{};
  Kinematics<S> kin_{};
  BrakeCalibration<S> cal_{};
  RecoveryLoop<S> loop_{};
};

}  // namespace dualmotor
