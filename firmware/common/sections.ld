/* SPDX-License-Identifier: MIT */
/* Output sections shared by the board linker scripts (included after MEMORY { FLASH, RAM }).
   No heap: nothing may call malloc (the link has no _sbrk). Stack: the top STACK_SIZE of RAM. */
ENTRY(Reset_Handler)
STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 0x4000;
_estack = ORIGIN(RAM) + LENGTH(RAM);

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text : {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .init_array : {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data : {
    . = ALIGN(4);
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT> FLASH
  _sidata = LOADADDR(.data);

  .bss (NOLOAD) : {
    . = ALIGN(4);
    _sbss = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM AT> RAM

  .stack (NOLOAD) : {
    . = ALIGN(8);
    . = . + STACK_SIZE;
  } > RAM
  ASSERT(. <= _estack, "RAM overflow: .data + .bss + stack do not fit")

  /DISCARD/ : { *(.fini_array*) *(.comment) }
}
