#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Issue 10's step cost like for like: instructions per LiftController<float>::step per mode for
#   BASE   an older tree (e.g. a worktree of bc01d98, before the mode-block refactor),
#   now    this tree,
#   strip  a copy of this tree without the per-period functions that issues 13 and 14 added
#          (bench/strip_new_checks.py: the refactored step doing what BASE's step did),
# on the M4F (the firmware `bench` image traced in QEMU, bench/m4f_trace.py) and on x86-64
# (callgrind, bench/step_callgrind.sh), the same harness for all three. Deterministic counts,
# not timings. Usage: bench/like_for_like.sh BASE_TREE   (about 10 minutes on 2 cores)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
base=$(cd "${1:?usage: bench/like_for_like.sh BASE_TREE}" && pwd)
PY=${PYTHON:-/usr/bin/python3}
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
mkdir -p "$d/strip"
(cd "$here" && cp -r include firmware "$d/strip/")
"$PY" "$here/bench/strip_new_checks.py" "$d/strip" >&2

m4f() {  # TREE NAME: mean instructions per mode, "mode mean" lines
  local tree=$1 name=$2
  cmake -S "$tree/firmware" -B "$d/fw-$name" \
    -DCMAKE_TOOLCHAIN_FILE="$tree/firmware/cmake/arm-none-eabi.cmake" >/dev/null
  cmake --build "$d/fw-$name" --target bench >/dev/null
  mkfifo "$d/q-$name"
  "$PY" "$here/bench/m4f_trace.py" "$d/q-$name" >"$d/m4f-$name.txt" &
  local pid=$!
  QEMU_TIMEOUT=900 "$here/firmware/tools/run-qemu.sh" "$d/fw-$name/bench.elf" /dev/null \
    -d exec,nochain,in_asm -D "$d/q-$name" >/dev/null
  wait "$pid"
}
for t in "base:$base" "now:$here" "strip:$d/strip"; do
  name=${t%%:*} tree=${t#*:}
  echo "== $name: M4F trace" >&2
  m4f "$tree" "$name"
  echo "== $name: x86 callgrind" >&2
  bash "$here/bench/step_callgrind.sh" "$tree" >"$d/x86-$name.txt"
done
"$PY" - "$d" <<'PY'
import sys
d = sys.argv[1]
def read(path):
    out = {}
    for line in open(path):
        f = line.split()
        if len(f) >= 2 and f[0] in ('Transfer', 'Assistance', 'FallArrest', 'FallRecovery', 'Fault', 'all'):
            out[f[0]] = float(f[2] if len(f) >= 4 else f[1])
    return out
for target in ('m4f', 'x86'):
    r = {n: read(f'{d}/{target}-{n}.txt') for n in ('base', 'now', 'strip')}
    print(f'\n{target}: mean instructions per step')
    print('| mode | base | now | now/base | now without issue 13/14 functions | ratio to base |')
    print('| --- | ---: | ---: | ---: | ---: | ---: |')
    for m in ('Transfer', 'Assistance', 'FallArrest', 'FallRecovery', 'Fault', 'all'):
        b, n, s = r['base'][m], r['now'][m], r['strip'][m]
        print(f'| {m} | {b:.0f} | {n:.0f} | {n / b:.2f} | {s:.0f} | {s / b:.2f} |')
PY
