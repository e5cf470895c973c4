// SPDX-License-Identifier: MIT
// The one control loop over Actuator& and Clock&: a fake actuator that is not the simulator,
// the lifecycle, I/O failures and overruns reaching the controller's safety monitor, and
// integer time (a trial at 30 days of uptime and across a 32-bit counter wrap behaves exactly
// as one started at 0).
#include <catch2/catch.hpp>
#include <cstdint>
#include <vector>

#include "dualmotor/clock.hpp"
#include "dualmotor/control/lift_task.hpp"
#include "dualmotor/core/time.hpp"
#include "dualmotor/loop.hpp"
#include "dualmotor/sim/runner.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "support/alloc_counter.hpp"

using dualmotor::Actuator;
using dualmotor::Command;
using dualmotor::ControlLoop;
using dualmotor::IoStatus;
using dualmotor::LifecycleState;
using dualmotor::LiftConfig;
using dualmotor::LiftController;
using dualmotor::LiftTask;
using dualmotor::LoopConfig;
using dualmotor::ManualClock;
using dualmotor::Measurements;
using dualmotor::Mode;
using dualmotor::Tick;

namespace {

// A hardware-like actuator: a lift standing still with 300 N on the strap, its own stamps
// from the clock, failures on demand. Records every write.
template <typename S>
class FakeActuator final : public Actuator<S> {
 public:
  explicit FakeActuator(ManualClock& clock) : clock_(clock) { writes.reserve(4096); }
  bool fail_configure = false;
  bool fail_reads = false;
  std::vector<Command<S>> writes;
  std::vector<Tick> read_times;
  std::uint32_t faults() const noexcept override { return 0; }

 protected:
  IoStatus on_configure() noexcept override {
    if (fail_configure) {
      this->set_error(IoStatus::kTimeout, "fake: the drive did not answer 'r vbus_voltage'");
      return IoStatus::kTimeout;
    }
    return IoStatus::kOk;
  }
  IoStatus do_read(Measurements<S>& m) noexcept override {
    if (fail_reads) return IoStatus::kTimeout;
    m = Measurements<S>{};
    m.time = clock_.now();
    m.encoder_stamp = m.time;
    m.force = S(300);
    m.force_stamp = m.time - 2000;
    if (read_times.size() < read_times.capacity()) read_times.push_back(m.time);
    return IoStatus::kOk;
  }
  IoStatus do_write(const Command<S>& c) noexcept override {
    if (writes.size() < writes.capacity()) writes.push_back(c);
    return IoStatus::kOk;
  }

 private:
  ManualClock& clock_;
};

}  // namespace

TEMPLATE_TEST_CASE("the loop drives any Actuator: lifecycle, periods from the clock, no allocation",
                   "[loop]", float, double) {
  using S = TestType;
  ManualClock clock(123456789);
  FakeActuator<S> act(clock);
  act.read_times.reserve(64);
  LiftController<S> ctrl(LiftConfig<S>::prototype());
  LiftTask<S> task(ctrl);
  LoopConfig lc;
  lc.period = 4000;
  ControlLoop<S> loop(act, clock, lc);

  // Not configured: reads and writes are refused, the loop reports the link as lost.
  CHECK(act.state() == LifecycleState::kUnconfigured);
  auto r = loop.period(task);
  CHECK(r.read_status == IoStatus::kNotOpen);
  CHECK((r.m.faults & dualmotor::kFaultCommLost) != 0u);
  CHECK(act.writes.empty());
  // A failing configure: error state with the readable cause; clear_error() starts over.
  act.fail_configure = true;
  CHECK(act.configure() == IoStatus::kTimeout);
  CHECK(act.state() == LifecycleState::kError);
  CHECK(std::string(act.error().cause) == "fake: the drive did not answer 'r vbus_voltage'");
  CHECK(act.activate() == IoStatus::kNotOpen);
  act.clear_error();
  act.fail_configure = false;
  REQUIRE(act.configure() == IoStatus::kOk);
  REQUIRE(act.activate() == IoStatus::kOk);
  CHECK(act.state() == LifecycleState::kActive);

  // A fresh controller and loop on the active actuator: periods every 4000 us, dt = 4 ms.
  LiftController<S> c2(LiftConfig<S>::prototype());
  LiftTask<S> t2(c2);
  ControlLoop<S> loop2(act, clock, lc);
  act.writes.clear();
  act.read_times.clear();
  std::size_t allocs = 0;
  for (int k = 0; k < 50; ++k) {
    dualmotor::test::AllocationGuard g;
    const auto& rec = loop2.period(t2);
    allocs += g.count();
    CHECK(rec.read_status == IoStatus::kOk);
    CHECK(rec.m.faults == 0u);
    CHECK(double(rec.dt) == Approx(0.004).epsilon(1e-6));
  }
  CHECK(allocs == 0);
  REQUIRE(act.read_times.size() == 50);
  for (std::size_t i = 1; i < act.read_times.size(); ++i) {
    CHECK(act.read_times[i] - act.read_times[i - 1] == 4000);
  }
  CHECK(act.writes.size() == 50);
  CHECK(c2.status().mode == Mode::kTransfer);
  CHECK(loop2.stats().overruns == 0);
  // deactivate: I/O refused again.
  CHECK(act.deactivate() == IoStatus::kOk);
  CHECK(loop2.period(t2).read_status == IoStatus::kNotOpen);
}

TEMPLATE_TEST_CASE("I/O failures and overruns reach the safety monitor: safe state, cause",
                   "[loop][safety]", float, double) {
  using S = TestType;
  const auto cfg = LiftConfig<S>::prototype();
  SECTION("a read that times out: kFaultCommLost, Fault, the safe command") {
    ManualClock clock(0);
    FakeActuator<S> act(clock);
    REQUIRE(act.configure() == IoStatus::kOk);
    REQUIRE(act.activate() == IoStatus::kOk);
    LiftController<S> ctrl(cfg);
    LiftTask<S> task(ctrl);
    ControlLoop<S> loop(act, clock);
    for (int k = 0; k < 10; ++k) loop.period(task);
    REQUIRE(ctrl.status().mode == Mode::kTransfer);
    act.fail_reads = true;
    const auto& r = loop.period(task);
    CHECK(r.read_status == IoStatus::kTimeout);
    CHECK(ctrl.status().mode == Mode::kFault);
    CHECK(ctrl.status().fault.cause == dualmotor::FaultCause::kDeviceFault);
    CHECK((ctrl.status().fault.faults & dualmotor::kFaultCommLost) != 0u);
    const auto safe = dualmotor::safe_command(cfg.brake);
    CHECK(act.writes.back().brake_angle == safe.brake_angle);
    CHECK(act.writes.back().em2_torque == S(0));
    CHECK(act.writes.back().em1_velocity == S(0));
    CHECK(loop.stats().io_errors == 1);
  }
  SECTION("overruns: skipped deadlines counted; 3 missed in a row report kFaultOverrun") {
    ManualClock clock(0);
    FakeActuator<S> act(clock);
    REQUIRE(act.configure() == IoStatus::kOk);
    REQUIRE(act.activate() == IoStatus::kOk);
    LiftController<S> ctrl(cfg);
    LiftTask<S> task(ctrl);
    ControlLoop<S> loop(act, clock);
    for (int k = 0; k < 10; ++k) loop.period(task);
    clock.advance(2 * 4000 + 500);  // 2 periods missed: counted, not yet a fault
    auto r = loop.period(task);
    CHECK(r.missed == 2);
    CHECK(r.lateness == 500);
    CHECK((r.m.faults & dualmotor::kFaultOverrun) == 0u);
    CHECK(loop.stats().overruns == 1);
    CHECK(loop.stats().missed_periods == 2);
    // The controller sees a 12.5 ms period: within dt_max (20 ms), no fault yet.
    CHECK(double(r.dt) == Approx(0.0125).epsilon(1e-6));
    CHECK(ctrl.status().mode == Mode::kTransfer);
    clock.advance(3 * 4000);  // 3 missed: the overrun fault
    r = loop.period(task);
    CHECK(r.missed == 3);
    CHECK((r.m.faults & dualmotor::kFaultOverrun) != 0u);
    CHECK(ctrl.status().mode == Mode::kFault);
    CHECK((ctrl.status().fault.faults & dualmotor::kFaultOverrun) != 0u);
  }
}

TEST_CASE("TickExtender: a wrapping 32-bit counter gives monotonic ticks across wraps", "[time]") {
  const std::uint32_t start = 0xFFFFFF00u;
  dualmotor::TickExtender ext(start, 1000);
  Tick prev = ext.now();
  std::uint32_t raw = start;
  for (int k = 0; k < 100000; ++k) {
    raw += 997u;  // wraps after ~0.26 s of 1 us ticks... and again every 71.6 min of counts
    const Tick t = ext.extend(raw);
    CHECK(t - prev == 997);
    prev = t;
    CHECK(ext.past(raw - 5000u) == t - 5000);
  }
  CHECK(prev == 1000 + Tick(997) * 100000);
  CHECK(dualmotor::to_ticks(0.004) == 4000);
  CHECK(dualmotor::to_ticks(-0.0000005) == -1);  // rounds half away from zero
  CHECK(dualmotor::to_seconds<float>(4000) == 0.004f);
}

namespace {

struct Trace {
  std::vector<double> values;
  std::vector<int> modes;
};

template <typename S>
Trace run_trial(const char* scenario, Tick offset, bool wrap32) {
  namespace sim = dualmotor::sim;
  const auto load = sim::builtin_scenario(scenario);
  REQUIRE(load.ok);
  sim::SimConfig sc;
  REQUIRE(sim::make_sim_config(load.scenario, sim::prototype_sim_config(), sc));
  sc.clock_offset = offset;
  sc.clock_wrap32 = wrap32;
  sim::ScenarioRunner<S> run(load.scenario, sc, LiftConfig<S>::prototype());
  Trace tr;
  tr.values.reserve(static_cast<std::size_t>(run.total_steps()) * 5);
  while (run.step()) {
    const auto& c = run.actuator().last_command();
    tr.values.push_back(double(c.em1_velocity));
    tr.values.push_back(double(c.em2_torque));
    tr.values.push_back(double(c.brake_angle));
    tr.values.push_back(run.actuator().plant().x0());
    tr.values.push_back(double(run.controller().status().force_desired));
    tr.modes.push_back(static_cast<int>(run.controller().status().mode));
  }
  return tr;
}

}  // namespace

TEMPLATE_TEST_CASE("long uptime: a trial at 30 days and across a 32-bit wrap is the trial at 0",
                   "[time][loop][sim]", float, double) {
  using S = TestType;
  const Tick day = Tick(86400) * 1000000;
  // The fall scenario (assistance, a fall, the arrest, recovery) and the complete trial.
  for (const char* name : {"fall", "complete_trial"}) {
    const Trace ref = run_trial<S>(name, 0, false);
    const Trace late = run_trial<S>(name, 30 * day, false);
    // 2^32 us is 71.6 min; start 2 s before the counter wraps.
    const Tick wrap_start = (Tick(1) << 32) - 2000000;
    const Trace wrapped = run_trial<S>(name, wrap_start, true);
    CAPTURE(name);
    REQUIRE(ref.modes.size() > 1000);
    // The trial visits Assistance and FallArrest, so the load-cell age, the fall detector's
    // time and the arrest all ran on the offset clock.
    bool arrest = false;
    for (int m : ref.modes) arrest = arrest || m == static_cast<int>(Mode::kFallArrest);
    CHECK(arrest);
    CHECK(late.modes == ref.modes);
    CHECK(wrapped.modes == ref.modes);
    // Bit for bit: integer time leaves nothing of the absolute clock in the maths.
    REQUIRE(late.values.size() == ref.values.size());
    REQUIRE(wrapped.values.size() == ref.values.size());
    std::size_t diff_late = 0, diff_wrap = 0;
    for (std::size_t i = 0; i < ref.values.size(); ++i) {
      diff_late += late.values[i] != ref.values[i];
      diff_wrap += wrapped.values[i] != ref.values[i];
    }
    CHECK(diff_late == 0);
    CHECK(diff_wrap == 0);
  }
}
