// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The paper's experiments on the simulated prototype (SPEC §8): a scenario run with its
/// per-phase summary, the force-fidelity table (five controllers and the combination on the
/// get-up-and-go course, split at 0.3 m/s) and the fall table (68/90/113 kg, max force, 2 and
/// 1 m/s^2). Every run uses the compensator and brake calibration identified on the simulated
/// plant (identification.hpp), never the plant's own parameters. Not real-time.

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/sim/scenario.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/robot_io.hpp"

namespace dualmotor::sim {

/// The lift controller for scenario `s`: the prototype preset of the scenario's algorithm, the
/// identified friction model (b, c, d) and brake calibration, the scenario's fall settings.
/// With `robot`: the robot's LiftConfig (its force tuning when the scenario's algorithm is the
/// robot's, else the algorithm's preset for its actuator), then the same overrides.
LiftConfig<double> lift_config_for(const Scenario& s, const Identification& id,
                                   const Robot* robot = nullptr);

/// The identification of `robot`'s simulated plant: prototype_identification() for the
/// prototype, else the same sweeps scaled to its ratios (EM1 pulling at 0.04 m/s). Not cached.
Identification robot_identification(const Robot& robot);

/// Force-tracking statistics of the assistance part of a run (load cell vs set-point).
struct AssistanceStats {
  long samples = 0;           ///< control periods counted (Assistance, set-point settled)
  double mae = 0;             ///< mean |F_meas - F_d| over them [N]
  double rms = 0;             ///< RMS of F_meas - F_d [N]
  double mae_true = 0;        ///< mean |F_true - F_d| (true strap tension) [N]
  double max_abs = 0;         ///< largest |F_meas - F_d| [N]
  long samples_fast = 0;      ///< of which |v0| >= split speed (standing up / sitting down)
  double mae_fast = 0;        ///< mean error over those [N]
  long samples_slow = 0;      ///< of which |v0| < split speed, between the first and the last
                              ///< fast sample (the walking part of the course)
  double mae_slow = 0;        ///< mean error over those [N]
  long samples_slow_all = 0;  ///< every |v0| < split sample (quiet sitting/standing included)
  double mae_slow_all = 0;    ///< mean error over those [N]
  double force_desired = 0;   ///< the settled set-point (last value) [N]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("samples", &AssistanceStats::samples, "-",
      "control periods counted (Assistance, set-point settled)");
    v("mae", &AssistanceStats::mae, "N", "mean |F_meas - F_d| over them");
    v("rms", &AssistanceStats::rms, "N", "RMS of F_meas - F_d");
    v("mae_true", &AssistanceStats::mae_true, "N", "mean |F_true - F_d| (true strap tension)");
    v("max_abs", &AssistanceStats::max_abs, "N", "largest |F_meas - F_d|");
    v("samples_fast", &AssistanceStats::samples_fast, "-",
      "of which |v0| >= split speed (standing up / sitting down)");
    v("mae_fast", &AssistanceStats::mae_fast, "N", "mean error over those");
    v("samples_slow", &AssistanceStats::samples_slow, "-",
      "of which |v0| < split speed, between the first and the last fast sample (the walking part "
      "of the course)");
    v("mae_slow", &AssistanceStats::mae_slow, "N", "mean error over those");
    v("samples_slow_all", &AssistanceStats::samples_slow_all, "-",
      "every |v0| < split sample (quiet sitting/standing included)");
    v("mae_slow_all", &AssistanceStats::mae_slow_all, "N", "mean error over those");
    v("force_desired", &AssistanceStats::force_desired, "N", "the settled set-point (last value)");
  }
};

/// Fall-arrest statistics of a run, measured as the paper did (§V.B): x from the output height
/// at detection to the lowest point (encoders), a = v_i^2 / (2 x), F = m (g + a).
struct FallStats {
  bool detected = false;      ///< the controller detected a fall
  double fall_time = 0;       ///< when the legs gave way (scenario) [s]
  double detect_time = 0;     ///< detection time [s]
  double detect_speed = 0;    ///< |v0| at detection (encoders) [m/s]
  double detect_height = 0;   ///< output position at detection (encoders) [m]
  double distance = 0;        ///< x: detection height - lowest height [m]
  double mean_decel = 0;      ///< a = v_i^2 / (2 x) [m/s^2]
  double mean_force = 0;      ///< F = m (g + a) [N]
  double peak_decel = 0;      ///< largest upward body acceleration (20 ms average) [m/s^2]
  double peak_force = 0;      ///< largest true strap tension during the arrest [N]
  double stop_time = 0;       ///< detection -> lowest point [s]
  bool contact = false;       ///< the body reached the floor/contact during the arrest
  bool recovered = false;     ///< FallRecovery ended in Transfer
  double recovery_error = 0;  ///< output height at the end of recovery - detection height [m]
  double recovery_time = 0;   ///< detection -> end of recovery [s]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("detected", &FallStats::detected, "-", "the controller detected a fall");
    v("fall_time", &FallStats::fall_time, "s", "when the legs gave way (scenario)");
    v("detect_time", &FallStats::detect_time, "s", "detection time");
    v("detect_speed", &FallStats::detect_speed, "m/s", "|v0| at detection (encoders)");
    v("detect_height", &FallStats::detect_height, "m", "output position at detection (encoders)");
    v("distance", &FallStats::distance, "m", "x: detection height - lowest height");
    v("mean_decel", &FallStats::mean_decel, "m/s^2", "a = v_i^2 / (2 x)");
    v("mean_force", &FallStats::mean_force, "N", "F = m (g + a)");
    v("peak_decel", &FallStats::peak_decel, "m/s^2",
      "largest upward body acceleration (20 ms average)");
    v("peak_force", &FallStats::peak_force, "N", "largest true strap tension during the arrest");
    v("stop_time", &FallStats::stop_time, "s", "detection -> lowest point");
    v("contact", &FallStats::contact, "-", "the body reached the floor/contact during the arrest");
    v("recovered", &FallStats::recovered, "-", "FallRecovery ended in Transfer");
    v("recovery_error", &FallStats::recovery_error, "m",
      "output height at the end of recovery - detection height");
    v("recovery_time", &FallStats::recovery_time, "s", "detection -> end of recovery");
  }
};

/// Summary of one scenario run.
struct TrialResult {
  std::string scenario;                        ///< scenario name
  double mass = 0;                             ///< patient mass [kg]
  ForceAlgorithm algorithm{};                  ///< assistance controller
  double duration = 0;                         ///< simulated time [s]
  double wall_time = 0;                        ///< computing time [s]
  std::array<double, kModeCount> mode_time{};  ///< time in each Mode [s]
  AssistanceStats assistance;                  ///< force tracking
  FallStats fall;                              ///< fall arrest (when a fall phase exists)
  int refusals = 0;                            ///< operator requests the controller refused
  std::string last_refusal;                    ///< the controller's message for the last one
  bool fault = false;                          ///< the controller ended in or passed through Fault
  std::string fault_message;                   ///< why

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("scenario", &TrialResult::scenario, "-", "scenario name");
    v("mass", &TrialResult::mass, "kg", "patient mass");
    v("algorithm", &TrialResult::algorithm, "-", "assistance controller");
    v("duration", &TrialResult::duration, "s", "simulated time");
    v("wall_time", &TrialResult::wall_time, "s", "computing time");
    v("mode_time", &TrialResult::mode_time, "s", "time in each Mode");
    v("assistance", &TrialResult::assistance, "-", "force tracking");
    v("fall", &TrialResult::fall, "-", "fall arrest (when a fall phase exists)");
    v("refusals", &TrialResult::refusals, "-", "operator requests the controller refused");
    v("last_refusal", &TrialResult::last_refusal, "-", "the controller's message for the last one");
    v("fault", &TrialResult::fault, "-", "the controller ended in or passed through Fault");
    v("fault_message", &TrialResult::fault_message, "-", "why");
  }
};

/// Options of run_trial().
struct TrialOptions {
  double split_speed = 0.3;  ///< the paper's 0.3 m/s split of the assistance error [m/s]
  std::string csv_path;      ///< write the full log here as CSV ("" = no log)
  std::function<void(double)> progress;  ///< called with the fraction done (0..1), optional
  const Robot* robot = nullptr;          ///< the robot (nullptr: the prototype)
};

/// Runs scenario `s` closed-loop on the simulated prototype with the identified controller.
/// @throws std::runtime_error when the log cannot be written.
TrialResult run_trial(const Scenario& s, const Identification& id, const TrialOptions& opt = {});

/// One simulated participant of the fidelity experiment.
struct Participant {
  double mass = 70;           ///< body mass [kg]
  std::uint64_t seed = 1;     ///< sensor-noise seed
  double sts_duration = 1.8;  ///< sit-to-stand time [s]
  double sit_duration = 2.0;  ///< stand-to-sit time [s]
  double walk_speed = 0.7;    ///< gait speed [m/s]
  double amplitude = 0.022;   ///< vertical CoM oscillation, half peak-to-peak [m]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("mass", &Participant::mass, "kg", "body mass");
    v("seed", &Participant::seed, "-", "sensor-noise seed");
    v("sts_duration", &Participant::sts_duration, "s", "sit-to-stand time");
    v("sit_duration", &Participant::sit_duration, "s", "stand-to-sit time");
    v("walk_speed", &Participant::walk_speed, "m/s", "gait speed");
    v("amplitude", &Participant::amplitude, "m", "vertical CoM oscillation, half peak-to-peak");
  }
};

/// `n` participants with masses spread over 45-100 kg (like the paper's 8 adults) and
/// movement times/speeds varied deterministically from `seed`.
std::vector<Participant> make_participants(int n, std::uint64_t seed = 2024);

/// The get-up-and-go course for participant `p` (walk of `walk_distance` metres).
Scenario participant_course(const Scenario& course, const Participant& p);

/// One controller's row of the fidelity table.
struct FidelityRow {
  ForceAlgorithm algorithm{};     ///< the controller
  double fast = 0;                ///< standing/sitting MAE, mean over participants [N]
  double slow = 0;                ///< walking MAE, mean over participants [N]
  double fast_sd = 0;             ///< standard deviation over participants [N]
  double slow_sd = 0;             ///< standard deviation over participants [N]
  double paper_fast = 0;          ///< the paper's value (NaN for the combination) [N]
  double paper_slow = 0;          ///< the paper's value [N]
  std::vector<TrialResult> runs;  ///< per participant

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("algorithm", &FidelityRow::algorithm, "-", "the controller");
    v("fast", &FidelityRow::fast, "N", "standing/sitting MAE, mean over participants");
    v("slow", &FidelityRow::slow, "N", "walking MAE, mean over participants");
    v("fast_sd", &FidelityRow::fast_sd, "N", "standard deviation over participants");
    v("slow_sd", &FidelityRow::slow_sd, "N", "standard deviation over participants");
    v("paper_fast", &FidelityRow::paper_fast, "N", "the paper's value (NaN for the combination)");
    v("paper_slow", &FidelityRow::paper_slow, "N", "the paper's value");
    v("runs", &FidelityRow::runs, "-", "per participant");
  }
};

/// Options of run_fidelity().
struct FidelityOptions {
  int participants = 8;        ///< simulated participants
  double unloading = 200.0;    ///< unloading force [N] (paper: 200 N)
  double walk_distance = 4.0;  ///< course walk [m] (tests shorten it)
  std::vector<ForceAlgorithm> algorithms{ForceAlgorithm::kOpenLoop,
                                         ForceAlgorithm::kFrictionComp,
                                         ForceAlgorithm::kFrictionCompOffset,
                                         ForceAlgorithm::kPid,
                                         ForceAlgorithm::kDob,
                                         ForceAlgorithm::kFrictionOffsetDob};  ///< rows, in order
  std::string csv_dir;                   ///< write every run's log here ("" = none)
  std::function<void(double)> progress;  ///< fraction done, optional
  const Robot* robot = nullptr;          ///< the robot (nullptr: the prototype)
};

/// The force-fidelity table (paper Table "Force_algo_results").
std::vector<FidelityRow> run_fidelity(const Identification& id, const FidelityOptions& opt = {});

/// One row of the fall table.
struct FallRow {
  double mass = 0;                               ///< [kg]
  std::string test;                              ///< "max force", "2 m/s^2", "1 m/s^2"
  double a_d = 0;                                ///< desired deceleration (0 for max force) [m/s^2]
  double theory_a = 0;                           ///< theoretical deceleration [m/s^2]
  double theory_x = 0;                           ///< `v^2 / (2 a)` with v = 0.90 m/s [m]
  double theory_F = 0;                           ///< `m (g + a)` [N]
  double a = 0;                                  ///< measured `v_i^2 / (2 x)` [m/s^2]
  double x = 0;                                  ///< measured distance [m]
  double F = 0;                                  ///< `m (g + a)` [N]
  double paper_a = 0, paper_x = 0, paper_F = 0;  ///< the paper's measured values
  FallStats stats;                               ///< everything measured

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("mass", &FallRow::mass, "kg", "mass");
    v("test", &FallRow::test, "-", "\"max force\", \"2 m/s^2\", \"1 m/s^2\"");
    v("a_d", &FallRow::a_d, "m/s^2", "desired deceleration (0 for max force)");
    v("theory_a", &FallRow::theory_a, "m/s^2", "theoretical deceleration");
    v("theory_x", &FallRow::theory_x, "m", "`v^2 / (2 a)` with v = 0.90 m/s");
    v("theory_F", &FallRow::theory_F, "N", "`m (g + a)`");
    v("a", &FallRow::a, "m/s^2", "measured `v_i^2 / (2 x)`");
    v("x", &FallRow::x, "m", "measured distance");
    v("F", &FallRow::F, "N", "`m (g + a)`");
    v("paper_a", &FallRow::paper_a, "m/s^2", "the paper's measured deceleration");
    v("paper_x", &FallRow::paper_x, "m", "the paper's measured distance");
    v("paper_F", &FallRow::paper_F, "N", "the paper's measured force");
    v("stats", &FallRow::stats, "-", "everything measured");
  }
};

/// Options of run_fall_table().
struct FallOptions {
  std::vector<double> masses{68.0, 90.0, 113.0};  ///< weights [kg]
  std::string csv_dir;                            ///< write every run's log here ("" = none)
  std::function<void(double)> progress;           ///< fraction done, optional
  const Robot* robot = nullptr;                   ///< the robot (nullptr: the prototype)
};

/// The fall table (paper Table "fall").
std::vector<FallRow> run_fall_table(const Identification& id, const FallOptions& opt = {});

}  // namespace dualmotor::sim
