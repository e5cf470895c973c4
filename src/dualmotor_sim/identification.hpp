// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// System identification on the simulated prototype, as the paper did it on the real one:
/// a friction measurement (speed sweep at constant strap load, with and without the EM1 speed
/// offset) fitted with the compensator's tanh model, and a brake calibration (servo-angle sweep,
/// slipping force measured by the load cell) fitted with a line. The experiments take the
/// compensator's b, c, d and the brake calibration from these fits, never from the plant's own
/// parameters. Not real-time (allocates, runs whole simulations).

#include <cstdint>
#include <vector>

#include "dualmotor/control/brake.hpp"
#include "dualmotor/core/friction.hpp"
#include "dualmotor/sim/sim_params.hpp"

namespace dualmotor::sim {

/// Settings of the friction measurement.
struct FrictionSweepOptions {
  std::vector<double> speeds{0.005, 0.01, 0.02, 0.04, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5};
  ///< output speed levels, each run up and down [m/s]
  std::vector<double> loads{100.0, 150.0, 250.0};  ///< constant strap loads [N] (150: paper)
  double em1_offset = -600.0;  ///< EM1 speed of the offset runs (controller c's) [rad/s]
  double w_s = 1.0;            ///< tanh speed scale of the fitted model [rad/s] (paper: 1)
  double settle = 0.6;         ///< time at each level before averaging [s]
  double average = 0.5;        ///< averaging window [s]
  double rate = 1000.0;        ///< rate of the test bench's EM2 speed loop [Hz]
  std::uint64_t seed = 11;     ///< sensor-noise seed

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("speeds", &FrictionSweepOptions::speeds, "m/s", "output speed levels, each run up and down");
    v("loads", &FrictionSweepOptions::loads, "N", "constant strap loads (150: paper)");
    v("em1_offset", &FrictionSweepOptions::em1_offset, "rad/s",
      "EM1 speed of the offset runs (controller c's)");
    v("w_s", &FrictionSweepOptions::w_s, "rad/s",
      "tanh speed scale of the fitted model (paper: 1)");
    v("settle", &FrictionSweepOptions::settle, "s", "time at each level before averaging");
    v("average", &FrictionSweepOptions::average, "s", "averaging window");
    v("rate", &FrictionSweepOptions::rate, "Hz", "rate of the test bench's EM2 speed loop");
    v("seed", &FrictionSweepOptions::seed, "-", "sensor-noise seed");
  }
};

/// One steady-state point of the friction measurement.
struct FrictionPoint {
  double v0 = 0;        ///< output speed (encoders) [m/s]
  double w1 = 0;        ///< EM1 speed [rad/s]
  double w2 = 0;        ///< EM2 speed [rad/s]
  double load = 0;      ///< strap force (load cell, averaged) [N]
  double tau2 = 0;      ///< EM2 torque command (what the current says) [N m]
  double friction = 0;  ///< `tau2 - r load / R2`: the line's friction seen by EM2 [N m]
  bool offset = false;  ///< EM1 ran at the offset speed

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("v0", &FrictionPoint::v0, "m/s", "output speed (encoders)");
    v("w1", &FrictionPoint::w1, "rad/s", "EM1 speed");
    v("w2", &FrictionPoint::w2, "rad/s", "EM2 speed");
    v("load", &FrictionPoint::load, "N", "strap force (load cell, averaged)");
    v("tau2", &FrictionPoint::tau2, "N m", "EM2 torque command (what the current says)");
    v("friction", &FrictionPoint::friction, "N m",
      "`tau2 - r load / R2`: the line's friction seen by EM2");
    v("offset", &FrictionPoint::offset, "-", "EM1 ran at the offset speed");
  }
};

/// Result of identify_friction().
struct FrictionIdentification {
  std::vector<FrictionPoint> points;  ///< every steady-state point
  FitResult<double> fit;              ///< least-squares fit of b, c, d (w_s given)
  FrictionSweepOptions options;       ///< the settings used

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("points", &FrictionIdentification::points, "-", "every steady-state point");
    v("fit", &FrictionIdentification::fit, "-", "least-squares fit of b, c, d (w_s given)");
    v("options", &FrictionIdentification::options, "-", "the settings used");
  }
};

/// Runs the friction measurement on the simulated prototype `cfg` and fits the tanh model.
FrictionIdentification identify_friction(const SimConfig& cfg, const FrictionSweepOptions& opt);

/// Settings of the brake calibration.
struct BrakeSweepOptions {
  double angle_min = 0.2;    ///< first servo angle [rad]
  double angle_max = 2.8;    ///< last servo angle [rad]
  double angle_step = 0.1;   ///< step [rad]
  double em1_speed = 600.0;  ///< EM1 speed pulling the anchored strap [rad/s] (0.04 m/s)
  double slip_time = 1.0;    ///< time slipping before averaging [s]
  double average = 0.5;      ///< averaging window [s]
  double max_time = 8.0;     ///< give up on an angle after this long [s]
  std::uint64_t seed = 12;   ///< sensor-noise seed

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("angle_min", &BrakeSweepOptions::angle_min, "rad", "first servo angle");
    v("angle_max", &BrakeSweepOptions::angle_max, "rad", "last servo angle");
    v("angle_step", &BrakeSweepOptions::angle_step, "rad", "step");
    v("em1_speed", &BrakeSweepOptions::em1_speed, "rad/s",
      "EM1 speed pulling the anchored strap (0.04 m/s)");
    v("slip_time", &BrakeSweepOptions::slip_time, "s", "time slipping before averaging");
    v("average", &BrakeSweepOptions::average, "s", "averaging window");
    v("max_time", &BrakeSweepOptions::max_time, "s", "give up on an angle after this long");
    v("seed", &BrakeSweepOptions::seed, "-", "sensor-noise seed");
  }
};

/// One angle of the brake calibration.
struct BrakePoint {
  double angle = 0;      ///< servo angle commanded [rad]
  double force = 0;      ///< slipping strap force (load cell, averaged) [N]
  double torque = 0;     ///< `force r / R2`: the brake torque it means [N m]
  bool slipped = false;  ///< the brake slipped (else the force is a lower bound)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("angle", &BrakePoint::angle, "rad", "servo angle commanded");
    v("force", &BrakePoint::force, "N", "slipping strap force (load cell, averaged)");
    v("torque", &BrakePoint::torque, "N m", "`force r / R2`: the brake torque it means");
    v("slipped", &BrakePoint::slipped, "-", "the brake slipped (else the force is a lower bound)");
  }
};

/// Result of identify_brake().
struct BrakeIdentification {
  std::vector<BrakePoint> points;        ///< every angle
  BrakeFit<double> fit;                  ///< least-squares line on the unsaturated points
  BrakeCalibration<double> calibration;  ///< what the controller uses (from the fit)
  std::size_t saturated_from = 0;        ///< first point index in the saturated region

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("points", &BrakeIdentification::points, "-", "every angle");
    v("fit", &BrakeIdentification::fit, "-", "least-squares line on the unsaturated points");
    v("calibration", &BrakeIdentification::calibration, "-",
      "what the controller uses (from the fit)");
    v("saturated_from", &BrakeIdentification::saturated_from, "-",
      "first point index in the saturated region");
  }
};

/// Runs the brake calibration sweep on the simulated prototype `cfg` and fits the line.
BrakeIdentification identify_brake(const SimConfig& cfg, const BrakeSweepOptions& opt);

/// Both identifications of the prototype (cached: computed once per process, thread-unsafe).
struct Identification {
  FrictionIdentification friction;  ///< friction measurement and fit
  BrakeIdentification brake;        ///< brake calibration and fit

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("friction", &Identification::friction, "-", "friction measurement and fit");
    v("brake", &Identification::brake, "-", "brake calibration and fit");
  }
};
/// The prototype's identification with default options (computed on first use).
const Identification& prototype_identification();

}  // namespace dualmotor::sim
