// SPDX-License-Identifier: MIT
// `dualmotor virtual-prototype`: a scenario through PrototypeActuator over a real pty against
// the simulated devices (src/hw/virtual/), compared with the direct simulation.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "dualmotor/platform/linux/loop_runner.hpp"
#include "dualmotor/sim/runner.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "virtual/virtual_prototype.hpp"

namespace dualmotor::cli {
namespace {

struct Options {
  std::string scenario = "complete_trial";
  double duration = std::nan("");  // NaN: the scenario's
  bool json = false;
  bool compare = true;
  bool checksum = false;
  unsigned baud = 115200;
  std::string em2 = "odrive";
};

const char* mode_name(int m) {
  static const char* names[] = {"Transfer", "Assistance", "FallArrest", "FallRecovery", "Fault"};
  return m >= 0 && m < kModeCount ? names[m] : "?";
}

nlohmann::json jitter_json(const platform::JitterSummary& j) {
  return {{"count", j.count}, {"min", j.min}, {"median", j.median}, {"p99", j.p99}, {"max", j.max}};
}

nlohmann::json budget_json(const hw::odrive::LinkBudget& b) {
  return {{"capacity_bytes", b.capacity},
          {"tx_bytes", b.tx_bytes},
          {"rx_bytes", b.rx_bytes},
          {"tx_us", b.tx_time},
          {"rx_us", b.rx_time},
          {"round_trip_us", b.round_trip},
          {"fits", b.fits}};
}

int run(const Options& o, const sim::Robot& robot) {
  sim::ScenarioLoad l;
  const bool file =
      o.scenario.find('/') != std::string::npos || o.scenario.find(".json") != std::string::npos;
  l = file ? sim::load_scenario_file(o.scenario) : sim::builtin_scenario(o.scenario);
  if (!l.ok) {
    std::fprintf(stderr, "dualmotor: virtual-prototype: %s\n", l.error.c_str());
    return 2;
  }
  if (!std::isnan(o.duration) && !(o.duration > 0 && o.duration <= 3600)) {
    std::fprintf(stderr, "dualmotor: virtual-prototype: --duration %g must be in (0, 3600] s\n",
                 o.duration);
    return 2;
  }
  sim::Scenario s = l.scenario;
  if (!std::isnan(o.duration)) s.sim.duration = o.duration;
  hw::vp::RunOptions ro;
  ro.checksum = o.checksum;
  ro.baud = o.baud;
  if (o.em2 == "counter") {
    ro.em2_source = hw::Em2Source::kCounter;
  } else if (o.em2 != "odrive") {
    std::fprintf(stderr, "dualmotor: virtual-prototype: --em2 must be odrive or counter\n");
    return 2;
  }
  sim::SimConfig sc;
  if (!sim::make_sim_config(s, robot.sim, sc)) {
    std::fprintf(stderr, "dualmotor: virtual-prototype: the scenario's trajectory does not fit\n");
    return 2;
  }
  // The robot's identification (the cached prototype one for the prototype) tunes the
  // friction compensation and the brake calibration, as in `dualmotor trial`.
  LiftConfig<double> lift = sim::lift_config_for(s, sim::robot_identification(robot), &robot);
  bool preset_brake = false;
  if (!lift.validate().ok()) {
    lift.brake = robot.lift.brake;  // the robot file's own calibration
    preset_brake = true;
  }
  auto vp = std::make_unique<hw::vp::VirtualPrototype>(s, sc, lift, ro);
  if (!vp->start()) {
    std::fprintf(stderr, "dualmotor: virtual-prototype: %s\n", vp->error().c_str());
    return 2;
  }
  const hw::vp::TrialLog& log = vp->run();
  hw::vp::TrialLog direct;
  hw::vp::Comparison cmp;
  if (o.compare) {
    direct = hw::vp::run_direct(s, sc, lift);
    cmp = hw::vp::compare(log, direct);
  }
  const platform::JitterSummary late = platform::summarize(log.lateness);
  const platform::JitterSummary wall = platform::summarize(log.wall);
  const hw::PrototypeLinkBudget& b = vp->actuator().link_budget();
  const hw::PrototypeStats& st = vp->actuator().stats();
  const auto switches = hw::vp::mode_switches(log);
  if (o.json) {
    nlohmann::json j;
    j["scenario"] = s.name.data();
    j["robot"] = robot.name;
    j["duration"] = s.sim.duration;
    j["tty"] = vp->tty();
    j["periods"] = log.periods;
    j["fault"] = log.fault;
    j["fault_message"] = log.fault_message;
    j["actuator_error"] = log.actuator_error;
    j["brake_calibration"] = preset_brake ? "preset" : "identified";
    nlohmann::json m = nlohmann::json::array();
    for (const auto& w : switches) m.push_back({{"mode", mode_name(w.mode)}, {"t", w.t}});
    j["modes"] = m;
    j["fall_distance"] = hw::vp::fall_distance(log);
    j["jitter"] = {{"lateness_us", jitter_json(late)}, {"wall_per_period_us", jitter_json(wall)}};
    j["link_budget"] = {{"baud", ro.baud},
                        {"checksum", ro.checksum},
                        {"feedback_period", budget_json(b.feedback)},
                        {"status_period", budget_json(b.status)}};
    j["uart_bytes"] = {{"to_odrive", log.bytes_to_device}, {"to_host", log.bytes_to_host}};
    j["odrive"] = {{"errors", st.odrive_errors},
                   {"retries", st.odrive_retries},
                   {"status_queries", st.status_queries}};
    j["wall_time"] = log.wall_time;
    if (o.compare) {
      j["comparison"] = {{"same_modes", cmp.same_modes},
                         {"max_switch_dt", cmp.max_switch_dt},
                         {"recovery_end_dt", cmp.recovery_end_dt},
                         {"force_rms", cmp.force_rms},
                         {"force_max", cmp.force_max},
                         {"fall_distance_sim", cmp.fall_distance_sim}};
    }
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf(
        "Virtual prototype: \"%s\" on robot \"%s\", %.2f s simulated, %ld periods, ODrive on "
        "%s\n",
        s.name.data(), robot.name.c_str(), s.sim.duration, log.periods, vp->tty().c_str());
    if (preset_brake)
      std::printf("  (brake calibration: the robot file's; the identified one did not validate)\n");
    std::printf("Modes:");
    for (const auto& w : switches) std::printf(" %s@%.3f", mode_name(w.mode), w.t);
    std::printf("\n");
    if (log.fault) std::printf("Fault: %s\n", log.fault_message.c_str());
    if (!log.actuator_error.empty())
      std::printf("Actuator error: %s\n", log.actuator_error.c_str());
    const double fd = hw::vp::fall_distance(log);
    if (fd >= 0) std::printf("Fall stopping distance: %.3f m\n", fd);
    std::printf("Loop lateness (lockstep clock) min/median/p99/max: %lld/%lld/%lld/%lld us\n",
                static_cast<long long>(late.min), static_cast<long long>(late.median),
                static_cast<long long>(late.p99), static_cast<long long>(late.max));
    std::printf(
        "Real time per period (host + devices + physics) min/median/p99/max: "
        "%lld/%lld/%lld/%lld us; whole run %.2f s\n",
        static_cast<long long>(wall.min), static_cast<long long>(wall.median),
        static_cast<long long>(wall.p99), static_cast<long long>(wall.max), log.wall_time);
    std::printf("Link budget at %u baud%s, %lld us period: capacity %u B each way\n", ro.baud,
                ro.checksum ? " with checksums" : "",
                static_cast<long long>(vp->actuator().config().odrive.period), b.feedback.capacity);
    std::printf("  feedback period: tx %u B, rx %u B, round trip %lld us\n", b.feedback.tx_bytes,
                b.feedback.rx_bytes, static_cast<long long>(b.feedback.round_trip));
    std::printf("  status period:   tx %u B, rx %u B, round trip %lld us\n", b.status.tx_bytes,
                b.status.rx_bytes, static_cast<long long>(b.status.round_trip));
    std::printf(
        "UART bytes: %llu to the ODrive, %llu back; ODrive errors %llu, retries %llu, "
        "status queries %llu\n",
        static_cast<unsigned long long>(log.bytes_to_device),
        static_cast<unsigned long long>(log.bytes_to_host),
        static_cast<unsigned long long>(st.odrive_errors),
        static_cast<unsigned long long>(st.odrive_retries),
        static_cast<unsigned long long>(st.status_queries));
    if (o.compare) {
      std::printf(
          "Against the direct simulation: modes %s, switch times within %.3f s (end of "
          "recovery %.3f s), strap force RMS %.2f N (max %.2f N), fall %.3f m vs %.3f m\n",
          cmp.same_modes ? "identical" : "DIFFERENT", cmp.max_switch_dt, cmp.recovery_end_dt,
          cmp.force_rms, cmp.force_max, cmp.fall_distance_vp, cmp.fall_distance_sim);
    }
  }
  return 0;
}

}  // namespace

Runner add_virtual_prototype(CLI::App& app, const sim::Robot& robot) {
  auto opt = std::make_shared<Options>();
  auto* c = app.add_subcommand("virtual-prototype",
                               "A scenario through the device protocols on a pseudo-terminal "
                               "against simulated devices");
  c->add_option("--scenario", opt->scenario, "Built-in scenario name or a .json file")
      ->capture_default_str();
  c->add_option("--duration", opt->duration, "Simulated time [s] (default: the scenario's)");
  c->add_option("--baud", opt->baud, "ODrive UART rate [bit/s]")
      ->check(CLI::IsMember({115200u, 230400u, 460800u, 921600u}))
      ->capture_default_str();
  c->add_flag("--checksum", opt->checksum, "ODrive checksums on (needs the budget to fit)");
  c->add_option("--em2", opt->em2, "EM2 feedback: odrive (its estimate) or counter")
      ->capture_default_str();
  c->add_flag("--json", opt->json, "Machine-readable output");
  c->add_flag("!--no-compare", opt->compare, "Skip the direct-simulation comparison");
  // --robot FILE is added by main() (shared with every subcommand) and loaded into `robot`.
  return [opt, &robot]() { return run(*opt, robot); };
}

}  // namespace dualmotor::cli
