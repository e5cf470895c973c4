// SPDX-License-Identifier: MIT
#include "board.hpp"

namespace dualmotor::fw::stm32 {

Board* g_board = nullptr;

namespace {
bool wait_set(std::uintptr_t addr, std::uint32_t mask, std::uint32_t want) noexcept {
  for (std::uint32_t i = 0; i < 2000000u; ++i) {  // > 10 ms at 16 MHz HSI
    if ((reg(addr) & mask) == want) return true;
  }
  return false;
}
}  // namespace

bool clock_init() noexcept {
  const std::uintptr_t r = base::kRcc;
  reg(r + rcc::kApb1Enr) |= rcc::kApb1Pwr;
  reg(base::kPwr) |= 1u << 14;  // PWR_CR.VOS = 1: scale 1, needed above 144 MHz
  reg(r + rcc::kCr) |= rcc::kHseOn;
  if (!wait_set(r + rcc::kCr, rcc::kHseRdy, rcc::kHseRdy)) return false;
  // PLLM = 8 (1 MHz VCO input), PLLN = 336 (336 MHz VCO), PLLP = 2 (00), PLLQ = 7 (48 MHz USB),
  // source HSE.
  reg(r + rcc::kPllCfgr) = 8u | (336u << 6) | (0u << 16) | (1u << 22) | (7u << 24);
  reg(r + rcc::kCr) |= rcc::kPllOn;
  if (!wait_set(r + rcc::kCr, rcc::kPllRdy, rcc::kPllRdy)) return false;
  // Flash: 5 wait states at 168 MHz and 3.3 V, prefetch, instruction and data caches.
  reg(base::kFlash) = 5u | (1u << 8) | (1u << 9) | (1u << 10);
  if (!wait_set(base::kFlash, 0x7u, 5u)) return false;
  // AHB /1, APB1 /4 (101), APB2 /2 (100), then switch SYSCLK to the PLL (SW = 10).
  reg(r + rcc::kCfgr) = (0u << 4) | (0x5u << 10) | (0x4u << 13);
  reg(r + rcc::kCfgr) |= 0x2u;
  return wait_set(r + rcc::kCfgr, 0xCu, 0x8u);
}

}  // namespace dualmotor::fw::stm32
