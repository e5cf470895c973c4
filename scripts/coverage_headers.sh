#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A quick stand-in for `make coverage` on a busy machine: the branch coverage of the header-only
# safety monitor, FSM and fall arrest from the test binaries that need no compiled library
# (each compiled with --coverage -O0 directly, no CMake), in build/coverage/headers/.
#   JOBS=n  parallel compiles (default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out=build/coverage/headers
tests=(test_fsm test_fall test_arrest_planner test_lift_controller test_robustness test_lift_model
       test_config_ranges test_fall_detection test_brake test_coverage_gaps test_coverage_safety
       test_coverage_lift)
mkdir -p "$out" "$out/generated/dualmotor"
command -v gcovr >/dev/null || { echo "coverage: gcovr missing (make coverage installs it)" >&2; exit 1; }
version=$(head -1 VERSION)
sed "s/@PROJECT_VERSION@/$version/g; s/@[A-Za-z_]*@/0/g" cmake/version.hpp.in \
  >"$out/generated/dualmotor/version.hpp"
find "$out" -name '*.gcda' -delete
cxx=(g++ -std=c++17 -O0 -g --coverage -I"$root/include" -I"$root/tests" -I"$root/$out/generated"
     -isystem /usr/include/eigen3)
"${cxx[@]}" -c tests/support/catch_main.cpp -o "$out/catch_main.o"
"${cxx[@]}" -c tests/support/alloc_counter.cpp -o "$out/alloc_counter.o"
printf '%s\n' "${tests[@]}" | xargs -P "${JOBS:-2}" -I{} \
  "${cxx[@]}" tests/{}.cpp "$out/catch_main.o" "$out/alloc_counter.o" -o "$out/{}"
for t in "${tests[@]}"; do
  "$out/$t" >"$out/$t.log" 2>&1 || echo "coverage: $t failed (see $out/$t.log)"
done
filter='include/dualmotor/control/(safety|fsm|fall|arrest_planner|lift_controller|lift_modes)\.hpp'
common=(-r . "$out" --exclude-unreachable-branches --exclude-throw-branches --filter "$filter")
gcovr "${common[@]}" --txt "$out/lines.txt"
gcovr "${common[@]}" --branches --txt "$out/branches.txt"
cat "$out/lines.txt" "$out/branches.txt"
