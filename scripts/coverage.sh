#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `make coverage`: builds the project with --coverage (gcc, -O0) in build/coverage, runs the
# default test suite (ctest without the "stress" label) and reports the line and branch coverage
# of include/dualmotor and src with gcovr (installed from Debian when missing):
#   build/coverage/coverage.html (+ per-file pages), coverage.txt (lines), branches.txt,
#   safety.txt (branches of the safety monitor, the FSM and the fall arrest).
#   JOBS=n  build and test jobs (default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
build=build/coverage
jobs=${JOBS:-2}

if ! command -v gcovr >/dev/null; then
  echo "coverage: installing gcovr"
  sudo=()
  if [[ $(id -u) -ne 0 ]]; then sudo=(sudo); fi
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends gcovr
fi

bash scripts/setup.sh
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS="--coverage -O0 -fno-inline" -DCMAKE_EXE_LINKER_FLAGS=--coverage \
  -DCMAKE_SHARED_LINKER_FLAGS=--coverage -DDUALMOTOR_BUILD_PYTHON=ON \
  -DDUALMOTOR_BUILD_BENCHMARKS=OFF -DDUALMOTOR_BUILD_DOCS=OFF -DPython_EXECUTABLE=/usr/bin/python3 \
  >/dev/null
cmake --build "$build" -j "$jobs"
find "$build" -name '*.gcda' -delete
# The default suite (as `make test`); a failing test is reported but the report is still made.
ctest --test-dir "$build" -j "$jobs" -LE stress --output-on-failure >"$build/ctest.log" 2>&1 ||
  echo "coverage: some tests failed (see $build/ctest.log); the report covers the run as it was"
tail -3 "$build/ctest.log"

common=(-r . "$build" --filter 'include/dualmotor/' --filter 'src/'
        --exclude-unreachable-branches --exclude-throw-branches)
gcovr "${common[@]}" --html-details "$build/coverage.html" --txt "$build/coverage.txt" \
  --print-summary | tail -3
gcovr "${common[@]}" --branches --txt "$build/branches.txt" >/dev/null
safety=(-r . "$build" --exclude-unreachable-branches --exclude-throw-branches
        --filter 'include/dualmotor/control/(safety|fsm|fall|arrest_planner|lift_controller|lift_modes)\.hpp')
gcovr "${safety[@]}" --branches --txt "$build/safety.txt" >/dev/null
echo "coverage: $build/coverage.html, $build/coverage.txt, $build/branches.txt"
echo "branches of the safety monitor, the FSM and the fall arrest ($build/safety.txt):"
cat "$build/safety.txt"
