// SPDX-License-Identifier: MIT
// Bench image (QEMU mps2-an386): runs LiftController<float> from the prototype configuration
// on the in-image scenario, counts instructions per step and per mode with SysTick (QEMU
// -icount shift=0: SysTick advances one tick per fixed number of instructions, calibrated
// below), checks the frame link on the target, prints the results through semihosting and
// exits with status 0 when the scenario went through the expected modes.
#include <array>
#include <cstdint>

#include "cmsdk_uart.hpp"
#include "cortex_m.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/link/frame.hpp"
#include "fault.hpp"
#include "scenario.hpp"
#include "semihosting.hpp"
#include "systick_clock.hpp"
#include "text.hpp"

namespace dualmotor::fw {

namespace {
constexpr std::uint32_t kCoreHz = 25000000;  // mps2-an386 processor clock
constexpr std::uintptr_t kUart0 = 0x40004000u;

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
}  // namespace

[[noreturn]] void fatal(FatalCause cause, std::uint32_t detail) noexcept {
  Line l;
  l << "FATAL cause " << static_cast<int>(cause) << " detail " << detail << "\n";
  print(l);
  semihosting::exit(100 + static_cast<int>(cause));
}

}  // namespace dualmotor::fw

extern "C" void SysTick_Handler() noexcept { dualmotor::fw::SysTickClock::on_tick(); }

namespace dualmotor::fw {

int run() noexcept {
  using dualmotor::fw::Line;
  namespace fw = dualmotor::fw;
  fw::SysTickClock clock;
  clock.start(fw::kCoreHz);
  fw::cm4::enable_irq();

  // Calibration: instructions per SysTick tick, and the cost of reading the counter.
  constexpr std::uint32_t kSpin = 500000;
  std::uint32_t s0 = 0;
  std::uint32_t s1 = 0;
  for (int rep = 0; rep < 3; ++rep) {
    s0 = clock.counts();
    spin(kSpin);
    s1 = clock.counts();
    Line l;
    l << "calibration " << rep << ": " << (s1 - s0) << " ticks\n";
    print(l);
  }
  const std::uint32_t t0 = clock.counts();
  const std::uint32_t t1 = clock.counts();
  const float instr_per_tick = 2.0F * static_cast<float>(kSpin) / static_cast<float>(s1 - s0);
  const std::uint32_t overhead = t1 - t0;
  {
    Line l;
    l << "bench: mps2-an386, SysTick " << (s1 - s0) << " ticks for " << 2u * kSpin
      << " instructions -> ";
    l.fixed(instr_per_tick, 2) << " instructions/tick; counter read " << overhead << " ticks\n";
    print(l);
  }

  fw::CmsdkUart uart(fw::kUart0, fw::kCoreHz, 115200, clock);
  const bool uart_ok = uart.open().ok();

  const auto cfg = dualmotor::LiftConfig<float>::prototype();
  dualmotor::LiftController<float> ctl(cfg);
  fw::bench::Scenario scenario;
  std::array<fw::ModeStats, dualmotor::kModeCount> stats{};
  std::array<bool, dualmotor::kModeCount> seen{};
  dualmotor::Command<float> cmd{};
  dualmotor::Mode mode = ctl.status().mode;
  const float dt = dualmotor::to_seconds<float>(fw::bench::kPeriod);

  dualmotor::link::FrameEncoder enc;
  dualmotor::link::FrameDecoder dec;
  std::uint32_t link_ticks = 0;
  std::uint32_t link_max = 0;
  std::uint32_t link_bad = 0;
  std::uint32_t uart_bytes = 0;

  for (int k = 0; k < fw::bench::kSteps; ++k) {
    dualmotor::Measurements<float> m;
    dualmotor::OperatorInput<float> op;
    scenario.next(k, cmd, mode, m, op);
    const std::uint32_t c0 = clock.counts();
    cmd = ctl.step(m, op, dt);
    const std::uint32_t c1 = clock.counts();
    const std::uint32_t ticks = c1 - c0 > overhead ? c1 - c0 - overhead : 0u;
    const dualmotor::Mode now = ctl.status().mode;
    if (op.request != dualmotor::Request::kNone) {
      Line l;
      l << "  step " << k << ": request " << static_cast<int>(op.request)
        << (ctl.status().request_accepted ? " accepted" : " refused, code ");
      if (!ctl.status().request_accepted) l << static_cast<int>(ctl.status().refusal.code);
      l << "\n";
      print(l);
    }
    if (now != mode) {
      Line l;
      l << "  step " << k << " t=";
      l.fixed(dualmotor::to_seconds<float>(m.time), 3)
          << " s: " << dualmotor::to_string(mode) << " -> " << dualmotor::to_string(now);
      if (now == dualmotor::Mode::kFault) {
        l << " (cause " << static_cast<int>(ctl.status().fault.cause) << ")";
      }
      l << "\n";
      print(l);
    }
    mode = now;
    const auto mi = static_cast<std::size_t>(mode);
    seen[mi] = true;
    stats[mi].steps++;
    stats[mi].sum += ticks;
    if (ticks > stats[mi].max) stats[mi].max = ticks;

    // The MCU -> host frame of this period: encode, send on UART0, decode it back.
    const dualmotor::LiftStatus<float>& st = ctl.status();
    dualmotor::link::ControlOutput out;
    out.command = cmd;
    out.status.mode = static_cast<std::uint8_t>(st.mode);
    out.status.fault_cause = static_cast<std::uint8_t>(st.fault.cause);
    out.status.fall_phase = static_cast<std::uint8_t>(st.fall_phase);
    out.status.saturation = st.saturation;
    out.status.flags =
        static_cast<std::uint8_t>((st.config_valid ? +dualmotor::link::kStatusConfigValid : 0) |
                                  (st.fault_present ? +dualmotor::link::kStatusFaultPresent : 0) |
                                  (st.mass_valid ? +dualmotor::link::kStatusMassValid : 0) |
                                  (st.engaging ? +dualmotor::link::kStatusEngaging : 0) |
                                  (st.request_accepted ? +dualmotor::link::kStatusAccepted : 0));
    std::array<std::uint8_t, dualmotor::link::kMaxFrameSize> buf{};
    const std::uint32_t l0 = clock.counts();
    const std::size_t n = enc.encode(out, buf.data(), buf.size());
    dualmotor::link::DecodeStatus last = dualmotor::link::DecodeStatus::kNeedMore;
    for (std::size_t i = 0; i < n; ++i) last = dec.feed(buf[i]);
    dualmotor::link::ControlOutput back;
    const bool same = last == dualmotor::link::DecodeStatus::kFrame &&
                      dualmotor::link::decode(dec.frame(), back) &&
                      back.status.mode == out.status.mode &&
                      back.command.em2_torque == out.command.em2_torque;
    const std::uint32_t l1 = clock.counts();
    const std::uint32_t lt = l1 - l0 > overhead ? l1 - l0 - overhead : 0u;
    link_ticks += lt;
    if (lt > link_max) link_max = lt;
    if (!same) ++link_bad;
    if (uart_ok) {
      std::size_t w = 0;
      (void)uart.write(buf.data(), n, clock.now() + 10000, &w);
      uart_bytes += static_cast<std::uint32_t>(w);
    }
  }

  print(Line() << "mode          steps  mean[instr]  max[instr]\n");
  std::uint64_t all_sum = 0;
  std::uint32_t all_steps = 0;
  std::uint32_t all_max = 0;
  for (int i = 0; i < dualmotor::kModeCount; ++i) {
    const fw::ModeStats& s = stats[static_cast<std::size_t>(i)];
    all_sum += s.sum;
    all_steps += s.steps;
    if (s.max > all_max) all_max = s.max;
    Line l;
    l << dualmotor::to_string(static_cast<dualmotor::Mode>(i)) << " " << s.steps << " ";
    if (s.steps > 0u) {
      l.fixed(instr_per_tick * static_cast<float>(s.sum) / static_cast<float>(s.steps), 0) << " ";
      l.fixed(instr_per_tick * static_cast<float>(s.max), 0);
    } else {
      l << "- -";
    }
    l << "\n";
    print(l);
  }
  {
    Line l;
    l << "all " << all_steps << " ";
    l.fixed(instr_per_tick * static_cast<float>(all_sum) / static_cast<float>(all_steps), 0) << " ";
    l.fixed(instr_per_tick * static_cast<float>(all_max), 0) << "\n";
    print(l);
  }
  {
    Line l;
    l << "link: encode+decode ControlOutput mean ";
    l.fixed(instr_per_tick * static_cast<float>(link_ticks) / static_cast<float>(fw::bench::kSteps),
            0)
        << " max ";
    l.fixed(instr_per_tick * static_cast<float>(link_max), 0)
        << " instr; mismatches " << link_bad << "; UART0 bytes " << uart_bytes << "\n";
    print(l);
  }
  const bool ok = seen[static_cast<std::size_t>(dualmotor::Mode::kTransfer)] &&
                  seen[static_cast<std::size_t>(dualmotor::Mode::kAssistance)] &&
                  seen[static_cast<std::size_t>(dualmotor::Mode::kFallArrest)] &&
                  seen[static_cast<std::size_t>(dualmotor::Mode::kFault)] && link_bad == 0u &&
                  uart_ok;
  print(Line() << (ok ? "bench: PASS\n" : "bench: FAIL (expected modes not reached)\n"));
  dualmotor::fw::semihosting::exit(ok ? 0 : 1);
}

}  // namespace dualmotor::fw

int main() { return dualmotor::fw::run(); }
