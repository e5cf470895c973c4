// SPDX-License-Identifier: MIT
// The fixed-rate Linux loop: logic only (periods counted, statistics consistent), never timing.
#include <catch2/catch.hpp>

#include <cstring>

#include "dualmotor/platform/linux/loop_runner.hpp"

using namespace dualmotor;

namespace {

// An actuator that counts calls and always answers.
class CountingActuator final : public Actuator<double> {
 public:
  CountingActuator() { force_state(LifecycleState::kActive); }
  std::uint32_t faults() const noexcept override { return kFaultNone; }
  long reads = 0, writes = 0;

 protected:
  IoStatus do_read(Measurements<double>& m) noexcept override {
    ++reads;
    m.force_stamp = m.time;
    return IoStatus::kOk;
  }
  IoStatus do_write(const Command<double>& c) noexcept override {
    (void)c;
    ++writes;
    return IoStatus::kOk;
  }
};

struct Zero {
  long steps = 0;
  Command<double> step(const Measurements<double>& m, double dt) noexcept {
    (void)m;
    (void)dt;
    ++steps;
    return Command<double>{};
  }
};

struct Counter final : public LoopObserver<double> {
  long n = 0;
  void on_period(const PeriodRecord<double>& r, const Actuator<double>& a) noexcept override {
    (void)r;
    (void)a;
    ++n;
  }
};

}  // namespace

TEST_CASE("Linux loop runner: 300 periods at 1 kHz on the monotonic clock", "[hw][loop]") {
  CountingActuator act;
  platform::LinuxLoopConfig cfg;
  cfg.loop.period = 1000;
  platform::LinuxLoopRunner<double> runner(act, cfg);
  const platform::RealtimeReport& rt = runner.prepare();
  CHECK(std::strlen(rt.message) > 0);  // says what was granted or refused
  Zero ctrl;
  Counter obs;
  const platform::JitterReport& r = runner.run(ctrl, 300, &obs);
  CHECK(r.loop.periods == 300);
  CHECK(ctrl.steps == 300);
  CHECK(obs.n == 300);
  CHECK(act.reads == 300);
  CHECK(act.writes == 300);
  CHECK(r.loop.io_errors == 0);
  CHECK(r.lateness.count == 300);
  CHECK(r.period_error.count == 299);
  CHECK(r.lateness.min <= r.lateness.median);
  CHECK(r.lateness.median <= r.lateness.p99);
  CHECK(r.lateness.p99 <= r.lateness.max);
  CHECK(r.period_error.min <= r.period_error.median);
  CHECK(r.period_error.p99 <= r.period_error.max);
  CHECK(r.lateness.min >= 0);
  char buf[512];
  CHECK(platform::format_report(r, buf, sizeof buf) > 0);
  CHECK(std::strstr(buf, "periods 300") != nullptr);
}

TEST_CASE("Linux loop runner: overruns are counted (manual clock)", "[hw][loop]") {
  CountingActuator act;
  ManualClock clock(0);
  platform::LinuxLoopConfig cfg;
  cfg.loop.period = 1000;
  cfg.realtime = false;
  cfg.lock_memory = false;
  platform::LinuxLoopRunner<double> runner(act, cfg, &clock);
  runner.prepare();
  struct Slow {
    ManualClock& c;
    Command<double> step(const Measurements<double>& m, double dt) noexcept {
      (void)m;
      (void)dt;
      c.advance(2500);  // every period takes 2.5 periods
      return Command<double>{};
    }
  } slow{clock};
  const platform::JitterReport& r = runner.run(slow, 10, nullptr);
  CHECK(r.loop.periods == 10);
  CHECK(r.loop.overruns == 9);
  // Starts at 2500 k us; deadlines skip whole periods: lateness alternates 500, 0 and the
  // missed periods 1, 2, 1, 2, ... (9 late periods: 5 x 1 + 4 x 2).
  CHECK(r.loop.missed_periods == 13);
  CHECK(r.lateness.max == 500);
  CHECK(r.lateness.min == 0);
  CHECK(r.period_error.count == 9);
  CHECK(r.period_error.min == 1500);  // 2500 us measured vs 1000 us nominal, every period
  CHECK(r.period_error.max == 1500);
}
