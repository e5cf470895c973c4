// SPDX-License-Identifier: MIT
// Processor-in-the-loop image (QEMU mps2-an386): the same ControlLoop<float> + LiftTask<float> +
// LiftController<float> (LiftConfig<float>::prototype(), 250 Hz) as the host, over the frame
// link on UART0 (link::LinkActuator: SensorInput frames in, ControlOutput frames out, the frame
// times drive link::LinkClock in lockstep with the host's simulated time). Deadlines run on
// SysTick. Ends on the host's EndOfRun frame: prints the link counters and, when QEMU runs with
// -icount shift=0, the instructions per controller step by mode, through semihosting; exits 0
// when every one of the host's periods got exactly one answer.
#include <array>
#include <cstdint>

#include "cmsdk_uart.hpp"
#include "cortex_m.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/control/lift_task.hpp"
#include "dualmotor/link/pil.hpp"
#include "dualmotor/loop.hpp"
#include "fault.hpp"
#include "semihosting.hpp"
#include "systick_clock.hpp"
#include "text.hpp"

namespace dualmotor::fw {

namespace {
constexpr std::uint32_t kCoreHz = 25000000;  // mps2-an386 processor clock
constexpr std::uintptr_t kUart0 = 0x40004000u;
constexpr std::uint32_t kBaud = 921600;
constexpr int kUart0RxIrq = 0;
CmsdkUart* g_uart = nullptr;    // for the RX interrupt
constexpr Tick kPeriod = 4000;  // control period [us]; the host checks its scenario matches

void print(const Line& l) noexcept { semihosting::write(l.c_str()); }

struct ModeStats {
  std::uint32_t steps = 0;
  std::uint64_t sum = 0;  // SysTick ticks
  std::uint32_t max = 0;
};

// Runs `iterations` of a two-instruction loop (subs, bne): 2 x iterations instructions.
void spin(std::uint32_t iterations) noexcept {
  asm volatile(
      "1: subs %0, %0, #1 \n"
      "   bne 1b \n"
      : "+r"(iterations)
      :
      : "cc");
}

// The LiftTask with each step bracketed by SysTick reads (instructions under -icount).
class TimedTask {
 public:
  TimedTask(LiftTask<float>& task, SysTickClock& wall, std::uint32_t overhead) noexcept
      : task_(task), wall_(wall), overhead_(overhead) {}
  Command<float> step(const Measurements<float>& m, float dt) noexcept {
    const std::uint32_t c0 = wall_.counts();
    const Command<float> c = task_.step(m, dt);
    const std::uint32_t c1 = wall_.counts();
    const std::uint32_t ticks = c1 - c0 > overhead_ ? c1 - c0 - overhead_ : 0u;
    ModeStats& s = stats_[static_cast<std::size_t>(task_.controller().status().mode)];
    ++s.steps;
    s.sum += ticks;
    if (ticks > s.max) s.max = ticks;
    return c;
  }
  const std::array<ModeStats, kModeCount>& stats() const noexcept { return stats_; }

 private:
  LiftTask<float>& task_;
  SysTickClock& wall_;
  std::uint32_t overhead_;
  std::array<ModeStats, kModeCount> stats_{};
};
}  // namespace

[[noreturn]] void fatal(FatalCause cause, std::uint32_t detail) noexcept {
  Line l;
  l << "FATAL cause " << static_cast<int>(cause) << " detail " << detail << "\n";
  print(l);
  semihosting::exit(100 + static_cast<int>(cause));
}

}  // namespace dualmotor::fw

extern "C" void SysTick_Handler() noexcept { dualmotor::fw::SysTickClock::on_tick(); }
extern "C" void Uart0Rx_Handler() noexcept {
  if (dualmotor::fw::g_uart != nullptr) dualmotor::fw::g_uart->on_rx_interrupt();
}

namespace dualmotor::fw {

int run() noexcept {
  SysTickClock wall;
  wall.start(kCoreHz);
  cm4::enable_irq();

  // Instructions per SysTick tick (40 under -icount shift=0 at 25 MHz; meaningless otherwise).
  constexpr std::uint32_t kSpin = 500000;
  print(Line() << "pil: calibrating\n");  // QEMU 7.2: time before the first semihosting call
  std::uint32_t ticks = 0;                // reads ~0, so calibrate after it, twice
  for (int rep = 0; rep < 2; ++rep) {
    const std::uint32_t s0 = wall.counts();
    spin(kSpin);
    ticks = wall.counts() - s0;
  }
  const std::uint32_t t0 = wall.counts();
  const std::uint32_t overhead = wall.counts() - t0;
  const float instr_per_tick =
      ticks > 0u ? 2.0F * static_cast<float>(kSpin) / static_cast<float>(ticks) : 0.0F;
  const bool icount = instr_per_tick > 39.5F && instr_per_tick < 40.5F;

  CmsdkUart uart(kUart0, kCoreHz, kBaud, wall, kUart0RxIrq);
  g_uart = &uart;
  link::LinkClock clock;
  const LiftConfig<float> cfg = LiftConfig<float>::prototype();
  LiftController<float> ctl(cfg);
  link::LinkActuator act(uart, wall, clock, ctl);
  if (act.configure() != IoStatus::kOk || act.activate() != IoStatus::kOk) {
    print(Line() << "pil: FAIL (UART0 did not open)\n");
    semihosting::exit(2);
  }
  LiftTask<float> task(ctl, &act);
  TimedTask timed(task, wall, overhead);
  LoopConfig lc;
  lc.period = kPeriod;
  ControlLoop<float> loop(act, clock, lc);
  {
    Line l;
    l << "pil: ready, period " << static_cast<std::int64_t>(kPeriod) << " us, ";
    if (icount) {
      l.fixed(instr_per_tick, 2) << " instructions/tick (-icount)\n";
    } else {
      l << "not under -icount (no instruction counts)\n";
    }
    print(l);
  }

  // Wait for the host's first frame (QEMU may start well before the host sends).
  link::Received r = act.receive();
  for (int tries = 0; tries < 12 && r == link::Received::kTimeout; ++tries) r = act.receive();
  if (r == link::Received::kTimeout) {
    print(Line() << "pil: FAIL (no frame from the host)\n");
    semihosting::exit(3);
  }
  loop.start();
  Mode mode = ctl.status().mode;
  std::uint32_t first_error_period = 0;
  bool had_error = false;
  while (r != link::Received::kEndOfRun) {
    if (r != link::Received::kSensorInput && !had_error) {
      had_error = true;
      first_error_period = static_cast<std::uint32_t>(loop.stats().periods);
      Line l;
      l << "pil: period " << first_error_period << ": link " << link::to_string(r);
      if (r == link::Received::kBadFrame) l << " (" << link::to_string(act.last_decode()) << ")";
      l << " -> read error, kFaultCommLost\n";
      print(l);
    }
    (void)loop.period(timed);
    const Mode now = ctl.status().mode;
    if (now != mode) {
      Line l;
      l << "pil: period " << static_cast<std::int64_t>(loop.stats().periods - 1) << " t=";
      l.fixed(to_seconds<float>(clock.now()), 3)
          << " s: " << to_string(mode) << " -> " << to_string(now);
      if (now == Mode::kFault) l << " (cause " << static_cast<int>(ctl.status().fault.cause) << ")";
      l << "\n";
      print(l);
      mode = now;
    }
    r = act.receive();
  }

  const link::LinkStats& ls = act.stats();
  const auto periods = static_cast<std::uint32_t>(loop.stats().periods);
  {
    Line l;
    l << "pil: end of run: host periods " << act.end_of_run().periods << ", MCU periods " << periods
      << ", frames in " << ls.frames_in << ", out " << ls.frames_out << ", errors " << ls.errors
      << " (timeouts " << ls.timeouts << "), write failures " << ls.write_fails << "\n";
    print(l);
  }
  if (icount) {
    print(Line() << "mode          steps  mean[instr]  max[instr]\n");
    std::uint64_t all_sum = 0;
    std::uint32_t all_steps = 0;
    std::uint32_t all_max = 0;
    for (int i = 0; i < kModeCount; ++i) {
      const ModeStats& s = timed.stats()[static_cast<std::size_t>(i)];
      all_sum += s.sum;
      all_steps += s.steps;
      if (s.max > all_max) all_max = s.max;
      Line l;
      l << "pil-mode " << to_string(static_cast<Mode>(i)) << " " << s.steps << " ";
      if (s.steps > 0u) {
        l.fixed(instr_per_tick * static_cast<float>(s.sum) / static_cast<float>(s.steps), 0) << " ";
        l.fixed(instr_per_tick * static_cast<float>(s.max), 0);
      } else {
        l << "- -";
      }
      l << "\n";
      print(l);
    }
    if (all_steps > 0u) {
      Line l;
      l << "pil-mode all " << all_steps << " ";
      l.fixed(instr_per_tick * static_cast<float>(all_sum) / static_cast<float>(all_steps), 0)
          << " ";
      l.fixed(instr_per_tick * static_cast<float>(all_max), 0) << "\n";
      print(l);
    }
  }
  const bool ok = act.end_of_run().periods == periods && ls.frames_out == periods;
  print(Line() << (ok ? "pil: PASS\n" : "pil: FAIL (period count mismatch)\n"));
  semihosting::exit(ok ? 0 : 1);
}

}  // namespace dualmotor::fw

int main() { return dualmotor::fw::run(); }
