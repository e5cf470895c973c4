#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# make results: runs the paper's experiments on the simulated prototype with the CLI and
# generates docs/results.md and docs/figures/*.png from their --json/CSV output.
set -euo pipefail
build=${1:-build/dev}
cli="$build/src/dualmotor"
work=build/results
mkdir -p "$work/trial" "$work/fall" docs/figures
export DUALMOTOR_PROGRESS=0
echo "results: identify" >&2
"$cli" identify --json > "$work/identify.json"
echo "results: fidelity (8 participants x 6 controllers)" >&2
"$cli" fidelity --json > "$work/fidelity.json"
echo "results: fall table" >&2
"$cli" fall --json --out "$work/fall" > "$work/fall.json"
echo "results: complete trial" >&2
"$cli" trial --json --out "$work/trial" > "$work/trial.json"
"$cli" trial --scenario transfer_272kg --json > "$work/transfer_272kg.json"
PYTHONPATH="$build/python:bindings/python" MPLBACKEND=Agg /usr/bin/python3 scripts/results.py "$work" docs
echo "results: wrote docs/results.md and docs/figures/" >&2
