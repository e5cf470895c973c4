# SPDX-License-Identifier: MIT
"""The examples run in fast mode and write their figures, on the prototype and on
robots/alt_333_16.json (--robot)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = {
    "complete_trial.py": "trial.png",
    "compare_controllers.py": "controllers.png",
    "identify_friction.py": "friction_fit.png",
    "fall_sweep.py": "fall_sweep.png",
}


@pytest.mark.parametrize("robot", [None, "alt_333_16"])
@pytest.mark.parametrize("script, figure", sorted(EXAMPLES.items()))
def test_example_runs_fast(script, figure, robot, tmp_path):
    env = dict(os.environ, DUALMOTOR_FAST="1", MPLBACKEND="Agg")
    import dualmotor

    pkg = str(Path(dualmotor.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([pkg, env.get("PYTHONPATH", "")])
    args = ["--out", str(tmp_path)]
    if robot:  # the same example on another robot file (--robot; default: the prototype)
        args += ["--robot", str(ROOT / "robots" / (robot + ".json"))]
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / script)] + args,
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    out = tmp_path / figure
    assert out.is_file() and out.stat().st_size > 10000, p.stdout
