#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A quick stand-in for `make coverage` on a busy machine: the line and branch coverage of the
# header-only safety monitor, FSM and fall arrest from the test binaries that need no compiled
# library (each compiled with --coverage -O0 directly, no CMake), in build/coverage/headers/.
# It measures a commit, not the working tree: the sources are a `git archive` of REV (default
# HEAD) in build/coverage/headers/src, so every binary sees the same headers while others edit
# (gcovr cannot merge binaries built from different versions of a header) and the figures name
# the commit measured.
#   JOBS=n  parallel compiles (default 2)
#   REV=rev the commit to measure (default HEAD)
set -euo pipefail
cd "$(dirname "$0")/.."
out=build/coverage/headers
rev=$(git rev-parse --short "${REV:-HEAD}")
tests=(test_fsm test_fall test_arrest_planner test_lift_controller test_robustness test_lift_model
       test_config_ranges test_fall_detection test_brake test_coverage_gaps test_coverage_safety
       test_coverage_lift)
command -v gcovr >/dev/null || { echo "coverage: gcovr missing (make coverage installs it)" >&2; exit 1; }
rm -rf "$out"
mkdir -p "$out/src" "$out/generated/dualmotor"
git archive "$rev" include tests cmake VERSION docs/fsm.mmd | tar -x -C "$out/src"
root=$PWD/$out/src
version=$(head -1 "$root/VERSION")
sed "s/@PROJECT_VERSION@/$version/g; s/@[A-Za-z_]*@/0/g" "$root/cmake/version.hpp.in" \
  >"$out/generated/dualmotor/version.hpp"
gen=$PWD/$out/generated
cxx=(g++ -std=c++17 -O0 -g --coverage -I"$root/include" -I"$root/tests" -I"$gen"
     -isystem /usr/include/eigen3 -DDUALMOTOR_SOURCE_DIR="\"$root\"")
"${cxx[@]}" -c "$root/tests/support/catch_main.cpp" -o "$out/catch_main.o"
"${cxx[@]}" -c "$root/tests/support/alloc_counter.cpp" -o "$out/alloc_counter.o"
printf '%s\n' "${tests[@]}" | xargs -P "${JOBS:-2}" -I{} \
  "${cxx[@]}" "$root/tests/{}.cpp" "$out/catch_main.o" "$out/alloc_counter.o" -o "$out/{}"
for t in "${tests[@]}"; do
  "$out/$t" >"$out/$t.log" 2>&1 || echo "coverage: $t failed (see $out/$t.log)"
done
filter="$root"/'include/dualmotor/control/(safety|fsm|fall|arrest_planner|lift_controller|lift_modes)\.hpp'
common=(-r "$root" "$out" --exclude-unreachable-branches --exclude-throw-branches
        --filter "$filter")
gcovr "${common[@]}" --txt "$out/lines.txt"
gcovr "${common[@]}" --branches --txt "$out/branches.txt"
gcovr "${common[@]}" --json "$out/coverage.json"
echo "coverage of $rev ($(git log -1 --format=%cd --date=iso "$rev")), ${#tests[@]} binaries:"
cat "$out/lines.txt" "$out/branches.txt"
