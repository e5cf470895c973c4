// SPDX-License-Identifier: MIT
// Vector table of the mps2-an386 images: system exceptions and 32 external interrupts (UART0 RX,
// IRQ 0, to Uart0Rx_Handler, which an image may define; all others to Default_Handler).
#include "vectors.hpp"

extern "C" {
/// UART0 receive interrupt (IRQ 0): Default_Handler unless the image defines it.
__attribute__((weak)) void Uart0Rx_Handler() noexcept { Default_Handler(); }

/// The vector table (placed at 0x0 by the linker script).
__attribute__((section(".isr_vector"), used))
const dualmotor::fw::Vector dualmotor_fw_vectors[dualmotor::fw::kSystemVectors + 32] = {
    DUALMOTOR_FW_SYSTEM_VECTORS,
    Uart0Rx_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler};
}
