#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# make bench: Release build of the benchmarks and the Python module, every Google Benchmark suite
# with JSON output under build/release/bench/json, callgrind instruction counts of the lift
# controller step (float and double), the Python comparison, then docs/performance.md.
#
# Environment: DUALMOTOR_BENCH_REPS (repetitions, default 5), DUALMOTOR_BENCH_CPU (core to pin
# to with taskset, default 1; "" = no pinning), DUALMOTOR_BENCH_NO_CALLGRIND=1 (skip the
# instruction counts), DUALMOTOR_BENCH_NO_PYTHON=1 (skip the Python comparison).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-/usr/bin/python3}
REPS=${DUALMOTOR_BENCH_REPS:-5}
CPU=${DUALMOTOR_BENCH_CPU-1}
out=build/release/bench/json
mkdir -p "$out"

cmake --preset release -DDUALMOTOR_BUILD_PYTHON=ON -DDUALMOTOR_BUILD_DOCS=OFF >/dev/null
targets=$(for f in bench/bench_*.cpp; do basename "$f" .cpp; done)
build_targets="$targets"
[ -z "${DUALMOTOR_BENCH_NO_PYTHON:-}" ] && build_targets="$build_targets dualmotor_python"
# shellcheck disable=SC2086
cmake --build --preset release -j "$(nproc)" --target $build_targets

pin=()
if [ -n "$CPU" ] && command -v taskset >/dev/null; then pin=(taskset -c "$CPU"); fi
uptime | sed 's/^/bench: load before: /' >&2
echo "load average before the runs: $(cut -d' ' -f1-3 /proc/loadavg)" >"$out/load.txt"
for name in $targets; do
  echo "== $name" >&2
  "${pin[@]}" "build/release/bench/$name" --benchmark_out="$out/$name.json" \
    --benchmark_out_format=json --benchmark_repetitions="$REPS" \
    --benchmark_report_aggregates_only=true
done

# Instructions per lift-controller step: callgrind over one replay pass of the 60 s trial
# (float, double: all modes) and over the most expensive mode alone (float: Assistance with
# the combined controller), counted inside the replay function only.
if [ -z "${DUALMOTOR_BENCH_NO_CALLGRIND:-}" ] && command -v valgrind >/dev/null; then
  for spec in "float:replay_pass<float>:BM_LiftStepReplay<float>" \
              "double:replay_pass<double>:BM_LiftStepReplay<double>" \
              "float_assist_combo:replay_range<float>:BM_LiftStepReplayAssistCombo<float>"; do
    IFS=: read -r tag fn filter <<<"$spec"
    echo "== callgrind: $filter" >&2
    valgrind --tool=callgrind --collect-atstart=no --toggle-collect="*$fn*" \
      --callgrind-out-file="$out/callgrind_$tag.out" build/release/bench/bench_latency \
      --benchmark_filter="$filter" --benchmark_min_time=0 \
      --benchmark_out="$out/callgrind_$tag.bench.json" --benchmark_out_format=json \
      >/dev/null 2>"$out/callgrind_$tag.log"
  done
fi

# The Python comparison: Pid, ForceController and one physics step, bindings vs pure Python,
# and the whole scenario through the bindings (one run: every ratio from the same process).
if [ -z "${DUALMOTOR_BENCH_NO_PYTHON:-}" ]; then
  echo "== python comparison" >&2
  PYTHONPATH=build/release/python "${pin[@]}" "$PY" bench/python/bench_python.py \
    --out "$out/python.json" --repeat "${DUALMOTOR_BENCH_PY_REPEAT:-5}"
fi
uptime | sed 's/^/bench: load after: /' >&2
echo "load average after the runs: $(cut -d' ' -f1-3 /proc/loadavg)" >>"$out/load.txt"

"$PY" scripts/perf_report.py --json "$out" --build build/release --out docs/performance.md
echo "bench: JSON in $out, report in docs/performance.md" >&2
