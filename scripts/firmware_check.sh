#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# ELF checks of a firmware image: no double-precision soft-float helpers, no heap, no C++
# exception/RTTI runtime, no printf family; then flash/RAM use.
# Usage: scripts/firmware_check.sh [--report-only] IMAGE.elf...
#   --report-only (or FIRMWARE_CHECK_REPORT_ONLY=1): list offending symbols, exit 0 anyway.
set -euo pipefail
report_only=${FIRMWARE_CHECK_REPORT_ONLY:-0}
if [[ "${1:-}" == "--report-only" ]]; then report_only=1; shift; fi
[[ $# -ge 1 ]] || { echo "usage: $0 [--report-only] IMAGE.elf..." >&2; exit 2; }
NM=${NM:-arm-none-eabi-nm}
SIZE=${SIZE:-arm-none-eabi-size}
# Forbidden symbol names (defined or undefined), as extended regular expressions.
forbidden='^(__aeabi_d[a-z0-9_]*|__aeabi_[a-z0-9]*2d|malloc|free|calloc|realloc|_malloc_r|_free_r|_sbrk|_sbrk_r|__cxa_[a-z_]*|_Unwind_[A-Za-z_]*|__gxx_personality_v0|(v|s|sn|vsn|f|vf|as|vas|d|i|si|sni|fi)?printf|_(v|s|sn|vsn|f|vf)?printf_r|_svfprintf_r|_vfiprintf_r)$'
status=0
for elf in "$@"; do
  echo "== $elf"
  bad=$("$NM" "$elf" | awk '{print $NF}' | grep -E "$forbidden" | sort -u || true)
  if [[ -n "$bad" ]]; then
    echo "forbidden symbols:"
    echo "$bad" | sed 's/^/  /'
    if [[ "$report_only" == 1 ]]; then
      echo "(report only: not failing)"
    else
      status=1
    fi
  else
    echo "symbols: ok (no double helpers, heap, exception runtime or printf)"
  fi
  # Flash = .isr_vector + .text + .ARM.* + .init_array + .data (load image); RAM = .data + .bss
  # + .stack (arm-none-eabi-size -A lists the sections).
  "$SIZE" -A "$elf" | awk '
    $1 ~ /^\.(isr_vector|text|ARM\.extab|ARM\.exidx|init_array)$/ { flash += $2 }
    $1 == ".data" { flash += $2; ram += $2 }
    $1 == ".bss" { ram += $2; bss = $2 }
    $1 == ".stack" { ram += $2; stack = $2 }
    END { printf "flash %d bytes; RAM %d bytes (.data + .bss %d, stack %d)\n", flash, ram, ram - stack, stack }'
done
exit $status
