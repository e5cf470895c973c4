// SPDX-License-Identifier: MIT
// x86-64 instruction counts of LiftController<float>::step per mode, on the firmware bench
// image's scenario (firmware/apps/bench/scenario.hpp, 2800 periods at 250 Hz), counted by
// callgrind: collection is on only inside step(), and the counts are dumped at the scenario's
// fixed mode changes (steps 350, 1138, 1565, 2338, 2650: the mode after the step, as
// bench/m4f_trace.py counts on the M4F). Not part of the build: bench/step_callgrind.sh builds
// and runs it for any tree (so that two trees are measured with the same harness).
#include <valgrind/callgrind.h>

#include <cstdio>

#include "dualmotor/control/lift_controller.hpp"
#include "scenario.hpp"

int main() {
  namespace b = dualmotor::fw::bench;
  const auto cfg = dualmotor::LiftConfig<float>::prototype();
  dualmotor::LiftController<float> ctl(cfg);
  b::Scenario scenario;
  dualmotor::Command<float> cmd{};
  dualmotor::Mode mode = ctl.status().mode;
  const float dt = dualmotor::to_seconds<float>(b::kPeriod);
  const int edges[] = {350, 1138, 1565, 2338, 2650};
  const char* names[] = {"Transfer",     "Assistance", "FallArrest",
                         "FallRecovery", "Transfer2",  "Fault"};
  int seg = 0;
  unsigned hash = 2166136261u;  // FNV-1a of the commands and modes: the same trial in both trees
  for (int k = 0; k < b::kSteps; ++k) {
    if (seg < 5 && k == edges[seg]) {
      CALLGRIND_DUMP_STATS_AT(names[seg]);
      ++seg;
    }
    dualmotor::Measurements<float> m;
    dualmotor::OperatorInput<float> op;
    scenario.next(k, cmd, mode, m, op);
    CALLGRIND_TOGGLE_COLLECT;
    cmd = ctl.step(m, op, dt);
    CALLGRIND_TOGGLE_COLLECT;
    mode = ctl.status().mode;
    const float v[] = {cmd.em1_velocity, cmd.em2_torque};
    const unsigned char* p = reinterpret_cast<const unsigned char*>(v);
    for (unsigned i = 0; i < sizeof v; ++i) hash = (hash ^ p[i]) * 16777619u;
    hash = (hash ^ static_cast<unsigned>(mode)) * 16777619u;
  }
  CALLGRIND_DUMP_STATS_AT(names[5]);
  std::printf("hash %08x mode %d\n", hash, static_cast<int>(mode));
  return 0;
}
