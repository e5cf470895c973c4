#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# make demo: the complete trial on the simulated prototype (CSV log + summary) and its
# paper-style figure build/demo/trial.png.
set -euo pipefail
build=${1:-build/dev}
out=${2:-build/demo}
"$build/src/dualmotor" trial --out "$out"
PYTHONPATH="$build/python" MPLBACKEND=Agg /usr/bin/python3 -m dualmotor.plotting \
  "$out/trial.csv" "$out/trial.png" "Complete trial (simulated prototype)"
