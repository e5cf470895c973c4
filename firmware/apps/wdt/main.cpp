// SPDX-License-Identifier: MIT
// Watchdog test image (QEMU mps2-an386, case 21 of the fault campaign): the CMSDK APB watchdog
// resets a hung MCU, which boots into the safe state and never resumes assistance by itself.
//
//   boot 1: LiftController<float> runs 20 periods of 4 ms on plausible measurements and feeds the
//           watchdog (20 ms to the NMI) every period, then the main loop hangs (interrupts
//           still run: the watchdog is fed by the control loop only). The NMI handler writes
//           the safe outputs and does not feed; the second expiry resets the system.
//   boot 2: the boot record (RAM above .bss, not touched by the startup code or QEMU's reset)
//           says the watchdog reset a running controller: the first period reports
//           kFaultOverrun, the controller latches Fault; 50 periods later, without any operator
//           request, it is still in Fault and every command is the safe command. Only an
//           operator reset leaves Fault.
// Output through semihosting; exit status 0 = PASS (1: a check failed, 2: no reset came,
// 3: a reset loop).
#include <cstdint>

#include "boot_record.hpp"
#include "cmsdk_watchdog.hpp"
#include "cortex_m.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/control/lift_model.hpp"
#include "fault.hpp"
#include "semihosting.hpp"
#include "systick_clock.hpp"
#include "text.hpp"

extern "C" char _ebss[];

namespace dualmotor::fw {

namespace {
constexpr std::uint32_t kCoreHz = 25000000;          // mps2-an386 processor and watchdog clock
constexpr std::uintptr_t kRecordAddr = 0x203F0000u;  // 64 KiB below the top of RAM (stack)
constexpr Tick kPeriod = 4000;                       // control period [us]
constexpr std::uint32_t kWatchdogUs = 20000;         // to the NMI; the reset one timeout later
constexpr int kBoot1Periods = 20;
constexpr int kBoot2Periods = 50;
constexpr std::uint32_t kWrapMs = 4294967u;  // 2^32 us = 4294967.296 ms

void print(const Line& l) noexcept { semihosting::write(l.c_str()); }

// The outputs the board would drive (here only recorded): what the NMI handler leaves behind.
volatile float g_brake_angle_out = 0.0f;
volatile float g_em1_out = 0.0f;
volatile float g_em2_out = 0.0f;
float g_safe_brake_angle = 0.0f;
SysTickClock* g_clock = nullptr;

Measurements<float> healthy(Tick now) noexcept {
  Measurements<float> m;
  m.time = now;
  m.encoder_stamp = now;
  m.force = 686.7f;  // 70 kg hanging [N]
  m.force_stamp = now;
  return m;
}

bool is_safe(const Command<float>& c, const Command<float>& safe) noexcept {
  return c.em1_mode == Em1Mode::kVelocity && c.em1_velocity == 0.0f && c.em2_torque == 0.0f &&
         c.brake_angle == safe.brake_angle;
}

void drive(const Command<float>& c) noexcept {
  g_brake_angle_out = c.brake_angle;
  g_em1_out = c.em1_velocity;
  g_em2_out = c.em2_torque;
}
}  // namespace

[[noreturn]] void fatal(FatalCause cause, std::uint32_t detail) noexcept {
  Line l;
  l << "FATAL cause " << static_cast<int>(cause) << " detail " << detail << "\n";
  print(l);
  semihosting::exit(100 + static_cast<int>(cause));
}

}  // namespace dualmotor::fw

extern "C" void SysTick_Handler() noexcept { dualmotor::fw::SysTickClock::on_tick(); }

// The watchdog's early warning: the safe outputs, counted in the boot record; no feed.
extern "C" void NMI_Handler() noexcept {
  namespace fw = dualmotor::fw;
  fw::g_brake_angle_out = fw::g_safe_brake_angle;
  fw::g_em1_out = 0.0f;
  fw::g_em2_out = 0.0f;
  fw::BootRecord& r = fw::boot_record(fw::kRecordAddr);
  r.nmi_count = r.nmi_count + 1u;
  r.nmi_us = fw::g_clock != nullptr ? fw::g_clock->raw_us() : 0u;
  r.seal();
  // The interrupt stays pending (not fed): returning lets the second expiry reset the MCU.
}

namespace dualmotor::fw {

int run() noexcept {
  SysTickClock clock;
  BootRecord& rec = boot_record(kRecordAddr);
  // Boot 2 starts the clock 60 ms before its 32-bit microsecond count wraps (71.6 min of
  // uptime): its 50 periods cross the wrap, which TickExtender must hide (case 25).
  const bool second = rec.valid() && rec.boots == 1u;
  clock.start(kCoreHz, second ? kWrapMs - 60u : 0u);
  g_clock = &clock;
  cm4::enable_irq();
  if (reinterpret_cast<std::uintptr_t>(_ebss) >= kRecordAddr) {
    semihosting::write("wdt: FAIL: .bss overlaps the boot record\n");
    semihosting::exit(1);
  }
  const bool watchdog_reset = rec.valid() && rec.armed == 1u;
  if (!rec.valid()) rec.reset();
  rec.boots = rec.boots + 1u;
  rec.seal();

  const auto cfg = LiftConfig<float>::prototype();
  LiftController<float> ctl(cfg);
  const Command<float> safe = safe_command_for(cfg);
  g_safe_brake_angle = safe.brake_angle;
  const float dt = to_seconds<float>(kPeriod);
  CmsdkWatchdog wdt;

  if (rec.boots == 1u) {
    rec.armed = 1u;
    rec.seal();
    wdt.start(kWatchdogUs, kCoreHz);
    Tick next = clock.now();
    for (int k = 0; k < kBoot1Periods; ++k) {
      OperatorInput<float> op;
      if (k == 5) op.request = Request::kUp;  // moving when it hangs
      drive(ctl.step(healthy(clock.now()), op, dt));
      wdt.feed();
      rec.hang_us = clock.raw_us();  // the last feed
      next += kPeriod;
      clock.sleep_until(next);
    }
    rec.seal();
    {
      Line l;
      l << "wdt: boot 1: " << kBoot1Periods << " periods fed (mode "
        << static_cast<int>(ctl.status().mode) << "), main loop hangs now\n";
      print(l);
    }
    // The hang: interrupts still run, nobody feeds. A reset must come within two timeouts.
    const Tick t_hang = clock.now();
    while (clock.now() - t_hang < Tick(10) * kWatchdogUs) {
    }
    semihosting::write("wdt: FAIL: no watchdog reset within 10 timeouts\n");
    semihosting::exit(2);
  }

  if (rec.boots != 2u) {
    semihosting::write("wdt: FAIL: more than one reset (reset loop)\n");
    semihosting::exit(3);
  }
  bool ok = true;
  {
    Line l;
    l << "wdt: boot 2: watchdog reset " << (watchdog_reset ? "detected" : "NOT detected")
      << ", NMIs " << rec.nmi_count << ", last feed -> NMI " << (rec.nmi_us - rec.hang_us)
      << " us (timeout " << kWatchdogUs << " us)\n";
    print(l);
  }
  ok = ok && watchdog_reset && rec.nmi_count == 1u;
  // The NMI one timeout after the last feed (to the clock's resolution, 1 period's margin).
  ok = ok && rec.nmi_us - rec.hang_us >= kWatchdogUs - 1000u &&
       rec.nmi_us - rec.hang_us <= kWatchdogUs + 1000u;
  // Boot into the safe state: the reset is reported as a loop overrun and latched.
  wdt.start(kWatchdogUs, kCoreHz);
  Tick next = clock.now();
  const std::uint32_t raw0 = clock.raw_us();
  Tick last = next, max_step = 0, min_step = kPeriod;
  int unsafe = 0, not_fault = 0;
  for (int k = 0; k < kBoot2Periods; ++k) {
    const Tick now = clock.now();
    if (k > 0) {
      max_step = now - last > max_step ? now - last : max_step;
      min_step = now - last < min_step ? now - last : min_step;
    }
    last = now;
    Measurements<float> m = healthy(now);
    if (k == 0) m.faults |= kFaultOverrun;
    const Command<float> c = ctl.step(m, OperatorInput<float>{}, dt);
    drive(c);
    unsafe += is_safe(c, safe) ? 0 : 1;
    not_fault += ctl.status().mode == Mode::kFault ? 0 : 1;
    wdt.feed();
    next += kPeriod;
    clock.sleep_until(next);
  }
  const SafetyFault f = ctl.status().fault;
  const std::uint32_t raw1 = clock.raw_us();
  const Tick elapsed = clock.now();
  {
    Line l;
    l << "wdt: boot 2: 32-bit us clock " << raw0 << " -> " << raw1
      << " (wrapped: " << (raw1 < raw0 ? "yes" : "no") << "), Tick 0 -> " << elapsed
      << " us, period steps " << min_step << ".." << max_step << " us\n";
    print(l);
  }
  // Across the wrap: the Tick runs on (no 71.6 min jump, never backwards), periods stay 4 ms.
  ok = ok && raw1 < raw0 && elapsed >= Tick(kBoot2Periods) * kPeriod &&
       elapsed < Tick(kBoot2Periods + 2) * kPeriod && min_step >= kPeriod - 50 &&
       max_step <= kPeriod + 50;
  // Only the operator leaves Fault (the cause, a one-period overrun, is gone).
  OperatorInput<float> reset;
  reset.request = Request::kReset;
  drive(ctl.step(healthy(clock.now()), reset, dt));
  const Mode after_reset = ctl.status().mode;
  {
    Line l;
    l << "wdt: boot 2: " << kBoot2Periods << " periods: not in Fault " << not_fault
      << ", unsafe commands " << unsafe << ", cause " << static_cast<int>(f.cause) << " value ";
    l << static_cast<std::uint64_t>(static_cast<std::uint32_t>(f.value))
      << "; after an operator reset: mode " << static_cast<int>(after_reset) << "\n";
    print(l);
  }
  ok = ok && unsafe == 0 && not_fault == 0 && f.cause == FaultCause::kDeviceFault &&
       static_cast<std::uint32_t>(f.value) == kFaultOverrun && after_reset != Mode::kFault &&
       after_reset != Mode::kAssistance;
  rec.armed = 0u;  // orderly stop
  rec.magic = 0u;
  semihosting::write(ok ? "wdt: PASS\n" : "wdt: FAIL\n");
  semihosting::exit(ok ? 0 : 1);
}

}  // namespace dualmotor::fw

int main() { return dualmotor::fw::run(); }
