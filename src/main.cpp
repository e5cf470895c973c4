// SPDX-License-Identifier: MIT
// The `dualmotor` command-line program.
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <dualmotor/dualmotor.hpp>

#include "cli/commands.hpp"
#include "cli/strict_numbers.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/robot_io.hpp"
#include "dualmotor_sim/scenario_io.hpp"

namespace {

using nlohmann::json;
namespace dsim = dualmotor::sim;

constexpr double kKgf = 9.80665;  // N per kgf, for reports only

// The robot every subcommand works on (--robot FILE; default: the prototype).
dsim::Robot g_robot;
const dsim::Robot* robot_ptr() { return &g_robot; }

int print_capabilities(bool as_json) {
  const auto params = g_robot.lift.actuator;
  const dualmotor::Validation v = params.validate();
  if (!v.ok()) {
    char msg[2048];
    v.format(msg, sizeof msg);
    std::fprintf(stderr, "dualmotor: invalid parameters:\n%s\n", msg);
    return 2;
  }
  const auto c = dualmotor::capabilities(params);
  if (as_json) {
    std::printf(
        "{\"hf\": {\"max_force_N\": %.6g, \"continuous_force_N\": %.6g, \"loaded_speed\": %.6g, "
        "\"reflected_inertia\": %.6g}, \"hs\": {\"nominal_force_N\": %.6g, \"peak_force_N\": %.6g, "
        "\"nominal_speed\": %.6g, \"peak_speed\": %.6g, \"reflected_inertia\": %.6g}, "
        "\"brake_max_force_N\": %.6g}\n",
        c.hf_max_force, c.hf_continuous_force, c.hf_loaded_speed, c.hf_reflected_inertia,
        c.hs_nominal_force, c.hs_peak_force, c.hs_nominal_speed, c.hs_peak_speed,
        c.hs_reflected_inertia, c.brake_max_force);
    return 0;
  }
  std::printf(
      "Capabilities of \"%s\" at the output (computed from parameters; paper column: the "
      "prototype, Table specs)\n\n",
      g_robot.name.c_str());
  std::printf("%-26s %16s %16s %22s\n", "", "HF (brake closed)", "HS (brake open)",
              "paper HF / HS");
  std::printf("%-26s %16.0f %16.0f %22s\n", "ratio R [-]", params.R1, params.R2, "600 / 18");
  std::printf("%-26s %16.1f %9.1f (%3.0f pk) %22s\n", "max force [kgf]", c.hf_max_force / kKgf,
              c.hs_nominal_force / kKgf, c.hs_peak_force / kKgf, "318 / 59 (100 peak)");
  std::printf("%-26s %16.3f %9.3f (%.2f pk) %21s\n", "loaded speed [m/s]", c.hf_loaded_speed,
              c.hs_nominal_speed, c.hs_peak_speed, "0.05 / 0.55 (0.34 pk)");
  std::printf("%-26s %16.0f %16.2f %22s\n", "reflected inertia [kg]", c.hf_reflected_inertia,
              c.hs_reflected_inertia, "3427 / 5.1");
  std::printf("\nHF continuous force (EM1 driver 5 A): %.1f kgf; brake holds %.0f N at the strap\n",
              c.hf_continuous_force / kKgf, c.brake_max_force);
  return 0;
}

// A bad-input error: printed as "dualmotor: <message>", exit code 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Progress on stderr (only when stderr is a terminal or DUALMOTOR_PROGRESS=1; runs > 1 s).
struct Progress {
  std::string label;
  bool on = false;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  int last = -1;
  explicit Progress(std::string l) : label(std::move(l)) {
    const char* env = std::getenv("DUALMOTOR_PROGRESS");
    on = env != nullptr ? std::string(env) == "1" : isatty(2) != 0;
  }
  void operator()(double f) {
    if (!on) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const int pct = static_cast<int>(100 * f);
    if (el < 1.0 || pct == last) return;
    last = pct;
    std::fprintf(stderr, "\r%s: %3d %% (%.1f s)", label.c_str(), pct, el);
    if (pct >= 100) std::fprintf(stderr, "\n");
  }
  ~Progress() {
    if (on && last >= 0 && last < 100) std::fprintf(stderr, "\n");
  }
};

double num(double x) { return std::isfinite(x) ? x : 0.0; }
json jnum(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

void make_dir(const std::string& d) {
  if (d.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(d, ec);
  if (ec) throw InputError("--out " + d + ": cannot create the directory (" + ec.message() + ")");
  // Unwritable outputs are found before a long run starts, not after it: write, flush and
  // remove a probe file (a full disk fails the flush).
  const std::string probe = d + "/.dualmotor-write-probe";
  std::FILE* f = std::fopen(probe.c_str(), "w");
  const bool wrote = f != nullptr && std::fputc('x', f) != EOF && std::fflush(f) == 0;
  const int err = errno;
  const bool closed = f != nullptr && std::fclose(f) == 0;
  std::remove(probe.c_str());
  if (!wrote || !closed) {
    throw InputError("--out " + d + ": cannot write into the directory (" + std::strerror(err) +
                     ")");
  }
}

dsim::Scenario load_scenario(const std::string& spec) {
  const bool is_file =
      spec.find('/') != std::string::npos || spec.find(".json") != std::string::npos;
  const dsim::ScenarioLoad l =
      is_file ? dsim::load_scenario_file(spec) : dsim::builtin_scenario(spec);
  if (!l.ok) throw InputError(l.error);
  return l.scenario;
}

const dsim::Identification& identification(bool quiet_json) {
  Progress p("identification");
  (void)quiet_json;
  p(0.0);
  static const dsim::Identification id = dsim::robot_identification(g_robot);
  p(1.0);
  return id;
}

// ---- identify ----
int cmd_identify(bool as_json) {
  const dsim::Identification& id = identification(as_json);
  const auto& f = id.friction;
  const auto& b = id.brake;
  if (as_json) {
    json j;
    j["friction"] = {{"model", "tau_f = (b|w2| + c + d|F|) tanh(w2/w_s)"},
                     {"b", f.fit.params.b},
                     {"c", f.fit.params.c},
                     {"d", f.fit.params.d},
                     {"w_s", f.fit.params.w_s},
                     {"std_error", {f.fit.std_error_b, f.fit.std_error_c, f.fit.std_error_d}},
                     {"rms_residual", f.fit.rms_residual},
                     {"ok", f.fit.ok},
                     {"em1_offset", f.options.em1_offset}};
    json pts = json::array();
    for (const auto& p : f.points) {
      pts.push_back({{"v0", p.v0},
                     {"w1", p.w1},
                     {"w2", p.w2},
                     {"load", p.load},
                     {"tau2", p.tau2},
                     {"friction", p.friction},
                     {"offset", p.offset}});
    }
    j["friction"]["points"] = pts;
    j["brake"] = {{"model", "tau_B = k (angle - angle_contact)"},
                  {"k", b.fit.k},
                  {"angle_contact", b.fit.angle_contact},
                  {"rms_residual", b.fit.rms_residual},
                  {"used", b.fit.used},
                  {"ok", b.fit.ok},
                  {"calibration",
                   {{"k", b.calibration.k},
                    {"angle_open", b.calibration.angle_open},
                    {"angle_contact", b.calibration.angle_contact},
                    {"angle_max", b.calibration.angle_max},
                    {"max_torque", b.calibration.max_torque()}}}};
    json bp = json::array();
    for (const auto& p : b.points) {
      bp.push_back(
          {{"angle", p.angle}, {"force", p.force}, {"torque", p.torque}, {"slipped", p.slipped}});
    }
    j["brake"]["points"] = bp;
    std::printf("%s\n", j.dump(2).c_str());
    return f.fit.ok && b.fit.ok ? 0 : 1;
  }
  std::printf("Friction identification (simulated %s; paper Fig. friction)\n",
              g_robot.name.c_str());
  std::printf("  speed sweep at constant strap loads");
  for (double l : f.options.loads) std::printf(" %.0f N", l);
  std::printf(", EM1 at 0 and at %.0f rad/s (offset)\n", f.options.em1_offset);
  std::printf("  model tau_f = (b|w2| + c + d|F|) tanh(w2/w_s), w_s = %.3g rad/s\n",
              f.fit.params.w_s);
  std::printf("  b = %.4g +- %.2g N m s/rad, c = %.4g +- %.2g N m, d = %.4g +- %.2g N m/N\n",
              f.fit.params.b, f.fit.std_error_b, f.fit.params.c, f.fit.std_error_c, f.fit.params.d,
              f.fit.std_error_d);
  std::printf("  RMS residual %.3g N m over %zu points (%s)\n\n", f.fit.rms_residual,
              f.points.size(), f.fit.ok ? "ok" : "FIT FAILED");
  std::printf("  %-8s %10s %10s   %10s %10s\n", "load [N]", "v0 [m/s]", "friction", "v0 offset",
              "friction");
  const std::size_t per = f.options.speeds.size() * 2;
  for (std::size_t li = 0; li < f.options.loads.size(); ++li) {
    if (std::abs(f.options.loads[li] - 150.0) > 1e-9) continue;  // the paper's 150 N figure
    for (std::size_t k = 0; k < per; ++k) {
      const auto& a = f.points[li * 2 * per + k];
      const auto& o = f.points[li * 2 * per + per + k];
      std::printf("  %-8.0f %+10.3f %+10.4f   %+10.3f %+10.4f\n", a.load, a.v0, a.friction, o.v0,
                  o.friction);
    }
  }
  std::printf("\nBrake calibration (servo-angle sweep, slipping force from the load cell)\n");
  std::printf("  %10s %10s %10s %8s\n", "angle [rad]", "force [N]", "tau_B [N m]", "slipped");
  for (const auto& p : b.points) {
    std::printf("  %10.2f %10.1f %10.3f %8s\n", p.angle, p.force, p.torque,
                p.slipped ? "yes" : "no");
  }
  std::printf("  fit tau_B = %.4g (angle - %.4g) N m, RMS %.3g N m over %zu points (%s)\n", b.fit.k,
              b.fit.angle_contact, b.fit.rms_residual, b.fit.used, b.fit.ok ? "ok" : "FIT FAILED");
  std::printf(
      "  calibration: open %.3f, contact %.3f, fully closed %.3f rad -> %.2f N m (%.0f N)\n",
      b.calibration.angle_open, b.calibration.angle_contact, b.calibration.angle_max,
      b.calibration.max_torque(), b.calibration.max_torque() * 18.0 / 0.04);
  return f.fit.ok && b.fit.ok ? 0 : 1;
}

// ---- scenarios ----
int cmd_scenarios(bool as_json) {
  json arr = json::array();
  if (!as_json) std::printf("Built-in scenarios (examples/scenarios/*.json, embedded):\n\n");
  for (const std::string& n : dsim::builtin_scenario_names()) {
    const dsim::ScenarioLoad l = dsim::builtin_scenario(n);
    if (!l.ok) throw std::runtime_error(l.error);
    if (as_json) {
      arr.push_back({{"name", n},
                     {"description", std::string(l.scenario.description.data())},
                     {"duration", l.scenario.sim.duration},
                     {"mass", l.scenario.patient.mass}});
    } else {
      std::printf("  %-18s %5.1f s  %5.0f kg  %s\n", n.c_str(), l.scenario.sim.duration,
                  l.scenario.patient.mass, l.scenario.description.data());
    }
  }
  if (as_json) std::printf("%s\n", arr.dump(2).c_str());
  return 0;
}

json trial_json(const dsim::TrialResult& r) {
  json modes = json::object();
  for (int m = 0; m < dualmotor::kModeCount; ++m) {
    modes[dualmotor::to_string(static_cast<dualmotor::Mode>(m))] =
        r.mode_time[static_cast<std::size_t>(m)];
  }
  const auto& a = r.assistance;
  const auto& f = r.fall;
  return {{"scenario", r.scenario},
          {"mass", r.mass},
          {"algorithm", dsim::algorithm_name(r.algorithm)},
          {"duration", r.duration},
          {"wall_time", r.wall_time},
          {"mode_time", modes},
          {"assistance",
           {{"samples", a.samples},
            {"force_desired", a.force_desired},
            {"mae", jnum(a.mae)},
            {"rms", jnum(a.rms)},
            {"mae_true", jnum(a.mae_true)},
            {"max_abs", a.max_abs},
            {"mae_fast", jnum(a.mae_fast)},
            {"mae_slow", jnum(a.mae_slow)},
            {"mae_slow_all", jnum(a.mae_slow_all)}}},
          {"fall",
           {{"detected", f.detected},
            {"fall_time", jnum(f.fall_time)},
            {"detect_time", f.detect_time},
            {"detect_speed", f.detect_speed},
            {"detect_height", f.detect_height},
            {"distance", f.distance},
            {"mean_decel", jnum(f.mean_decel)},
            {"mean_force", jnum(f.mean_force)},
            {"peak_decel", f.peak_decel},
            {"peak_force", f.peak_force},
            {"stop_time", f.stop_time},
            {"contact", f.contact},
            {"recovered", f.recovered},
            {"recovery_error", f.recovery_error},
            {"recovery_time", f.recovery_time}}},
          {"refusals", r.refusals},
          {"last_refusal", r.last_refusal},
          {"fault", r.fault},
          {"fault_message", r.fault_message}};
}

// ---- trial ----
int cmd_trial(const std::string& spec, double mass, const std::string& algo, long long seed,
              const std::string& out, bool as_json) {
  dsim::Scenario s = load_scenario(spec);
  if (mass > 0) {
    s.patient.mass = mass;
    for (std::size_t i = 0; i < s.event_count; ++i) {
      if (s.events[i].action == dsim::OperatorAction::kSetMass) s.events[i].value = mass;
    }
  }
  if (!algo.empty() && !dsim::parse_algorithm(algo, s.controller.algorithm)) {
    throw InputError("--algorithm " + algo +
                     " is not a force controller (open_loop|a, friction_comp|b, "
                     "friction_comp_offset|c, pid|d, dob|e, friction_offset_dob)");
  }
  if (seed >= 0) s.sim.seed = static_cast<std::uint64_t>(seed);
  const dualmotor::Validation v = s.validate();
  if (!v.ok()) {
    char buf[4096];
    v.format(buf, sizeof buf);
    throw InputError(std::string("invalid scenario after the command-line overrides:\n") + buf);
  }
  const std::string cost = dsim::scenario_cost_error(s);
  if (!cost.empty()) throw InputError(cost);
  make_dir(out);
  const dsim::Identification& id = identification(as_json);
  dsim::TrialOptions opt;
  opt.robot = robot_ptr();
  if (!out.empty()) opt.csv_path = out + "/trial.csv";
  Progress prog("trial " + std::string(s.name.data()));
  opt.progress = [&](double f) { prog(f); };
  const dsim::TrialResult r = dsim::run_trial(s, id, opt);
  prog(1.0);
  const json j = trial_json(r);
  if (!out.empty()) {
    const std::string path = out + "/summary.json";
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (f == nullptr) throw InputError(path + ": cannot write");
    const bool wrote = std::fprintf(f, "%s\n", j.dump(2).c_str()) >= 0;
    if (std::fclose(f) != 0 || !wrote) throw std::runtime_error(path + ": write error");
  }
  if (as_json) {
    std::printf("%s\n", j.dump(2).c_str());
    return r.fault ? 1 : 0;
  }
  std::printf("Trial \"%s\" on the simulated %s: %.0f kg, %s, %.1f s simulated in %.2f s\n",
              r.scenario.c_str(), g_robot.name.c_str(), r.mass, dsim::algorithm_name(r.algorithm),
              r.duration, r.wall_time);
  std::printf("\nTime in each mode\n");
  for (int m = 0; m < dualmotor::kModeCount; ++m) {
    std::printf("  %-13s %7.2f s\n", dualmotor::to_string(static_cast<dualmotor::Mode>(m)),
                r.mode_time[static_cast<std::size_t>(m)]);
  }
  const auto& a = r.assistance;
  std::printf("\nAssistance (load cell vs set-point %.0f N, %ld periods)\n", a.force_desired,
              a.samples);
  if (a.samples > 0) {
    std::printf("  mean |error| %.1f N (%.1f %%), RMS %.1f N, max %.1f N; true tension %.1f N\n",
                a.mae, 100 * a.mae / a.force_desired, a.rms, a.max_abs, a.mae_true);
    std::printf("  |v0| >= 0.3 m/s: %.1f N over %ld periods; |v0| < 0.3 m/s: %.1f N over %ld\n",
                num(a.mae_fast), a.samples_fast, num(a.mae_slow_all), a.samples_slow_all);
  }
  const auto& f = r.fall;
  if (std::isfinite(f.fall_time)) {
    std::printf("\nFall (legs give way at %.2f s)\n", f.fall_time);
    if (!f.detected) {
      std::printf("  NOT DETECTED\n");
    } else {
      std::printf("  detected at %.3f s (%.0f ms after), speed %.3f m/s, height %.3f m\n",
                  f.detect_time, 1000 * (f.detect_time - f.fall_time), f.detect_speed,
                  f.detect_height);
      std::printf(
          "  stopping distance %.3f m in %.2f s; mean deceleration v^2/(2x) %.2f m/s^2, "
          "F = m(g+a) %.0f N\n",
          f.distance, f.stop_time, f.mean_decel, f.mean_force);
      std::printf(
          "  peak body deceleration %.2f m/s^2 (20 ms average), peak strap force %.0f N%s\n",
          f.peak_decel, f.peak_force, f.contact ? ", BODY REACHED THE FLOOR" : "");
      if (f.recovered) {
        std::printf("  recovery: back at the detection height %+.1f mm, %.1f s after detection\n",
                    1000 * f.recovery_error, f.recovery_time);
      } else {
        std::printf("  recovery not finished\n");
      }
    }
  }
  if (r.refusals > 0)
    std::printf("\n%d operator request(s) refused; last: %s\n", r.refusals, r.last_refusal.c_str());
  if (r.fault) std::printf("\nFAULT: %s\n", r.fault_message.c_str());
  if (!out.empty())
    std::printf("\nLog: %s/trial.csv, summary: %s/summary.json\n", out.c_str(), out.c_str());
  return r.fault ? 1 : 0;
}

// ---- fidelity ----
int cmd_fidelity(int participants, double walk, const std::string& out, bool as_json) {
  if (participants < 1 || participants > 100)
    throw InputError("--participants must be in [1, 100]");
  if (!(walk > 0.5 && walk <= 20)) throw InputError("--walk must be in (0.5, 20] m");
  make_dir(out);
  const dsim::Identification& id = identification(as_json);
  dsim::FidelityOptions opt;
  opt.robot = robot_ptr();
  opt.participants = participants;
  opt.walk_distance = walk;
  opt.csv_dir = out;
  Progress prog("fidelity");
  opt.progress = [&](double f) { prog(f); };
  const auto rows = dsim::run_fidelity(id, opt);
  if (as_json) {
    json j = json::object();
    for (const auto& r : rows) {
      j[dsim::algorithm_name(r.algorithm)] = {{"standing_sitting", jnum(r.fast)},
                                              {"walking", jnum(r.slow)},
                                              {"standing_sitting_sd", r.fast_sd},
                                              {"walking_sd", r.slow_sd},
                                              {"paper_standing_sitting", jnum(r.paper_fast)},
                                              {"paper_walking", jnum(r.paper_slow)},
                                              {"participants", r.runs.size()}};
    }
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("Force fidelity (paper Table Force_algo_results): mean absolute force error [N]\n");
  std::printf(
      "get-up-and-go course (sit, stand, walk %.1f m, sit), 200 N unloading, %d simulated\n"
      "participants 45-100 kg; standing/sitting = samples with |v0| >= 0.3 m/s, walking =\n"
      "samples with |v0| < 0.3 m/s between the stand-up and the sit-down\n\n",
      walk, participants);
  std::printf("  %-26s %16s %16s %10s %10s\n", "controller", "stand/sit sim", "walking sim",
              "paper s/s", "paper walk");
  for (const auto& r : rows) {
    const dsim::AlgorithmName* an = nullptr;
    for (const auto& n : dsim::kAlgorithmNames)
      if (n.algorithm == r.algorithm) an = &n;
    char ps[16] = "-", pw[16] = "-";
    if (std::isfinite(r.paper_fast)) std::snprintf(ps, sizeof ps, "%.1f", r.paper_fast);
    if (std::isfinite(r.paper_slow)) std::snprintf(pw, sizeof pw, "%.1f", r.paper_slow);
    std::printf("  %-26s %8.1f +- %5.1f %8.1f +- %5.1f %10s %10s\n", an ? an->label : "?",
                num(r.fast), r.fast_sd, num(r.slow), r.slow_sd, ps, pw);
  }
  std::printf(
      "\n(+- = standard deviation over participants; 5 %% of 200 N = 10 N, the requirement)\n");
  return 0;
}

// ---- fall ----
int cmd_fall(const std::string& out, bool as_json) {
  make_dir(out);
  const dsim::Identification& id = identification(as_json);
  dsim::FallOptions opt;
  opt.robot = robot_ptr();
  opt.csv_dir = out;
  Progress prog("fall");
  opt.progress = [&](double f) { prog(f); };
  const auto rows = dsim::run_fall_table(id, opt);
  if (as_json) {
    json arr = json::array();
    for (const auto& r : rows) {
      arr.push_back({{"mass", r.mass},
                     {"test", r.test},
                     {"theoretical", {{"a", r.theory_a}, {"x", r.theory_x}, {"F", r.theory_F}}},
                     {"measured", {{"a", jnum(r.a)}, {"x", r.x}, {"F", jnum(r.F)}}},
                     {"paper", {{"a", r.paper_a}, {"x", r.paper_x}, {"F", r.paper_F}}},
                     {"detect_speed", r.stats.detect_speed},
                     {"detected", r.stats.detected},
                     {"peak_decel", r.stats.peak_decel},
                     {"peak_force", r.stats.peak_force}});
    }
    std::printf("%s\n", arr.dump(2).c_str());
    return 0;
  }
  std::printf(
      "Fall tests (paper Table fall): weights released under 150 N unloading, detection at\n"
      "0.90 m/s; x from the output height at detection to the lowest point (encoders),\n"
      "a = v_i^2/(2x), F = m(g+a); theory x = 0.9^2/(2a)\n\n");
  std::printf("  %5s %-10s | %-19s | %-19s | %-19s\n", "kg", "test", "theory a / x / F",
              "simulated a / x / F", "paper meas. a / x / F");
  for (const auto& r : rows) {
    std::printf("  %5.0f %-10s | %4.1f %5.2f %7.1f | %4.1f %5.2f %7.1f | %4.1f %5.2f %7.1f\n",
                r.mass, r.test.c_str(), r.theory_a, r.theory_x, r.theory_F, num(r.a), r.x, num(r.F),
                r.paper_a, r.paper_x, r.paper_F);
  }
  std::printf("\n(requirement: stopped within 0.40 m at <= 1 m/s^2, 2 m/s^2 tolerable)\n");
  return 0;
}

}  // namespace

static int run_cli(int argc, char** argv) {
  CLI::App app{"dualmotor: control and simulation of a dual-motor patient lift"};
  app.set_version_flag("--version", std::string(dualmotor::kVersion));
  app.require_subcommand(1);

  bool json_out = false;
  auto* caps = app.add_subcommand("capabilities", "Force, speed and inertia of the prototype");
  caps->add_flag("--json", json_out, "Machine-readable output");

  auto* scen = app.add_subcommand("scenarios", "List the built-in scenarios");
  scen->add_flag("--json", json_out, "Machine-readable output");

  auto* ident = app.add_subcommand("identify",
                                   "Friction and brake identification on the simulated prototype");
  ident->add_flag("--json", json_out, "Machine-readable output");

  std::string scenario = "complete_trial", algorithm, out;
  double mass = -1;
  long long seed = -1;
  auto* trial =
      app.add_subcommand("trial", "Run a scenario (default: the complete trial) and summarise it");
  trial->add_option("--scenario", scenario, "Built-in scenario name or a JSON file path")
      ->capture_default_str();
  trial->add_option("--mass", mass, "Patient mass override [kg]")->check(CLI::Range(20.0, 300.0));
  trial->add_option("--algorithm", algorithm, "Force controller override (a..e, name)");
  trial->add_option("--seed", seed, "Sensor-noise seed override")->check(CLI::NonNegativeNumber);
  trial->add_option("--out", out, "Directory for the CSV log and summary.json");
  trial->add_flag("--json", json_out, "Machine-readable output");

  int participants = 8;
  double walk = 4.0;
  auto* fid =
      app.add_subcommand("fidelity", "Paper Table Force_algo_results on the simulated prototype");
  fid->add_option("--participants", participants, "Simulated participants")->capture_default_str();
  fid->add_option("--walk", walk, "Walking distance of the course [m]")->capture_default_str();
  fid->add_option("--out", out, "Directory for every run's CSV log");
  fid->add_flag("--json", json_out, "Machine-readable output");

  auto* fall = app.add_subcommand("fall", "Paper Table fall on the simulated prototype");
  fall->add_option("--out", out, "Directory for every run's CSV log");
  fall->add_flag("--json", json_out, "Machine-readable output");

  auto* params =
      app.add_subcommand("parameters",
                         "Markdown table of every robot-file field (docs/parameters.md): the "
                         "prototype's values and, with --robot, that robot's beside them");

  std::string robot_file;
  for (CLI::App* c : {caps, scen, ident, trial, fid, fall, params}) {
    c->add_option("--robot", robot_file, "Robot description file (JSON; default: the prototype)");
  }

  std::vector<std::pair<CLI::App*, dualmotor::cli::Runner>> extra;
  auto add_extra = [&](dualmotor::cli::Runner r, const char* name) {
    if (r) extra.emplace_back(app.get_subcommand(name), std::move(r));
  };
  add_extra(dualmotor::cli::add_virtual_prototype(app, g_robot), "virtual-prototype");
  add_extra(dualmotor::cli::add_campaign(app, g_robot), "campaign");
  for (auto& e : extra) {
    e.first->add_option("--robot", robot_file,
                        "Robot description file (JSON; default: the prototype)");
  }
  bool allow_unstamped = false;
  for (CLI::App* c : app.get_subcommands([](CLI::App*) { return true; })) {
    if (c->get_option_no_throw("--robot") != nullptr) {
      c->add_flag("--allow-unstamped", allow_unstamped,
                  "Accept a --robot file without a checksum (with a warning; a wrong checksum "
                  "is refused all the same)");
    }
  }
  add_extra(dualmotor::cli::add_robot(app), "robot");

  dualmotor::cli::strict_numbers(app);  // no NaN, inf or saturated integer gets through
  CLI11_PARSE(app, argc, argv);
  try {
    if (!robot_file.empty()) {
      const dsim::RobotLoad l =
          dsim::load_robot_file(robot_file, allow_unstamped ? dsim::ChecksumRule::kAllowMissing
                                                            : dsim::ChecksumRule::kRequire);
      if (!l.ok) throw InputError(l.error);
      if (!l.warning.empty()) std::fprintf(stderr, "dualmotor: warning: %s\n", l.warning.c_str());
      g_robot = l.robot;
    }
    for (auto& [cmd, run] : extra) {
      if (cmd->parsed()) return run();
    }
    if (caps->parsed()) return print_capabilities(json_out);
    if (params->parsed()) {
      const dsim::Robot proto = dsim::prototype_robot();
      std::vector<const dsim::Robot*> rs{&proto};
      if (!robot_file.empty()) rs.push_back(&g_robot);
      std::fputs(dsim::parameters_markdown(rs).c_str(), stdout);
      return 0;
    }
    if (scen->parsed()) return cmd_scenarios(json_out);
    if (ident->parsed()) return cmd_identify(json_out);
    if (trial->parsed()) return cmd_trial(scenario, mass, algorithm, seed, out, json_out);
    if (fid->parsed()) return cmd_fidelity(participants, walk, out, json_out);
    if (fall->parsed()) return cmd_fall(out, json_out);
  } catch (const InputError& e) {
    std::fprintf(stderr, "dualmotor: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dualmotor: error: %s\n", e.what());
    return 3;
  }
  return 0;
}

int main(int argc, char** argv) {
  const int rc = run_cli(argc, argv);
  // Standard output is an output like any other (--json > /dev/full must not succeed).
  if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
    std::fprintf(stderr, "dualmotor: error: cannot write to standard output (%s)\n",
                 std::strerror(errno));
    return rc != 0 ? rc : 1;
  }
  return rc;
}
