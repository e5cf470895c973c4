/* SPDX-License-Identifier: MIT */
/* Reset handler for Cortex-M4F images: enable the FPU before any float instruction, copy .data
   from flash, zero .bss, run the C++ constructors (init array), call main, then stop. The vector
   table is in vectors.cpp; the symbols come from the board's linker script. */
    .syntax unified
    .thumb
    .text

    .section .text.Reset_Handler, "ax", %progbits
    .global Reset_Handler
    .type Reset_Handler, %function
    .thumb_func
Reset_Handler:
    /* CPACR (0xE000ED88): full access to CP10 and CP11 (bits 20-23). */
    ldr   r0, =0xE000ED88
    ldr   r1, [r0]
    orr   r1, r1, #(0xF << 20)
    str   r1, [r0]
    dsb
    isb
    /* .data: copy from its load address in flash. */
    ldr   r0, =_sdata
    ldr   r1, =_edata
    ldr   r2, =_sidata
1:  cmp   r0, r1
    bhs   2f
    ldr   r3, [r2], #4
    str   r3, [r0], #4
    b     1b
2:  /* .bss: zero. */
    ldr   r0, =_sbss
    ldr   r1, =_ebss
    movs  r3, #0
3:  cmp   r0, r1
    bhs   4f
    str   r3, [r0], #4
    b     3b
4:  /* Constructors. */
    ldr   r4, =__init_array_start
    ldr   r5, =__init_array_end
5:  cmp   r4, r5
    bhs   6f
    ldr   r3, [r4], #4
    blx   r3
    b     5b
6:  bl    main
    bl    dualmotor_fw_main_returned
7:  b     7b
    .size Reset_Handler, . - Reset_Handler
