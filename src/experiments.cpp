// SPDX-License-Identifier: MIT
// The paper's experiments on the simulated prototype: trial summary, fidelity table, fall table.
#include "dualmotor_sim/experiments.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include "dualmotor/sim/recorder_io.hpp"
#include "dualmotor/sim/runner.hpp"
#include "dualmotor_sim/scenario_io.hpp"

namespace dualmotor::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Paper Table "Force_algo_results" (standing/sitting, walking) and Table "fall" (measured).
struct PaperFidelity {
  ForceAlgorithm a;
  double fast, slow;
};
constexpr PaperFidelity kPaperFidelity[] = {
    {ForceAlgorithm::kOpenLoop, 104.5, 45.5},
    {ForceAlgorithm::kFrictionComp, 38.4, 34.8},
    {ForceAlgorithm::kFrictionCompOffset, 24.9, 15.7},
    {ForceAlgorithm::kPid, 29.7, 16.1},
    {ForceAlgorithm::kDob, 34.7, 15.3},
};
struct PaperFall {
  double mass, a_d;  // a_d = 0: max force
  double a, x, F;
};
constexpr PaperFall kPaperFall[] = {
    {68, 0, 4.3, 0.09, 961.1}, {68, 2, 2.3, 0.18, 823.0}, {68, 1, 1.5, 0.28, 767.4},
    {90, 0, 2.3, 0.18, 1090},  {90, 2, 1.6, 0.26, 1022},  {90, 1, 1.4, 0.30, 1005},
    {113, 0, 1.6, 0.25, 1290}, {113, 2, 1.2, 0.34, 1243}, {113, 1, 0.9, 0.45, 1209},
};

// Small deterministic generator for the participants (no std distribution: portable).
struct Lcg {
  std::uint64_t s;
  double uniform() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * (1.0 / 9007199254740992.0);
  }
};

std::string formatted(const Refusal& r) {
  char buf[512];
  r.format(buf, sizeof buf);
  return buf;
}
std::string formatted(const SafetyFault& f) {
  char buf[512];
  f.format(buf, sizeof buf);
  return buf;
}

double col(const Recorder<double>& rec, std::size_t row, std::size_t c) {
  return rec.value(row, c);
}
double xcol(const Recorder<double>& rec, std::size_t row, std::size_t c) {
  return rec.value(row, kColFixedCount + c);
}

AssistanceStats assistance_stats(const Recorder<double>& rec, double split) {
  AssistanceStats a;
  const std::size_t n = rec.rows();
  // Samples counted: Assistance, no brake sequence running, set-point settled on its target.
  auto counted = [&](std::size_t i) {
    return static_cast<int>(col(rec, i, kColMode)) == static_cast<int>(Mode::kAssistance) &&
           xcol(rec, i, kRunEngaging) == 0.0 && xcol(rec, i, kRunForceTarget) > 0.0 &&
           std::abs(xcol(rec, i, kRunForceDesired) - xcol(rec, i, kRunForceTarget)) < 0.5;
  };
  std::size_t first_fast = n, last_fast = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (counted(i) && std::abs(xcol(rec, i, kRunV0Measured)) >= split) {
      if (first_fast == n) first_fast = i;
      last_fast = i;
    }
  }
  double se = 0, se2 = 0, set = 0, sf = 0, ss = 0, ssa = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!counted(i)) continue;
    const double fd = xcol(rec, i, kRunForceDesired);
    const double e = col(rec, i, kColForceMeasured) - fd;
    const double ae = std::abs(e);
    ++a.samples;
    se += ae;
    se2 += e * e;
    set += std::abs(col(rec, i, kColForceTrue) - fd);
    a.max_abs = std::max(a.max_abs, ae);
    a.force_desired = fd;
    if (std::abs(xcol(rec, i, kRunV0Measured)) >= split) {
      ++a.samples_fast;
      sf += ae;
    } else {
      ++a.samples_slow_all;
      ssa += ae;
      if (first_fast < n && i > first_fast && i < last_fast) {
        ++a.samples_slow;
        ss += ae;
      }
    }
  }
  auto mean = [](double s, long k) { return k > 0 ? s / static_cast<double>(k) : kNaN; };
  a.mae = mean(se, a.samples);
  a.rms = a.samples > 0 ? std::sqrt(se2 / static_cast<double>(a.samples)) : kNaN;
  a.mae_true = mean(set, a.samples);
  a.mae_fast = mean(sf, a.samples_fast);
  a.mae_slow = mean(ss, a.samples_slow);
  a.mae_slow_all = mean(ssa, a.samples_slow_all);
  return a;
}

FallStats fall_stats(const Recorder<double>& rec, const LiftStatus<double>& st, double mass,
                     double g, double fall_time, double contact_height, bool contact_on, double dt,
                     Tick clock_offset) {
  FallStats f;
  f.fall_time = fall_time;
  const FallDetection<double>& d = st.detection;
  if (!d.detected) return f;
  f.detected = true;
  const double d_time = to_seconds<double>(d.time - clock_offset);  // simulation time [s]
  f.detect_time = d_time;
  f.detect_speed = std::abs(d.speed);
  f.detect_height = d.height;
  const std::size_t n = rec.rows();
  std::size_t i0 = 0;
  while (i0 < n && col(rec, i0, kColTime) < d_time - 1e-9) ++i0;
  double lowest = d.height, t_low = d_time;
  std::size_t end = n;  // end of recovery (first Transfer row after FallRecovery)
  bool in_recovery = false;
  const int lag = static_cast<int>(std::lround(0.02 / dt));
  for (std::size_t i = i0; i < n; ++i) {
    const int mode = static_cast<int>(col(rec, i, kColMode));
    const double x = xcol(rec, i, kRunX0Measured);
    if (mode == static_cast<int>(Mode::kFallRecovery)) in_recovery = true;
    if (in_recovery && mode == static_cast<int>(Mode::kTransfer)) {
      end = i;
      break;
    }
    if (!in_recovery) {
      if (x < lowest) {
        lowest = x;
        t_low = col(rec, i, kColTime);
      }
      f.peak_force = std::max(f.peak_force, col(rec, i, kColForceTrue));
      if (contact_on && col(rec, i, kColPatientY) < contact_height) f.contact = true;
      if (i >= i0 + static_cast<std::size_t>(lag) && lag > 0) {
        const double acc =
            (col(rec, i, kColPatientYd) - col(rec, i - lag, kColPatientYd)) / (lag * dt);
        f.peak_decel = std::max(f.peak_decel, acc);
      }
    }
  }
  f.distance = d.height - lowest;
  f.stop_time = t_low - d_time;
  f.mean_decel = f.distance > 0 ? f.detect_speed * f.detect_speed / (2.0 * f.distance) : kNaN;
  f.mean_force = mass * (g + f.mean_decel);
  if (end < n) {
    f.recovered = true;
    f.recovery_error = xcol(rec, end, kRunX0Measured) - d.height;
    f.recovery_time = col(rec, end, kColTime) - d_time;
  }
  return f;
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? kNaN : s / static_cast<double>(v.size());
}
double sd_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace

LiftConfig<double> lift_config_for(const Scenario& s, const Identification& id,
                                   const Robot* robot) {
  LiftConfig<double> c = LiftConfig<double>::prototype(s.controller.algorithm);
  if (robot != nullptr) {
    c = robot->lift;
    if (c.algorithm != s.controller.algorithm) {
      c.algorithm = s.controller.algorithm;
      c.force = ForceControlConfig<double>::preset(c.algorithm, c.actuator);
    }
  }
  c.force.friction.b = std::max(0.0, id.friction.fit.params.b);
  c.force.friction.c = std::max(0.0, id.friction.fit.params.c);
  c.force.friction.d = std::max(0.0, id.friction.fit.params.d);
  c.force.friction.w_s = id.friction.fit.params.w_s;
  c.brake = id.brake.calibration;
  c.arrest.law.a_d = s.controller.fall_deceleration;
  c.arrest.law.max_force = s.controller.fall_max_force;
  c.detector.v_detect = s.controller.fall_detect_speed;
  return c;
}

TrialResult run_trial(const Scenario& s, const Identification& id, const TrialOptions& opt) {
  // A within-range scenario may still need tens of GB of log or hours: refused before any
  // allocation, with the estimate.
  const std::string cost = scenario_cost_error(s);
  if (!cost.empty()) throw std::invalid_argument(cost);
  const auto t0 = std::chrono::steady_clock::now();
  TrialResult r;
  r.scenario = s.name.data();
  r.mass = s.patient.mass;
  r.algorithm = s.controller.algorithm;
  r.duration = s.sim.duration;
  SimConfig cfg;
  SimConfig base = prototype_sim_config(s.sim.seed);
  if (opt.robot != nullptr) {
    base = opt.robot->sim;
    base.seed = s.sim.seed;
  }
  if (!make_sim_config(s, base, cfg)) {
    throw std::runtime_error(r.scenario + ": the trajectory does not fit");
  }
  const LiftConfig<double> lift = lift_config_for(s, id, opt.robot);
  const Validation v = lift.validate();
  if (!v.ok()) {
    char buf[2048];
    v.format(buf, sizeof buf);
    throw std::runtime_error(r.scenario + ": invalid controller configuration:\n" + buf);
  }
  auto run = std::make_unique<ScenarioRunner<double>>(s, cfg, lift);
  const long total = run->total_steps();
  const long chunk = std::max(1L, total / 50);
  Refusal last_ref{};
  while (run->step()) {
    const LiftStatus<double>& st = run->controller().status();
    if (st.mode == Mode::kFault && !r.fault) {
      r.fault = true;
      r.fault_message = formatted(st.fault);
    }
    if (st.refusal.code != RefusalCode::kNone) last_ref = st.refusal;
    if (opt.progress && run->steps() % chunk == 0) {
      opt.progress(static_cast<double>(run->steps()) / static_cast<double>(total));
    }
  }
  const Recorder<double>& rec = run->recorder();
  const double dt = 1.0 / s.sim.control_rate;
  for (std::size_t i = 0; i < rec.rows(); ++i) {
    const int m = static_cast<int>(col(rec, i, kColMode));
    if (m >= 0 && m < kModeCount) r.mode_time[static_cast<std::size_t>(m)] += dt;
  }
  r.assistance = assistance_stats(rec, opt.split_speed);
  r.fall = fall_stats(rec, run->controller().status(), s.patient.mass, cfg.plant.patient.g,
                      s.fall_time(), s.patient.contact_height, s.patient.contact, dt,
                      run->actuator().config().clock_offset);
  r.refusals = run->refusals();
  if (r.refusals > 0) r.last_refusal = formatted(last_ref);
  if (!opt.csv_path.empty() && !write_csv(rec, opt.csv_path)) {
    throw std::runtime_error(opt.csv_path + ": cannot write the log");
  }
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

Identification robot_identification(const Robot& robot) {
  Robot proto = prototype_robot();
  proto.name = robot.name;  // the prototype's mechanics under any name: the cached identification
  proto.notes = robot.notes;
  if (same_robot(robot, proto)) return prototype_identification();
  Identification r;
  const ActuatorParams<double>& p = robot.lift.actuator;
  FrictionSweepOptions fo;
  fo.em1_offset =
      ForceControlConfig<double>::preset(ForceAlgorithm::kFrictionCompOffset, p).em1_offset_speed;
  // Output speeds the HS line reaches (the prototype's levels, below 90 % of its loaded speed).
  const double v_hs = 0.9 * capabilities(p).hs_nominal_speed;
  std::vector<double> speeds;
  for (double v : fo.speeds) {
    if (v <= v_hs) speeds.push_back(v);
  }
  fo.speeds = speeds;
  r.friction = identify_friction(robot.sim, fo);
  BrakeSweepOptions bo;
  bo.em1_speed = 0.04 * p.R1 / p.r;  // the prototype's 600 rad/s: 0.04 m/s at the strap
  r.brake = identify_brake(robot.sim, bo);
  return r;
}

std::vector<Participant> make_participants(int n, std::uint64_t seed) {
  std::vector<Participant> out;
  Lcg rng{seed};
  for (int i = 0; i < n; ++i) {
    Participant p;
    p.mass = n > 1 ? 45.0 + 55.0 * i / (n - 1) : 70.0;
    p.seed = seed + 100 + static_cast<std::uint64_t>(i);
    p.sts_duration = 1.8 * (0.9 + 0.2 * rng.uniform());
    p.sit_duration = 2.0 * (0.9 + 0.2 * rng.uniform());
    p.walk_speed = 0.7 * (0.85 + 0.3 * rng.uniform());
    p.amplitude = 0.022 * (0.85 + 0.3 * rng.uniform());
    out.push_back(p);
  }
  return out;
}

Scenario participant_course(const Scenario& course, const Participant& p) {
  Scenario s = course;
  s.patient.mass = p.mass;
  s.sim.seed = p.seed;
  for (std::size_t i = 0; i < s.phase_count; ++i) {
    Phase& ph = s.phases[i];
    if (ph.kind == PhaseKind::kSitToStand) ph.duration = p.sts_duration;
    if (ph.kind == PhaseKind::kStandToSit) ph.duration = p.sit_duration;
    if (ph.kind == PhaseKind::kWalk) {
      ph.speed = p.walk_speed;
      ph.amplitude = p.amplitude;
    }
  }
  for (std::size_t i = 0; i < s.event_count; ++i) {
    if (s.events[i].action == OperatorAction::kSetMass) s.events[i].value = p.mass;
  }
  s.sim.duration = s.phase_start(s.phase_count);
  return s;
}

std::vector<FidelityRow> run_fidelity(const Identification& id, const FidelityOptions& opt) {
  const ScenarioLoad base = builtin_scenario("get_up_and_go");
  if (!base.ok) throw std::runtime_error(base.error);
  Scenario course = base.scenario;
  for (std::size_t i = 0; i < course.phase_count; ++i) {
    if (course.phases[i].kind == PhaseKind::kWalk) course.phases[i].distance = opt.walk_distance;
  }
  for (std::size_t i = 0; i < course.event_count; ++i) {
    if (course.events[i].action == OperatorAction::kAssist) course.events[i].value = opt.unloading;
  }
  const std::vector<Participant> people = make_participants(opt.participants);
  std::vector<FidelityRow> rows;
  const double total = static_cast<double>(opt.algorithms.size() * people.size());
  int done = 0;
  for (ForceAlgorithm a : opt.algorithms) {
    FidelityRow row;
    row.algorithm = a;
    row.paper_fast = row.paper_slow = kNaN;
    for (const PaperFidelity& p : kPaperFidelity) {
      if (p.a == a) {
        row.paper_fast = p.fast;
        row.paper_slow = p.slow;
      }
    }
    std::vector<double> fast, slow;
    for (std::size_t k = 0; k < people.size(); ++k) {
      Scenario s = participant_course(course, people[k]);
      s.controller.algorithm = a;
      TrialOptions to;
      to.robot = opt.robot;
      if (!opt.csv_dir.empty()) {
        to.csv_path =
            opt.csv_dir + "/fidelity_" + algorithm_name(a) + "_p" + std::to_string(k) + ".csv";
      }
      TrialResult r = run_trial(s, id, to);
      fast.push_back(r.assistance.mae_fast);
      slow.push_back(r.assistance.mae_slow);
      row.runs.push_back(std::move(r));
      ++done;
      if (opt.progress) opt.progress(done / total);
    }
    row.fast = mean_of(fast);
    row.slow = mean_of(slow);
    row.fast_sd = sd_of(fast);
    row.slow_sd = sd_of(slow);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<FallRow> run_fall_table(const Identification& id, const FallOptions& opt) {
  const ScenarioLoad base = builtin_scenario("fall_weight_test");
  if (!base.ok) throw std::runtime_error(base.error);
  const ActuatorParams<double> p =
      opt.robot != nullptr ? opt.robot->lift.actuator : prototype_params<double>();
  const double g = p.g;
  // Largest decelerating force the controller can command: the calibrated brake plus EM2's
  // peak torque, at the strap.
  const double f_max =
      p.R2 * (id.brake.calibration.max_torque() + p.em2.usable_peak_torque()) / p.r;
  std::vector<FallRow> rows;
  const double tests[] = {0.0, 2.0, 1.0};
  const double total = static_cast<double>(opt.masses.size() * 3);
  int done = 0;
  for (double m : opt.masses) {
    for (double a_d : tests) {
      Scenario s = base.scenario;
      s.patient.mass = m;
      for (std::size_t i = 0; i < s.event_count; ++i) {
        if (s.events[i].action == OperatorAction::kSetMass) s.events[i].value = m;
      }
      s.controller.fall_max_force = a_d == 0.0;
      s.controller.fall_deceleration = a_d == 0.0 ? 1.0 : a_d;
      FallRow row;
      row.mass = m;
      row.a_d = a_d;
      row.test = a_d == 0.0 ? "max force" : (a_d == 2.0 ? "2 m/s^2" : "1 m/s^2");
      row.theory_a = a_d == 0.0 ? f_max / m - g : a_d;
      row.theory_x = 0.9 * 0.9 / (2.0 * row.theory_a);
      row.theory_F = m * (g + row.theory_a);
      row.paper_a = row.paper_x = row.paper_F = kNaN;
      for (const PaperFall& pf : kPaperFall) {
        if (pf.mass == m && pf.a_d == a_d) {
          row.paper_a = pf.a;
          row.paper_x = pf.x;
          row.paper_F = pf.F;
        }
      }
      TrialOptions to;
      to.robot = opt.robot;
      if (!opt.csv_dir.empty()) {
        char name[96];
        std::snprintf(name, sizeof name, "/fall_%.0fkg_%s.csv", m,
                      a_d == 0.0 ? "max" : (a_d == 2.0 ? "2ms2" : "1ms2"));
        to.csv_path = opt.csv_dir + name;
      }
      const TrialResult r = run_trial(s, id, to);
      row.stats = r.fall;
      row.x = r.fall.distance;
      row.a = r.fall.mean_decel;
      row.F = r.fall.mean_force;
      rows.push_back(row);
      ++done;
      if (opt.progress) opt.progress(done / total);
    }
  }
  return rows;
}

}  // namespace dualmotor::sim
