/* SPDX-License-Identifier: MIT */
/* STM32F405/407 (xG): 1 MiB flash, 128 KiB SRAM1+SRAM2 (the 64 KiB CCM RAM is not used). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
STACK_SIZE = 0x2000;
INCLUDE sections.ld
