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
# Fall-safety campaign (issue #14), reduced size: on Dask (a LocalCluster here) when
# python3-distributed is installed, else the C++ CLI on all cores; same records either way.
echo "results: fall-safety campaign (reduced)" >&2
rm -rf "$work/campaign"
if PYTHONPATH="$build/python" /usr/bin/python3 -c "import distributed" 2>/dev/null; then
  PYTHONPATH="$build/python" /usr/bin/python3 -c "
import json, sys
from dualmotor import campaign
spec = campaign.CampaignSpec(samples=400, normal_samples=200, chunk=50, seed=14)
info = campaign.run(spec, sys.argv[1], progress=False)
info['driver'] = 'Dask distributed (LocalCluster, %d workers)' % info['workers']
info['runs_per_second'] = info['runs_computed'] / info['wall_time']
json.dump(info, open(sys.argv[2], 'w'))
" "$work/campaign" "$work/campaign.json"
else
  "$cli" campaign --samples 400 --normal-samples 200 --chunk 50 --seed 14 --quiet --json \
    --out "$work/campaign" | /usr/bin/python3 -c "
import json, sys
d = json.load(sys.stdin)
d['driver'] = 'the dualmotor campaign CLI (%d threads)' % d['threads']
d['workers'] = d['threads']
json.dump(d, open(sys.argv[1], 'w'))
" "$work/campaign.json"
fi
PYTHONPATH="$build/python:bindings/python" MPLBACKEND=Agg /usr/bin/python3 scripts/results.py "$work" docs
echo "results: wrote docs/results.md and docs/figures/" >&2
