// SPDX-License-Identifier: MIT
// Compiled with -fno-exceptions -fno-rtti: brake, fall, weighing, FSM, safety (and the lift
// controller) for float and double.
#include <dualmotor/control/brake.hpp>
#include <dualmotor/control/fall.hpp>
#include <dualmotor/control/fsm.hpp>
#include <dualmotor/control/lift_controller.hpp>
#include <dualmotor/control/safety.hpp>
#include <dualmotor/control/weighing.hpp>

namespace {
template <typename S>
S exercise() {
  using namespace dualmotor;  // NOLINT: a .cpp, not a header
  const auto p = prototype_params<S>();
  const auto cal = BrakeCalibration<S>::for_brake(p.brake);
  S acc = cal.angle_for(S(1)).angle + cal.pulse_for(S(1)).pulse_us + cal.torque_at(S(2));
  const S angles[3] = {S(1.2), S(1.5), S(2.0)};
  const S torques[3] = {S(0.3), S(0.8), S(1.7)};
  acc += fit_brake_calibration(angles, torques, 3).k;
  ServoTracker<S> servo(cal.angle_open, cal.servo.max_speed);
  acc += servo.step(cal.angle_max, S(0.004));

  FallDetector<S> det{FallDetectorConfig<S>{}};
  acc += det.step(S(-1), S(0.2), S(1), S(0.004)) ? S(1) : S(0);
  const BrakeLaw<S> law(BrakeLawConfig<S>{}, p);
  acc += law.torque(S(80)).torque;
  FallArrest<S> arrest(FallArrestConfig<S>{}, p, cal);
  arrest.start(S(-0.9), S(80));
  FallArrestInput<S> ai;
  ai.v0 = S(-0.9);
  acc += arrest.step(ai, S(0.004)).em2_torque;

  Weighing<S> w{WeighingConfig<S>{}};
  acc += w.step(S(0), S(700), true, S(0.004)).mass;

  ModeFsm<S> fsm(FsmConfig<S>{}, FsmLimits<S>::for_actuator(p));
  GuardInputs<S> gi;
  const FsmOutcome o = fsm.handle(Event::kSwitchToAssistance, gi);
  char buf[128];
  acc += static_cast<S>(o.refusal.format(buf, sizeof buf));
  acc += static_cast<S>(write_mermaid(buf, sizeof buf));

  SafetyMonitor<S> mon(SafetyConfig<S>{}, p);
  Measurements<S> m;
  acc += mon.step(m, S(0.004)).active() ? S(1) : S(0);
  acc += safe_command(cal).brake_angle;

  LiftController<S> lc(LiftConfig<S>::prototype());
  OperatorInput<S> op;
  op.request = Request::kSwitchToAssistance;
  m.time = 4000;
  m.encoder_stamp = m.time;
  const Command<S> c = lc.step(m, op, S(0.004));
  acc += c.em1_velocity + c.em2_torque + c.brake_angle + lc.status().x0;
  acc += lc.configure(LiftConfig<S>::prototype()).ok() ? S(1) : S(0);
  return acc;
}
}  // namespace

float dualmotor_noexcept_lift_float() { return exercise<float>(); }
double dualmotor_noexcept_lift_double() { return exercise<double>(); }
