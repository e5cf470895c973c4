// SPDX-License-Identifier: MIT
// Bindings of include/dualmotor/actuator.hpp and include/dualmotor/control/: PID, force control,
// brake calibration, fall detection/arrest, weighing, the mode FSM, safety, the lift controller.
#include <dualmotor/actuator.hpp>
#include <dualmotor/control/brake.hpp>
#include <dualmotor/control/fall.hpp>
#include <dualmotor/control/force_control.hpp>
#include <dualmotor/control/fsm.hpp>
#include <dualmotor/control/lift_controller.hpp>
#include <dualmotor/control/pid.hpp>
#include <dualmotor/control/safety.hpp>
#include <dualmotor/control/weighing.hpp>

#include "common.hpp"

namespace dualmotor::py_bindings {

namespace {

using S = double;

/// Text of a `format(char*, size_t)` message (Refusal, SafetyFault).
template <typename T>
std::string format_text(const T& x) {
  char buf[512];
  x.format(buf, sizeof buf);
  return buf;
}

/// Validation of a struct that only has `validate(Validation&, section)`.
template <typename T>
Validation validate_in(const T& x, const char* section) {
  Validation v;
  x.validate(v, section);
  return v;
}

void bind_actuator(py::module_& m) {
  py::enum_<FaultFlag>(m, "FaultFlag", py::arithmetic(),
                       "Fault bits reported in Measurements.faults (combine with |).")
      .value("NONE", kFaultNone, "No fault")
      .value("EM1_DRIVER", kFaultEm1Driver, "EM1's driver reports an error")
      .value("EM2_DRIVER", kFaultEm2Driver, "EM2's driver reports an error")
      .value("COMM_LOST", kFaultCommLost, "A transport timed out")
      .value("BRAKE", kFaultBrake, "The brake servo reports a problem")
      .value("POWER_LOSS", kFaultPowerLoss, "Supply lost or below its minimum")
      .value("LOAD_CELL", kFaultLoadCell, "The load cell's amplifier reports an error")
      .value("ENCODER", kFaultEncoder, "An encoder reports an error");

  StructBinder<Measurements<S>>(m, "Measurements",
                                "What the controller reads each period (SI units, stamped).")
      .fields()
      .finish();

  py::enum_<Em1Mode>(m, "Em1Mode", "Which EM1 set-point is active.")
      .value("VELOCITY", Em1Mode::kVelocity, "Driver velocity loop tracks em1_velocity")
      .value("TORQUE", Em1Mode::kTorque, "Driver current loop applies em1_torque");

  StructBinder<Command<S>>(m, "Command", "What the controller writes each period.")
      .fields()
      .finish();

  py::enum_<IoStatus>(m, "IoStatus", "Result of an actuator read/write.")
      .value("OK", IoStatus::kOk)
      .value("TIMEOUT", IoStatus::kTimeout)
      .value("ERROR", IoStatus::kError)
      .value("NOT_OPEN", IoStatus::kNotOpen);
}

void bind_pid(py::module_& m) {
  py::enum_<AntiWindup>(m, "AntiWindup", "PID anti-windup scheme.")
      .value("NONE", AntiWindup::kNone, "Integrate always (comparison only)")
      .value("CLAMPING", AntiWindup::kClamping, "Conditional integration")
      .value("BACK_CALCULATION", AntiWindup::kBackCalculation, "kb (u_limited - u) feedback");

  {
    StructBinder<PidConfig<S>> b(m, "PidConfig",
                                 "PID parameters ([u] = output unit, [e] = error).");
    b.fields();
    def_validation(b.finish(), [](const PidConfig<S>& c) { return c.validate(); });
  }
  StructBinder<PidOutput<S>>(m, "PidOutput", "Result of Pid.step.").fields().finish();

  py::class_<Pid<S>>(m, "Pid",
                     "PID with feedforward, filtered derivative on the measurement, output limits, "
                     "anti-windup and bumpless transfer.")
      .def(py::init([](const PidConfig<S>& c) {
             throw_if_invalid(c.validate());
             return Pid<S>(c);
           }),
           py::arg("config") = PidConfig<S>{}, "ValueError when config is invalid.")
      .def("reset", &Pid<S>::reset, "Integrator 0, derivative unprimed.")
      .def("enable", &Pid<S>::enable, py::arg("current_output"),
           "Bumpless enable: the next output equals current_output [u].")
      .def("reset_to", &Pid<S>::reset_to, py::arg("output"), py::arg("measurement"),
           "Bumpless transfer to `output` with the derivative primed at `measurement`.")
      .def("step", &Pid<S>::step, py::arg("setpoint"), py::arg("measurement"),
           py::arg("feedforward"), py::arg("dt"),
           "One control period.\n\nParameters\n----------\nsetpoint : float\n    Reference [e].\n"
           "measurement : float\n    Measured value [e].\nfeedforward : float\n    Added to the "
           "output before limiting [u].\ndt : float\n    Period [s].\n\nReturns\n-------\n"
           "PidOutput")
      .def_property_readonly("integral", &Pid<S>::integral, "Integrator state [u]")
      .def_property_readonly(
          "last", [](const Pid<S>& p) { return p.last(); }, "Last output (PidOutput)")
      .def_property_readonly(
          "config", [](const Pid<S>& p) { return p.config(); }, "Parameters (a copy)")
      .def("__repr__", [](const Pid<S>& p) {
        return "Pid(integral=" + repr_of(p.integral()) + ", config=" + repr_of(p.config()) + ")";
      });
}

void bind_force_control(py::module_& m) {
  py::enum_<ForceAlgorithm>(m, "ForceAlgorithm", "Assistance force controllers (paper Fig. a-e).")
      .value("OPEN_LOOP", ForceAlgorithm::kOpenLoop, "a) tau2 = F_d r / R2")
      .value("FRICTION_COMP", ForceAlgorithm::kFrictionComp, "b) a + friction compensation")
      .value("FRICTION_COMP_OFFSET", ForceAlgorithm::kFrictionCompOffset,
             "c) b + EM1 nullspace speed offset")
      .value("PID", ForceAlgorithm::kPid, "d) feedforward + PID on the load-cell force")
      .value("DOB", ForceAlgorithm::kDob, "e) disturbance observer with a Q-filter")
      .value("FRICTION_OFFSET_DOB", ForceAlgorithm::kFrictionOffsetDob, "b + c + e combined");
  py::enum_<ForceFeedback>(m, "ForceFeedback", "Load-cell feedback of the force controller.")
      .value("NONE", ForceFeedback::kNone, "Open loop (a, b, c)")
      .value("PID", ForceFeedback::kPid, "d) PID on F_d - F_meas")
      .value("DOB", ForceFeedback::kDob, "e) disturbance observer");

  StructBinder<ForceControlInput<S>>(m, "ForceControlInput", "Inputs of ForceController.step.")
      .fields()
      .finish();
  StructBinder<ForceControlOutput<S>>(m, "ForceControlOutput", "Result of ForceController.step.")
      .fields()
      .finish();
  {
    StructBinder<ForceControlConfig<S>> b(
        m, "ForceControlConfig",
        "Assistance force controller: any combination of friction compensation (b), EM1 "
        "nullspace offset (c) and load-cell feedback (d PID / e DOB). Use preset().");
    b.fields();
    auto& cls = b.finish();
    cls.def_static("preset", &ForceControlConfig<S>::preset, py::arg("algorithm"),
                   py::arg("params"), "The configuration of a paper controller for `params`.");
    def_validation(cls, [](const ForceControlConfig<S>& c) { return c.validate(); });
  }
  py::class_<ForceController<S>>(
      m, "ForceController",
      "Assistance force control of EM2 (and EM1's nullspace offset); see docs/force_control.md.")
      .def(py::init([](const ForceControlConfig<S>& c, const ActuatorParams<S>& p) {
             throw_if_invalid(c.validate());
             throw_if_invalid(p.validate());
             return ForceController<S>(c, Kinematics<S>(p));
           }),
           py::arg("config"), py::arg("params"), "ValueError when config or params are invalid.")
      .def("reset", &ForceController<S>::reset, "Clears filters, integrators and ramps.")
      .def("set_offset_active", &ForceController<S>::set_offset_active, py::arg("active"),
           "Turns the EM1 nullspace offset on or off (ramped).")
      .def_property_readonly("offset_active", &ForceController<S>::offset_active,
                             "EM1 offset requested")
      .def("step", &ForceController<S>::step, py::arg("inputs"), py::arg("dt"),
           "One control period.\n\nParameters\n----------\ninputs : ForceControlInput\n"
           "    Desired/measured force [N], speeds [m/s, rad/s].\ndt : float\n    Period [s].\n\n"
           "Returns\n-------\nForceControlOutput\n    EM2 torque [N m], EM1 speed [rad/s], parts.")
      .def_property_readonly("valid", &ForceController<S>::valid, "Configuration was valid")
      .def_property_readonly("correction", &ForceController<S>::correction,
                             "PID correction / DOB estimate at the strap [N]")
      .def_property_readonly(
          "config", [](const ForceController<S>& f) { return f.config(); }, "Parameters (a copy)")
      .def("__repr__", [](const ForceController<S>& f) {
        return "ForceController(correction=" + repr_of(f.correction()) +
               ", config=" + repr_of(f.config()) + ")";
      });
}

void bind_brake(py::module_& m) {
  {
    StructBinder<ServoParams<S>> b(m, "ServoParams", "Hobby servo (DS3235SG class) mapping.");
    b.fields();
    def_validation(b.finish(), [](const ServoParams<S>& c) { return validate_in(c, "servo"); });
  }
  StructBinder<ServoPulse<S>>(m, "ServoPulse", "Result of BrakeCalibration.pulse_for.")
      .fields()
      .finish();
  StructBinder<BrakeAngle<S>>(m, "BrakeAngle", "Result of BrakeCalibration.angle_for.")
      .fields()
      .finish();
  {
    StructBinder<BrakeCalibration<S>> b(
        m, "BrakeCalibration",
        "Linear servo-angle <-> brake-torque calibration tau_B = k (angle - angle_contact).");
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const BrakeCalibration<S>& c) { return c.validate(); });
    cls.def_static("for_brake", &BrakeCalibration<S>::for_brake, py::arg("brake"),
                   "Default angles with k from brake.max_torque.")
        .def("max_torque", &BrakeCalibration<S>::max_torque, "k (angle_max - angle_contact) [N m]")
        .def(
            "torque_at",
            [](const BrakeCalibration<S>& c, py::array_t<S> a) {
              return py::vectorize([&c](S x) { return c.torque_at(x); })(a);
            },
            py::arg("angle"), "Brake torque [N m] at servo angle(s) [rad] (vectorised).")
        .def("angle_for", &BrakeCalibration<S>::angle_for, py::arg("tau_B"),
             "Servo angle for brake torque tau_B [N m] (BrakeAngle).")
        .def("pulse_for", &BrakeCalibration<S>::pulse_for, py::arg("angle"),
             "Servo pulse for an angle [rad] (ServoPulse).")
        .def("angle_for_pulse", &BrakeCalibration<S>::angle_for_pulse, py::arg("pulse_us"),
             "Angle [rad] of a pulse width [us].");
  }
  StructBinder<BrakeFit<S>>(m, "BrakeFit", "Result of fit_brake_calibration.").fields().finish();
  m.def(
      "fit_brake_calibration",
      [](const py::handle& angles, const py::handle& torques, S min_torque) {
        auto a = as_vector(angles, "angles");
        auto t = as_vector(torques, "torques");
        if (a.shape(0) != t.shape(0)) {
          throw py::value_error("angles and torques must have the same length, got " +
                                std::to_string(a.shape(0)) + " and " + std::to_string(t.shape(0)));
        }
        // Copies: another thread may write the caller's arrays once the GIL is released.
        const std::vector<S> av(a.data(), a.data() + a.shape(0));
        const std::vector<S> tv(t.data(), t.data() + t.shape(0));
        py::gil_scoped_release release;
        return fit_brake_calibration<S>(av.data(), tv.data(), av.size(), min_torque);
      },
      py::arg("angles"), py::arg("torques"), py::arg("min_torque") = 1e-3,
      "Least-squares line torque = k (angle - angle_contact) through the samples with torque > "
      "min_torque.\n\nParameters\n----------\nangles : array_like, shape (n,)\n    Servo angles "
      "[rad].\ntorques : array_like, shape (n,)\n    Brake torques [N m].\nmin_torque : float\n"
      "    Samples at or below it are ignored [N m].\n\nReturns\n-------\nBrakeFit");
  py::class_<ServoTracker<S>>(m, "ServoTracker", "Rate-limited estimate of the servo angle.")
      .def(py::init<S, S>(), py::arg("angle") = 0.0, py::arg("max_speed") = 8.055,
           "Start angle [rad], slew rate [rad/s].")
      .def("reset", &ServoTracker<S>::reset, py::arg("angle"), "Sets the angle [rad].")
      .def("set_speed", &ServoTracker<S>::set_speed, py::arg("max_speed"), "Slew rate [rad/s].")
      .def("step", &ServoTracker<S>::step, py::arg("command"), py::arg("dt"),
           "Moves towards `command` [rad] by at most max_speed dt; returns the angle [rad].")
      .def_property_readonly("angle", &ServoTracker<S>::angle, "Estimated angle [rad]")
      .def("__repr__", [](const ServoTracker<S>& t) {
        return "ServoTracker(angle=" + repr_of(t.angle()) + ")";
      });
}

void bind_fall(py::module_& m) {
  {
    StructBinder<FallDetectorConfig<S>> b(m, "FallDetectorConfig", "Fall detection thresholds.");
    b.fields();
    def_validation(b.finish(), [](const FallDetectorConfig<S>& c) { return c.validate(); });
  }
  StructBinder<FallDetection<S>>(m, "FallDetection", "A detected fall.").fields().finish();
  py::class_<FallDetector<S>>(m, "FallDetector", "Debounced downward-speed fall detector.")
      .def(py::init([](const FallDetectorConfig<S>& c) {
             throw_if_invalid(c.validate());
             return FallDetector<S>(c);
           }),
           py::arg("config") = FallDetectorConfig<S>{})
      .def("reset", &FallDetector<S>::reset, "Clears the detection.")
      .def("step", &FallDetector<S>::step, py::arg("v0"), py::arg("x0"), py::arg("time"),
           py::arg("dt"),
           "One period: output speed v0 [m/s], position x0 [m], time [s], dt [s]; returns True "
           "once a fall is detected (latched).")
      .def_property_readonly("detected", &FallDetector<S>::detected, "A fall was detected")
      .def_property_readonly(
          "detection", [](const FallDetector<S>& d) { return d.detection(); }, "FallDetection")
      .def_property_readonly("count", &FallDetector<S>::count, "Consecutive counting periods")
      .def_property_readonly(
          "config", [](const FallDetector<S>& d) { return d.config(); }, "Parameters (a copy)")
      .def("__repr__", [](const FallDetector<S>& d) {
        return "FallDetector(detected=" + repr_of(d.detected()) + ", count=" + repr_of(d.count()) +
               ")";
      });

  {
    StructBinder<BrakeLawConfig<S>> b(m, "BrakeLawConfig", "Brake-force law settings.");
    b.fields();
    def_validation(b.finish(), [](const BrakeLawConfig<S>& c) { return validate_in(c, "law"); });
  }
  StructBinder<BrakeLawOutput<S>>(m, "BrakeLawOutput", "Result of BrakeLaw.torque.")
      .fields()
      .finish();
  py::class_<BrakeLaw<S>>(m, "BrakeLaw",
                          "tau_B = (r/R2) m (g + a_d), limited to brake.max_torque (paper eq. "
                          "brake).")
      .def(py::init([](const BrakeLawConfig<S>& c, const ActuatorParams<S>& p) {
             throw_if_invalid(validate_in(c, "law"));
             throw_if_invalid(p.validate());
             return BrakeLaw<S>(c, p);
           }),
           py::arg("config"), py::arg("params"))
      .def("torque", &BrakeLaw<S>::torque, py::arg("mass"),
           "Brake torque for patient mass [kg] (BrakeLawOutput).")
      .def_property_readonly(
          "config", [](const BrakeLaw<S>& l) { return l.config(); }, "Parameters (a copy)")
      .def("__repr__",
           [](const BrakeLaw<S>& l) { return "BrakeLaw(config=" + repr_of(l.config()) + ")"; });
  m.def("fall_arrest_force", &fall_arrest_force<S>, py::arg("mass"), py::arg("g"), py::arg("a"),
        "m (g + a): strap force that decelerates mass [kg] at a [m/s^2] [N].");
  m.def("fall_stopping_distance", &fall_stopping_distance<S>, py::arg("v"), py::arg("a"),
        "v^2 / (2 a): distance to stop from v [m/s] at a [m/s^2] [m].");

  py::enum_<ArrestLaw>(m, "ArrestLaw", "Which law decides the brake torque in an arrest.")
      .value("PAPER", ArrestLaw::kPaper, "The paper's law with a fixed a_d")
      .value("PLANNER", ArrestLaw::kPlanner, "ArrestPlanner: keeps the height budget");
  py::enum_<ArrestStatus>(m, "ArrestStatus", "What the arrest planner could plan.")
      .value("WITHIN_BUDGET", ArrestStatus::kWithinBudget)
      .value("NEEDS_TOLERABLE", ArrestStatus::kNeedsTolerable)
      .value("NEEDS_ABOVE_TOLERABLE", ArrestStatus::kNeedsAboveTolerable)
      .value("CANNOT_KEEP_BUDGET", ArrestStatus::kCannotKeepBudget)
      .value("INVALID_INPUT", ArrestStatus::kInvalidInput);
  StructBinder<ArrestPlan<S>>(m, "ArrestPlan", "One period's plan of the arrest planner.")
      .fields()
      .finish();
  py::enum_<FallRule>(m, "FallRule", "Which detection rule fired.")
      .value("NONE", FallRule::kNone)
      .value("SPEED", FallRule::kSpeed)
      .value("PREDICTIVE", FallRule::kPredictive)
      .value("STRAP_FORCE", FallRule::kStrapForce);
  py::enum_<FallDetectorKind>(m, "FallDetectorKind", "Which fall detector the lift uses.")
      .value("PAPER_SPEED", FallDetectorKind::kPaperSpeed, "Speed beyond v_detect (paper)")
      .value("PREDICTIVE", FallDetectorKind::kPredictive, "Speed, predicted speed, strap force");
  {
    StructBinder<PredictiveFallDetectorConfig<S>> b(m, "PredictiveFallDetectorConfig",
                                                    "The predictive fall detector's rules.");
    using C = PredictiveFallDetectorConfig<S>;
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const C& c) { return c.validate(); });
  }
  {
    StructBinder<ArrestPlannerTuning<S>> b(m, "ArrestPlannerTuning",
                                           "What a person tunes in the arrest planner.");
    b.fields();
    b.finish();
  }
  py::enum_<FallPhase>(m, "FallPhase", "Phase of the fall arrest.")
      .value("IDLE", FallPhase::kIdle, "Not arresting")
      .value("BRAKING", FallPhase::kBraking, "Brake slipping, EM2 speed loop, EM1 downward")
      .value("HAND_OVER", FallPhase::kHandOver, "EM2 stopped: brake closed, EM1 decelerates")
      .value("STOPPED", FallPhase::kStopped, "At rest, held by EM1 and the brake");
  {
    StructBinder<FallArrestConfig<S>> b(m, "FallArrestConfig", "Fall arrest sequence settings.");
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const FallArrestConfig<S>& c) { return c.validate(); });
  }
  StructBinder<FallArrestInput<S>>(m, "FallArrestInput", "Inputs of FallArrest.step.")
      .fields()
      .finish();
  StructBinder<FallArrestOutput<S>>(m, "FallArrestOutput", "Result of FallArrest.step.")
      .fields()
      .finish();
  py::class_<FallArrest<S>>(m, "FallArrest",
                            "Fall arrest: brake law + EM2 speed loop + EM1 downward, then hand "
                            "over to EM1 (HF) and stop (paper eqs. brake, fallEM2).")
      .def(py::init([](const FallArrestConfig<S>& c, const ActuatorParams<S>& p,
                       const BrakeCalibration<S>& cal) {
             throw_if_invalid(c.validate());
             throw_if_invalid(p.validate());
             throw_if_invalid(cal.validate());
             return FallArrest<S>(c, p, cal);
           }),
           py::arg("config"), py::arg("params"), py::arg("calibration"))
      .def("reset", &FallArrest<S>::reset, "Back to Idle.")
      .def("start", &FallArrest<S>::start, py::arg("v_detect"), py::arg("mass"),
           py::arg("x_det") = 0.0, py::arg("lost") = 0.0,
           "Starts braking: speed at detection (< 0) [m/s], patient mass [kg], output position "
           "at detection [m], height already lost since the fall's onset [m].")
      .def("step", &FallArrest<S>::step, py::arg("inputs"), py::arg("dt"),
           "One period (FallArrestInput, dt [s]) -> FallArrestOutput.")
      .def_property_readonly("phase", &FallArrest<S>::phase, "FallPhase")
      .def_property_readonly("elapsed", &FallArrest<S>::elapsed, "Time since start [s]")
      .def_property_readonly("detected_speed", &FallArrest<S>::detected_speed, "[m/s]")
      .def_property_readonly(
          "config", [](const FallArrest<S>& a) { return a.config(); }, "Parameters (a copy)")
      .def("__repr__", [](const FallArrest<S>& a) {
        return std::string("FallArrest(phase=") + to_string(a.phase()) +
               ", elapsed=" + repr_of(a.elapsed()) + ")";
      });
}

void bind_weighing(py::module_& m) {
  {
    StructBinder<WeighingConfig<S>> b(m, "WeighingConfig", "Patient weighing in Transfer.");
    b.fields();
    def_validation(b.finish(), [](const WeighingConfig<S>& c) { return c.validate(); });
  }
  StructBinder<WeighingResult<S>>(m, "WeighingResult", "Result of Weighing.step.")
      .fields()
      .finish();
  py::class_<Weighing<S>>(m, "Weighing", "Averages still load-cell samples into a mass.")
      .def(py::init([](const WeighingConfig<S>& c) {
             throw_if_invalid(c.validate());
             return Weighing<S>(c);
           }),
           py::arg("config") = WeighingConfig<S>{})
      .def("reset", &Weighing<S>::reset, "Clears the average.")
      .def(
          "step",
          [](Weighing<S>& w, S v0, S force, bool force_new, S dt) {
            return w.step(v0, force, force_new, dt);
          },
          py::arg("v0"), py::arg("force"), py::arg("force_new"), py::arg("dt"),
          "One period: output speed [m/s], load-cell value [N], new-sample flag, dt [s] -> "
          "WeighingResult.")
      .def_property_readonly(
          "result", [](const Weighing<S>& w) { return w.result(); }, "WeighingResult")
      .def_property_readonly("rejected", &Weighing<S>::rejected, "Non-finite samples")
      .def_property_readonly("restarts", &Weighing<S>::restarts, "Inconsistent averages")
      .def_property_readonly(
          "config", [](const Weighing<S>& w) { return w.config(); }, "Parameters (a copy)")
      .def("__repr__",
           [](const Weighing<S>& w) { return "Weighing(result=" + repr_of(w.result()) + ")"; });
}

void bind_fsm(py::module_& m) {
  py::enum_<Mode>(m, "Mode", "Lift modes (paper Fig. stateMachine).")
      .value("TRANSFER", Mode::kTransfer, "HF: brake closed, EM1 moves the patient")
      .value("ASSISTANCE", Mode::kAssistance, "HS: brake open, EM2 controls the force")
      .value("FALL_ARREST", Mode::kFallArrest, "Brake + EM2 + EM1 stop the patient")
      .value("FALL_RECOVERY", Mode::kFallRecovery, "EM1 lifts back to the detection height")
      .value("FAULT", Mode::kFault, "Safe hold: brake closed, EM1 at zero speed, EM2 0");
  py::enum_<Event>(m, "Event", "FSM events (operator and measurement).")
      .value("UP", Event::kUp)
      .value("DOWN", Event::kDown)
      .value("STOP", Event::kStop)
      .value("SWITCH_TO_ASSISTANCE", Event::kSwitchToAssistance)
      .value("SWITCH_TO_TRANSFER", Event::kSwitchToTransfer)
      .value("SET_UNLOADING_FORCE", Event::kSetUnloadingForce)
      .value("SET_PATIENT_MASS", Event::kSetPatientMass)
      .value("RESET", Event::kReset)
      .value("FALL_DETECTED", Event::kFallDetected)
      .value("EM2_STOPPED", Event::kEm2Stopped)
      .value("AT_REST", Event::kAtRest)
      .value("RECOVERY_DONE", Event::kRecoveryDone)
      .value("FAULT_RAISED", Event::kFaultRaised);
  py::enum_<Guard>(m, "Guard", "Transition guards.")
      .value("NONE", Guard::kNone)
      .value("ASSISTANCE_ALLOWED", Guard::kAssistanceAllowed)
      .value("TRANSFER_ALLOWED", Guard::kTransferAllowed)
      .value("UNLOADING_IN_RANGE", Guard::kUnloadingInRange)
      .value("MASS_IN_RANGE", Guard::kMassInRange)
      .value("FAULT_CLEARED", Guard::kFaultCleared);
  py::class_<Transition> transition(m, "Transition", "One row of the FSM table.");
  readonly_fields(transition, /*repr=*/false).def("__repr__", [](const Transition& t) {
    return std::string("Transition(") + to_string(t.from) + " --" + to_string(t.event) + " [" +
           to_string(t.guard) + "]--> " + to_string(t.to) + ")";
  });
  m.def(
      "transitions",
      []() { return std::vector<Transition>(std::begin(kTransitions), std::end(kTransitions)); },
      "The FSM table (list of Transition).");
  m.def(
      "fsm_mermaid",
      []() {
        const int n = write_mermaid(nullptr, 0);
        std::string s(static_cast<std::size_t>(n) + 1, '\0');
        write_mermaid(s.data(), s.size());
        s.resize(static_cast<std::size_t>(n));
        return s;
      },
      "The FSM as a Mermaid state diagram (docs/fsm.mmd).");

  py::enum_<RefusalCode>(m, "RefusalCode", "Why a request was refused.")
      .value("NONE", RefusalCode::kNone)
      .value("NOT_ALLOWED_IN_MODE", RefusalCode::kNotAllowedInMode)
      .value("ALREADY_IN_MODE", RefusalCode::kAlreadyInMode)
      .value("STRAP_LOAD_EXCEEDS_HS", RefusalCode::kStrapLoadExceedsHs)
      .value("MASS_UNKNOWN", RefusalCode::kMassUnknown)
      .value("MASS_EXCEEDS_BRAKE", RefusalCode::kMassExceedsBrake)
      .value("OUTPUT_MOVING", RefusalCode::kOutputMoving)
      .value("LOAD_EXCEEDS_HOLD", RefusalCode::kLoadExceedsHold)
      .value("UNLOADING_OUT_OF_RANGE", RefusalCode::kUnloadingOutOfRange)
      .value("MASS_OUT_OF_RANGE", RefusalCode::kMassOutOfRange)
      .value("FAULT_PERSISTS", RefusalCode::kFaultPersists);
  StructBinder<Refusal>(m, "Refusal", "A refused request with its reason and numbers.")
      .fields()
      .finish()
      .def_property_readonly("refused", &Refusal::refused, "code != NONE")
      .def_property_readonly("message", &format_text<Refusal>, "Readable reason")
      .def("__str__", &format_text<Refusal>);
  {
    StructBinder<FsmConfig<S>> b(m, "FsmConfig", "What a person tunes in the FSM's guards.");
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const FsmConfig<S>& c) { return c.validate(); });
  }
  {
    StructBinder<FsmLimits<S>> b(m, "FsmLimits", "Guard limits derived from the actuator.");
    b.fields();
    auto& cls = b.finish();
    cls.def_static(
        "for_actuator",
        [](const ActuatorParams<S>& p, const FsmConfig<S>& c) {
          throw_if_invalid(p.validate());
          return FsmLimits<S>::for_actuator(p, c);
        },
        py::arg("params"), py::arg("config") = FsmConfig<S>{},
        "Limits computed from the actuator's capabilities.");
  }
  StructBinder<GuardInputs<S>>(m, "GuardInputs", "What the guards look at.").fields().finish();
  StructBinder<FsmOutcome>(m, "FsmOutcome", "Result of ModeFsm.handle.").fields().finish();
  py::class_<ModeFsm<S>>(m, "ModeFsm", "Table-driven mode FSM with guards that give reasons.")
      .def(py::init([](const FsmConfig<S>& c, const FsmLimits<S>& l) {
             throw_if_invalid(c.validate());
             return ModeFsm<S>(c, l);
           }),
           py::arg("config") = FsmConfig<S>{}, py::arg("limits") = FsmLimits<S>{})
      .def("reset", &ModeFsm<S>::reset, py::arg("mode") = Mode::kTransfer, "Sets the mode.")
      .def_property_readonly("mode", &ModeFsm<S>::mode, "Current Mode")
      .def("handle", &ModeFsm<S>::handle, py::arg("event"), py::arg("inputs") = GuardInputs<S>{},
           "Handles an Event with the guard inputs -> FsmOutcome.")
      .def("check", &ModeFsm<S>::check, py::arg("guard"), py::arg("event"), py::arg("inputs"),
           "Evaluates a guard without changing the mode -> Refusal.")
      .def_property_readonly(
          "config", [](const ModeFsm<S>& f) { return f.config(); }, "Parameters (a copy)")
      .def("__repr__", [](const ModeFsm<S>& f) {
        return std::string("ModeFsm(mode=") + to_string(f.mode()) + ")";
      });
}

void bind_safety(py::module_& m) {
  py::enum_<FaultCause>(m, "FaultCause", "Why the safety monitor latched a fault.")
      .value("NONE", FaultCause::kNone)
      .value("NON_FINITE", FaultCause::kNonFinite)
      .value("EM1_OVERSPEED", FaultCause::kEm1Overspeed)
      .value("EM2_OVERSPEED", FaultCause::kEm2Overspeed)
      .value("FORCE_LOW", FaultCause::kForceLow)
      .value("FORCE_HIGH", FaultCause::kForceHigh)
      .value("DT_OUT_OF_RANGE", FaultCause::kDtOutOfRange)
      .value("ENCODER_STALE", FaultCause::kEncoderStale)
      .value("LOAD_CELL_STALE", FaultCause::kLoadCellStale)
      .value("CLOCK", FaultCause::kClock)
      .value("DEVICE_FAULT", FaultCause::kDeviceFault)
      .value("INTERNAL", FaultCause::kInternal)
      .value("INVALID_CONFIG", FaultCause::kInvalidConfig)
      .value("ENCODER_MISMATCH", FaultCause::kEncoderMismatch)
      .value("EM1_TRACKING", FaultCause::kEm1Tracking)
      .value("STRAP_SLACK", FaultCause::kStrapSlack)
      .value("BRAKE_INEFFECTIVE", FaultCause::kBrakeIneffective);
  py::enum_<MeasurementField>(m, "MeasurementField", "Which measurement a fault is about.")
      .value("NONE", MeasurementField::kNone)
      .value("TIME", MeasurementField::kTime)
      .value("THETA1", MeasurementField::kTheta1)
      .value("THETA2", MeasurementField::kTheta2)
      .value("W1", MeasurementField::kW1)
      .value("W2", MeasurementField::kW2)
      .value("ENCODER_STAMP", MeasurementField::kEncoderStamp)
      .value("FORCE", MeasurementField::kForce)
      .value("FORCE_STAMP", MeasurementField::kForceStamp)
      .value("DT", MeasurementField::kDt);
  StructBinder<SafetyFault>(m, "SafetyFault", "A safety fault with its cause and numbers.")
      .fields()
      .finish()
      .def_property_readonly("active", &SafetyFault::active, "cause != NONE")
      .def_property_readonly("message", &format_text<SafetyFault>, "Readable cause")
      .def("__str__", &format_text<SafetyFault>);
  {
    StructBinder<SafetyConfig<S>> b(m, "SafetyConfig", "Measurement checks.");
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const SafetyConfig<S>& c) { return c.validate(); });
  }
  py::class_<SafetyMonitor<S>>(m, "SafetyMonitor",
                               "Checks measurements; latches the first fault until reset.")
      .def(py::init([](const SafetyConfig<S>& c, const ActuatorParams<S>& p) {
             throw_if_invalid(c.validate());
             throw_if_invalid(p.validate());
             return SafetyMonitor<S>(c, p);
           }),
           py::arg("config"), py::arg("params"))
      .def("reset", &SafetyMonitor<S>::reset, "Clears everything.")
      .def(
          "step",
          [](SafetyMonitor<S>& s, const Measurements<S>& meas, S dt) { return s.step(meas, dt); },
          py::arg("measurements"), py::arg("dt"), "Checks one period -> the latched SafetyFault.")
      .def("raise_fault", &SafetyMonitor<S>::raise, py::arg("fault"), "Latches `fault`.")
      .def("request_reset", &SafetyMonitor<S>::request_reset,
           "Clears the latch unless the cause persists; returns True when cleared.")
      .def_property_readonly(
          "fault", [](const SafetyMonitor<S>& s) { return s.fault(); }, "Latched SafetyFault")
      .def_property_readonly(
          "current", [](const SafetyMonitor<S>& s) { return s.current(); },
          "This period's SafetyFault")
      .def_property_readonly("latched", &SafetyMonitor<S>::latched, "A fault is latched")
      .def_property_readonly("w1_limit", &SafetyMonitor<S>::w1_limit, "[rad/s]")
      .def_property_readonly("w2_limit", &SafetyMonitor<S>::w2_limit, "[rad/s]")
      .def_property_readonly(
          "config", [](const SafetyMonitor<S>& s) { return s.config(); }, "Parameters (a copy)")
      .def("__repr__", [](const SafetyMonitor<S>& s) {
        return "SafetyMonitor(fault=" + repr_of(s.fault()) + ")";
      });
  m.def("safe_command", &safe_command<S>, py::arg("calibration"),
        "The safe-state Command: brake closed, EM1 velocity 0, EM2 torque 0.");
}

void bind_lift(py::module_& m) {
  py::enum_<Request>(m, "Request", "Operator requests.")
      .value("NONE", Request::kNone)
      .value("UP", Request::kUp)
      .value("DOWN", Request::kDown)
      .value("STOP", Request::kStop)
      .value("SWITCH_TO_ASSISTANCE", Request::kSwitchToAssistance)
      .value("SWITCH_TO_TRANSFER", Request::kSwitchToTransfer)
      .value("SET_UNLOADING_FORCE", Request::kSetUnloadingForce)
      .value("SET_PATIENT_MASS", Request::kSetPatientMass)
      .value("RESET", Request::kReset);
  StructBinder<OperatorInput<S>>(m, "OperatorInput", "The operator's input this period.")
      .fields()
      .finish();
  py::enum_<SaturationFlag>(m, "SaturationFlag", py::arithmetic(),
                            "Bits of LiftStatus.saturation: what was limited this period.")
      .value("NONE", kSatNone)
      .value("EM2_TORQUE", kSatEm2Torque)
      .value("EM1_VELOCITY", kSatEm1Velocity)
      .value("BRAKE_ANGLE", kSatBrakeAngle)
      .value("BRAKE_TORQUE", kSatBrakeTorque)
      .value("NON_FINITE", kSatNonFinite)
      .value("FORCE_CONTROLLER", kSatForceController)
      .value("BRAKE_LAW", kSatBrakeLaw)
      .value("ARREST_EM2", kSatArrestEm2)
      .value("JOG", kSatJog)
      .value("RECOVERY_SPEED", kSatRecoverySpeed)
      .value("EM1_TORQUE", kSatEm1Torque)
      .value("OVERLOAD", kSatOverload)
      .value("TOP_LIMIT", kSatTopLimit)
      .value("LOAD_CELL_SATURATED", kSatLoadCellSaturated)
      .value("BRAKE_INEFFECTIVE", kSatBrakeIneffective);
  py::enum_<MassSource>(m, "MassSource", "Where the patient mass comes from.")
      .value("NONE", MassSource::kNone)
      .value("WEIGHED", MassSource::kWeighed)
      .value("OPERATOR", MassSource::kOperator);
  {
    StructBinder<LiftConfig<S>> b(m, "LiftConfig",
                                  "Everything the lift controller needs; use prototype().");
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const LiftConfig<S>& c) { return c.validate(); });
    cls.def_static("prototype", &LiftConfig<S>::prototype,
                   py::arg("algorithm") = ForceAlgorithm::kDob,
                   "The prototype's configuration with the given assistance controller.");
    cls.def_static(
        "for_actuator",
        [](const ActuatorParams<S>& p, ForceAlgorithm a) {
          throw_if_invalid(p.validate());
          return LiftConfig<S>::for_actuator(p, a);
        },
        py::arg("params"), py::arg("algorithm") = ForceAlgorithm::kDob,
        "A complete configuration for any valid actuator (limits derived from it).");
  }
  StructBinder<LiftStatus<S>>(m, "LiftStatus", "What the lift controller did this period.")
      .fields()
      .finish();
  py::class_<LiftController<S>>(
      m, "LiftController",
      "The prototype's controller: FSM + per-mode controllers + weighing + safety, one step per "
      "control period (docs/lift_controller.md).")
      .def(py::init([](const LiftConfig<S>& c) {
             throw_if_invalid(c.validate());
             return LiftController<S>(c);
           }),
           py::arg("config") = LiftConfig<S>::prototype(), "ValueError when config is invalid.")
      .def(
          "configure",
          [](LiftController<S>& c, const LiftConfig<S>& cfg) {
            throw_if_invalid(c.configure(cfg));
          },
          py::arg("config"),
          "Replaces the configuration (Transfer or Fault mode only); ValueError and the old "
          "configuration kept when refused.")
      .def("reset", &LiftController<S>::reset, "Back to Transfer (x0 reference re-taken).")
      .def("step", &LiftController<S>::step, py::arg("measurements"), py::arg("operator_input"),
           py::arg("dt"),
           "One control period.\n\nParameters\n----------\nmeasurements : Measurements\n"
           "    Sensor values [rad, rad/s, N] with stamps [s].\noperator_input : OperatorInput\n"
           "    Request, value and jog.\ndt : float\n    Control period [s].\n\nReturns\n-------\n"
           "Command\n    Always finite and within limits; see `status` for what happened.")
      .def_property_readonly(
          "status", [](const LiftController<S>& c) { return c.status(); }, "LiftStatus (a copy)")
      .def_property_readonly(
          "config", [](const LiftController<S>& c) { return c.config(); }, "LiftConfig (a copy)")
      .def(
          "arrest_feasibility",
          [](const LiftController<S>& c, S mass) {
            const ArrestFeasibility<S> f = c.arrest_feasibility_for(mass);
            char buf[256];
            f.format(buf, sizeof buf);
            py::dict d;
            d["feasible"] = f.feasible;
            d["distance_tolerable"] = f.distance_tolerable;
            d["distance_preferred"] = f.distance_preferred;
            d["a_required"] = f.a_required;
            d["max_mass"] = f.max_mass;
            d["message"] = std::string(buf);
            return d;
          },
          py::arg("mass"), "The fall-arrest interlock's verdict for a patient mass [kg].")
      .def("__repr__", [](const LiftController<S>& c) {
        return std::string("LiftController(mode=") + to_string(c.status().mode) +
               ", controller=" + repr_of(c.status().controller) + ")";
      });
}

}  // namespace

void bind_control(py::module_& m) {
  bind_actuator(m);
  bind_pid(m);
  bind_force_control(m);
  bind_brake(m);
  bind_fall(m);
  bind_weighing(m);
  bind_fsm(m);
  bind_safety(m);
  bind_lift(m);
}

}  // namespace dualmotor::py_bindings
