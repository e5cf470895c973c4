# SPDX-License-Identifier: MIT
"""Shared command-line handling of the Python examples: --fast / DUALMOTOR_FAST=1, --out DIR."""
from __future__ import annotations

import argparse
import os
import tempfile


def parse_args(description: str) -> argparse.Namespace:
    """Parse ``--fast`` and ``--out``; the output directory is created (default: a temp dir)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--fast", action="store_true",
                   help="short run (also set by the environment variable DUALMOTOR_FAST=1)")
    p.add_argument("--out", default=None, help="directory for figures and logs (default: temp)")
    args = p.parse_args()
    args.fast = args.fast or os.environ.get("DUALMOTOR_FAST", "") not in ("", "0")
    if args.out is None:
        args.out = tempfile.mkdtemp(prefix="dualmotor-")
    os.makedirs(args.out, exist_ok=True)
    return args


def pyplot():
    """matplotlib.pyplot with a non-interactive backend unless one was chosen."""
    import matplotlib

    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
