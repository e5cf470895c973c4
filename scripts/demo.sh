#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# make demo: the prototype's capabilities (the complete simulated trial once the simulator lands).
set -euo pipefail
build=${1:-build/dev}
"$build/src/dualmotor" capabilities
