#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# make bench: Release build, every benchmark with JSON output under build/release/bench/json.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
out=build/release/bench/json
mkdir -p "$out"
for b in build/release/bench/bench_*; do
  [ -x "$b" ] || continue
  name=$(basename "$b")
  echo "== $name" >&2
  "$b" --benchmark_out="$out/$name.json" --benchmark_out_format=json \
       --benchmark_repetitions="${DUALMOTOR_BENCH_REPS:-3}" --benchmark_report_aggregates_only=true
done
echo "bench: JSON written to $out" >&2
