#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs dualmotor into a temporary prefix and builds a separate project against it with
# find_package(dualmotor 0.1 REQUIRED), then runs it.
set -euo pipefail
build=${1:-build/dev}
prefix=$(mktemp -d)
work=$(mktemp -d)
trap 'rm -rf "$prefix" "$work"' EXIT
cmake --install "$build" --prefix "$prefix" >/dev/null
cmake -S examples/consumer -B "$work" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work" >/dev/null
"$work/consumer"
echo "install-check: find_package(dualmotor) from $prefix works"
