// SPDX-License-Identifier: MIT
// Vector table of the STM32F405/407 image: system exceptions and the 82 external interrupts;
// USART1 (37) and USART2 (38) feed their ring buffers, the rest go to Default_Handler.
#include <cstddef>

#include "board.hpp"
#include "vectors.hpp"

extern "C" {
/// USART1 interrupt: host link receive.
void USART1_IRQHandler() noexcept {
  if (dualmotor::fw::stm32::g_board != nullptr) dualmotor::fw::stm32::g_board->host.on_irq();
}
/// USART2 interrupt: ODrive receive.
void USART2_IRQHandler() noexcept {
  if (dualmotor::fw::stm32::g_board != nullptr) dualmotor::fw::stm32::g_board->odrive.on_irq();
}
}

namespace {
using dualmotor::fw::Vector;
constexpr std::size_t kN = dualmotor::fw::kSystemVectors + dualmotor::fw::stm32::irq::kCount;
}  // namespace

extern "C" {
#define D Default_Handler
/// The vector table (placed at 0x08000000 by the linker script).
__attribute__((section(".isr_vector"), used))
const Vector dualmotor_fw_vectors[kN] = {DUALMOTOR_FW_SYSTEM_VECTORS,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,  // IRQ 0-19
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,  // IRQ 20-36
                                         USART1_IRQHandler,
                                         USART2_IRQHandler,  // IRQ 37, 38
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,  // IRQ 39-58
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,
                                         D,  // IRQ 59-78
                                         D,
                                         D,
                                         D};  // IRQ 79-81
#undef D
}
