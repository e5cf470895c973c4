#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `make coverage`: builds the project with --coverage (gcc, -O0) in build/coverage, runs the
# default test suite (ctest without the "stress" label) and reports the line and branch coverage
# of include/dualmotor and src with gcovr (installed from Debian when missing):
#   build/coverage/coverage.html (+ per-file pages), coverage.txt (lines), branches.txt,
#   safety.txt (branches of the safety monitor, the FSM and the fall arrest).
#   JOBS=n  build and test jobs (default 2)
# ccache is used when installed (its hits keep a rebuild of an unchanged tree to seconds); each
# phase's wall time is printed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build/coverage
jobs=${JOBS:-2}
start=$SECONDS
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi

if ! command -v gcovr >/dev/null; then
  echo "coverage: installing gcovr"
  sudo=()
  if [[ $(id -u) -ne 0 ]]; then sudo=(sudo); fi
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends gcovr
fi

bash scripts/setup.sh
# Debug (assertions on) without -g: gcov needs no debug information, and leaving it out saves
# a good part of each compile and link.
# -fprofile-update=atomic: the campaign and the runners step simulations on several threads, and
# plain counter increments then race (gcov printed "taken -1" for some branches, which gcovr 5.2
# refuses to parse).
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG= \
  -DCMAKE_CXX_FLAGS="--coverage -fprofile-update=atomic -O0 -fno-inline" \
  -DCMAKE_EXE_LINKER_FLAGS=--coverage \
  -DCMAKE_SHARED_LINKER_FLAGS=--coverage -DDUALMOTOR_BUILD_PYTHON=ON \
  -DDUALMOTOR_BUILD_BENCHMARKS=OFF -DDUALMOTOR_BUILD_DOCS=OFF -DPython_EXECUTABLE=/usr/bin/python3 \
  "${launcher[@]}" >/dev/null
# Everything the default suite runs; not the compile-only checks (dualmotor_core_noexcept, the
# -fno-exceptions build of the core) or the C++ examples, which no test executes.
mapfile -t targets < <(ninja -C "$build" -t targets | grep -v '^cmake_object_order' |
  grep -v / | cut -d: -f1 | grep -Ev '^(all|test|install|list_install_components|edit_cache)$' |
  grep -Ev '^(rebuild_cache|build.ninja|clean|help|dualmotor_core_noexcept|example_.*)$')
cmake --build "$build" -j "$jobs" --target "${targets[@]}"
built=$SECONDS
find "$build" -name '*.gcda' -delete
# The default suite (as `make test`); a failing test is reported but the report is still made.
ctest --test-dir "$build" -j "$jobs" -LE stress --output-on-failure >"$build/ctest.log" 2>&1 ||
  echo "coverage: some tests failed (see $build/ctest.log); the report covers the run as it was"
tail -3 "$build/ctest.log"
tested=$SECONDS

# --gcov-ignore-parse-errors: a counter line gcovr cannot parse is skipped (and reported on
# stderr) instead of aborting the whole report.
common=(-r . "$build" --filter 'include/dualmotor/' --filter 'src/'
        --exclude-unreachable-branches --exclude-throw-branches --gcov-ignore-parse-errors)
gcovr "${common[@]}" --html-details "$build/coverage.html" --txt "$build/coverage.txt" \
  --print-summary | tail -3
gcovr "${common[@]}" --branches --txt "$build/branches.txt" >/dev/null
safety=(-r . "$build" --exclude-unreachable-branches --exclude-throw-branches --gcov-ignore-parse-errors
        --filter 'include/dualmotor/control/(safety|fsm|fall|arrest_planner|lift_controller|lift_modes)\.hpp')
gcovr "${safety[@]}" --branches --txt "$build/safety.txt" >/dev/null
echo "coverage: $build/coverage.html, $build/coverage.txt, $build/branches.txt"
echo "branches of the safety monitor, the FSM and the fall arrest ($build/safety.txt):"
cat "$build/safety.txt"
echo "coverage: wall time build $((built - start)) s, tests $((tested - built)) s," \
  "report $((SECONDS - tested)) s"
