#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Runs a semihosting test image headless in QEMU mps2-an386 with deterministic instruction
# counting (-icount shift=0) and exits with the image's status (SYS_EXIT_EXTENDED).
# Usage: run-qemu.sh IMAGE.elf [UART0-OUTPUT-FILE [QEMU-ARGS...]]   (env QEMU, QEMU_TIMEOUT [s])
# (QEMU-ARGS: e.g. `-d exec,nochain,in_asm -D LOG` for bench/m4f_trace.py; UART0 to /dev/null.)
set -euo pipefail
elf=${1:?usage: run-qemu.sh IMAGE.elf [uart-output-file]}
serial=none
if [[ $# -ge 2 ]]; then serial="file:$2"; fi
extra=("${@:3}")
exec timeout "${QEMU_TIMEOUT:-100}" "${QEMU:-qemu-system-arm}" -M mps2-an386 -display none \
  -monitor none -serial "$serial" -icount shift=0 -chardev stdio,id=shc \
  -semihosting-config enable=on,target=native,chardev=shc -kernel "$elf" "${extra[@]}"
