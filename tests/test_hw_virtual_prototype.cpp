// SPDX-License-Identifier: MIT
// The virtual prototype: the lift controller over PrototypeActuator, real ODrive ASCII bytes on
// a real pseudo-terminal, simulated devices; compared with the direct simulation.
#include <catch2/catch.hpp>

#include <cstdio>

#include "dualmotor/sim/runner.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "virtual/virtual_prototype.hpp"

using namespace dualmotor;
using namespace dualmotor::hw::vp;

namespace {

struct Setup {
  sim::Scenario scenario;
  sim::SimConfig sim;
  LiftConfig<double> lift;
};

Setup setup(const char* name, double duration = -1) {
  const sim::ScenarioLoad l = sim::builtin_scenario(name);
  REQUIRE(l.ok);
  Setup s;
  s.scenario = l.scenario;
  if (duration > 0) s.scenario.sim.duration = duration;
  REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
  s.lift = sim::lift_config_for(s.scenario, sim::prototype_identification());
  if (!s.lift.validate().ok()) {
    // The identified brake calibration may not match the controller's model exactly (both
    // runs use the same configuration either way): the prototype preset's calibration.
    s.lift.brake = LiftConfig<double>::prototype(s.scenario.controller.algorithm).brake;
  }
  REQUIRE(s.lift.validate().ok());
  return s;
}

void print_modes(const char* what, const TrialLog& log) {
  std::printf("%s:", what);
  for (const ModeSwitch& m : mode_switches(log)) std::printf(" %d@%.3f", m.mode, m.t);
  std::printf("\n");
}

}  // namespace

TEST_CASE("virtual prototype: the fall scenario matches the direct simulation", "[hw][vp]") {
  const Setup s = setup("fall");
  VirtualPrototype vp(s.scenario, s.sim, s.lift);
  INFO(vp.error());
  REQUIRE(vp.start());
  const TrialLog& a = vp.run();
  const TrialLog b = run_direct(s.scenario, s.sim, s.lift);
  print_modes("vp", a);
  print_modes("direct", b);
  const Comparison c = compare(a, b);
  std::printf("fault %d %s / %s; actuator %s\n", a.fault, a.fault_message.c_str(),
              b.fault_message.c_str(), a.actuator_error.c_str());
  std::printf(
      "same %d dt %.4f rms %.2f max %.2f n %ld fall %.4f %.4f wall %.2f s bytes %llu/%llu\n",
      c.same_modes, c.max_switch_dt, c.force_rms, c.force_max, c.force_samples, c.fall_distance_vp,
      c.fall_distance_sim, a.wall_time, static_cast<unsigned long long>(a.bytes_to_device),
      static_cast<unsigned long long>(a.bytes_to_host));
  CHECK_FALSE(a.fault);
  CHECK(c.same_modes);
}
