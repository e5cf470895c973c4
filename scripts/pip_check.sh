#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The offline pip path: a fresh venv on Debian's Python with system site packages (numpy,
# pybind11, setuptools from apt), `pip install --no-build-isolation .`, then import and a smoke
# test outside the source tree.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv=$(mktemp -d)
trap 'rm -rf "$venv"' EXIT
/usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install --no-build-isolation --no-index -q "$root"
cd "$venv"
"$venv/bin/python" - <<'PY'
import dualmotor as dm
c = dm.capabilities(dm.prototype_params())
assert abs(c.hf_max_force / 9.80665 - 318) < 0.5, c
print(f"pip-check: dualmotor {dm.__version__} imported from {dm.__file__}")
PY
