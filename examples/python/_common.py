# SPDX-License-Identifier: MIT
"""Shared command-line handling of the Python examples: --fast / DUALMOTOR_FAST=1, --out DIR,
--robot FILE (a robot description file, docs/robots.md; default: the built-in prototype,
identical to robots/prototype.json)."""
from __future__ import annotations

import argparse
import os
import tempfile


def parse_args(description: str) -> argparse.Namespace:
    """Parse ``--fast``, ``--out`` and ``--robot``; the output directory is created (default: a
    temp dir) and ``args.robot`` is the loaded dualmotor.Robot."""
    import dualmotor as dm

    p = argparse.ArgumentParser(description=description)
    p.add_argument("--robot", default=None, metavar="FILE",
                   help="robot description file, e.g. robots/alt_333_16.json (default: the "
                        "built-in prototype, as robots/prototype.json)")
    p.add_argument("--fast", action="store_true",
                   help="short run (also set by the environment variable DUALMOTOR_FAST=1)")
    p.add_argument("--out", default=None, help="directory for figures and logs (default: temp)")
    args = p.parse_args()
    try:
        args.robot = dm.load_robot(args.robot) if args.robot else dm.prototype_robot()
    except ValueError as e:  # names the file and the JSON path
        p.error(str(e))
    args.fast = args.fast or os.environ.get("DUALMOTOR_FAST", "") not in ("", "0")
    if args.out is None:
        args.out = tempfile.mkdtemp(prefix="dualmotor-")
    os.makedirs(args.out, exist_ok=True)
    return args


def plant(robot, scenario):
    """The robot's simulated plant (its file's ``sim`` section) with the scenario's noise seed,
    as the CLI runs it; a copy (the robot is not changed)."""
    import dualmotor as dm

    sim = dm.SimConfig.from_dict(robot.sim.to_dict())
    sim.seed = scenario.sim.seed
    return sim


def pyplot():
    """matplotlib.pyplot with a non-interactive backend unless one was chosen."""
    import matplotlib

    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
