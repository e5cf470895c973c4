// SPDX-License-Identifier: MIT
// Vector table of the mps2-an386 images: system exceptions and 32 external interrupts (all to
// Default_Handler: the UART is polled).
#include "vectors.hpp"

extern "C" {
/// The vector table (placed at 0x0 by the linker script).
__attribute__((section(".isr_vector"), used))
const dualmotor::fw::Vector dualmotor_fw_vectors[dualmotor::fw::kSystemVectors + 32] = {
    DUALMOTOR_FW_SYSTEM_VECTORS,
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
    Default_Handler,
    Default_Handler};
}
