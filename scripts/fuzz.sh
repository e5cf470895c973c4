#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `make fuzz` / `make fuzz-smoke`: builds the libFuzzer harnesses of tests/fuzz with clang
# (ASan + UBSan) in build/fuzz and runs each, one after another, for FUZZ_SECONDS.
#   FUZZ_SECONDS=n    seconds per harness (default 180; make fuzz-smoke uses 15)
#   FUZZ_RUNS=n       stop each harness after n executions instead (0 = use FUZZ_SECONDS)
#   FUZZ_HARNESSES=.. space-separated subset (default: all)
#   FUZZ_BUILD=dir    build directory (default build/fuzz)
#   CXX_FUZZ=...      the clang++ to use (default clang++-14, else clang++)
#   JOBS=n            build jobs (default 2)
# The committed seeds (tests/fuzz/corpus/<harness>/) are read, never written: each run keeps
# its new inputs in $FUZZ_BUILD/corpus/<harness>/. A crash leaves crash-* / leak-* / timeout-*
# in $FUZZ_BUILD/artifacts/ and fails the script. Figures per harness: $FUZZ_BUILD/logs/.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${FUZZ_BUILD:-build/fuzz}
seconds=${FUZZ_SECONDS:-180}
runs=${FUZZ_RUNS:-0}
all="fuzz_scenario_json fuzz_robot_json fuzz_odrive_reply fuzz_frame_decoder fuzz_lift_step"
harnesses=${FUZZ_HARNESSES:-$all}

cxx=${CXX_FUZZ:-}
if [[ -z $cxx ]]; then
  for c in clang++-14 clang++; do
    if command -v "$c" >/dev/null; then cxx=$c; break; fi
  done
fi
if [[ -z $cxx ]]; then
  echo "fuzz: clang++ not found (Debian: apt-get install clang-14)" >&2
  exit 1
fi
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  "${launcher[@]}" -DDUALMOTOR_FUZZ=ON -DDUALMOTOR_WERROR=ON -DDUALMOTOR_BUILD_TESTS=OFF \
  -DDUALMOTOR_BUILD_EXAMPLES=OFF -DDUALMOTOR_BUILD_CLI=OFF -DDUALMOTOR_BUILD_BENCHMARKS=OFF \
  -DDUALMOTOR_BUILD_PYTHON=OFF -DDUALMOTOR_BUILD_DOCS=OFF >/dev/null
cmake --build "$build" -j "${JOBS:-2}" --target fuzz_all

mkdir -p "$build/artifacts" "$build/logs"
status=0
for h in $harnesses; do
  seeds=tests/fuzz/corpus/$h
  work=$build/corpus/$h
  mkdir -p "$work"
  args=(-max_len=4096 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
        -artifact_prefix="$build/artifacts/$h-")
  if [[ -f tests/fuzz/$h.dict ]]; then args+=(-dict="tests/fuzz/$h.dict"); fi
  if [[ $runs != 0 ]]; then args+=(-runs="$runs"); else args+=(-max_total_time="$seconds"); fi
  log=$build/logs/$h.log
  if [[ $runs != 0 ]]; then what="$runs runs"; else what="$seconds s"; fi
  echo "fuzz: $h ($what) ..."
  if "$build/tests/fuzz/$h" "${args[@]}" "$work" "$seeds" >"$log" 2>&1; then
    grep -E '^stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb)' \
      "$log" | tr '\n' ' '
    grep -E '^#[0-9]+.*(DONE|cov:)' "$log" | tail -1 | sed 's/^/  /'
    echo
  else
    status=1
    echo "fuzz: $h FAILED (log: $log; inputs: $build/artifacts/$h-*)" >&2
    grep -E 'fuzz invariant|ERROR: |SUMMARY:|runtime error' "$log" | head -5 >&2 || true
  fi
done
exit $status
