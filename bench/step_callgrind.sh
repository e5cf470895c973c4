#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Instructions per LiftController<float>::step per mode on x86-64 (callgrind), bench scenario.
# Usage: bench/step_callgrind.sh [TREE]   (TREE: a source tree, default this one; e.g. a
# worktree of an older commit, measured with this harness). g++ -O2, float.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
tree=$(cd "${1:-$here}" && pwd)
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
g++ -std=c++17 -O2 -DNDEBUG -fno-exceptions -fno-rtti -I"$tree/include" \
  -I"$tree/firmware/apps/bench" -isystem /usr/include/eigen3 "$here/bench/step_callgrind.cpp" \
  -o "$d/step_callgrind"
(cd "$d" && valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$d/cg.out" \
  ./step_callgrind 2>/dev/null)
/usr/bin/python3 - "$d" <<'PY'
import glob, re, sys
d = sys.argv[1]
steps = {'Transfer': 350, 'Assistance': 788, 'FallArrest': 427, 'FallRecovery': 773,
         'Transfer2': 312, 'Fault': 150}
tot = {}
for f in glob.glob(d + '/cg.out*'):
    txt = open(f).read()
    m = re.search(r'^desc: Trigger: Client Request: (\S+)', txt, re.M)
    s = re.search(r'^summary: (\d+)', txt, re.M) or re.search(r'^totals: (\d+)', txt, re.M)
    if m and s:
        tot[m.group(1)] = int(s.group(1))
res = {'Transfer': (tot['Transfer'] + tot['Transfer2']) / 662}
for k in ['Assistance', 'FallArrest', 'FallRecovery', 'Fault']:
    res[k] = tot[k] / steps[k]
res['all'] = sum(tot.values()) / 2800
for k, v in res.items():
    print(f'{k} {v:.1f}')
PY
