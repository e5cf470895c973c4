# SPDX-License-Identifier: MIT
"""Reading the simulator's CSV logs (``dualmotor trial --out DIR`` writes ``DIR/trial.csv``)."""
from __future__ import annotations

import numpy as np

__all__ = ["load_log", "MODE_NAMES"]

#: Names of the lift controller's modes, indexed by the ``mode`` column.
MODE_NAMES = ("Transfer", "Assistance", "FallArrest", "FallRecovery", "Fault")


def load_log(path) -> np.ndarray:
    """Load a recorder CSV log as a numpy structured array.

    Parameters
    ----------
    path : str or os.PathLike
        CSV file with a header line of column names (``time``, ``mode``, ``x0`` [m], ``v0``
        [m/s], ``w1``/``w2`` [rad/s], ``em1_speed``/``em2_speed`` [m/s], ``force_measured`` [N],
        ``brake_angle`` [rad], ... see docs/cli.md).

    Returns
    -------
    numpy.ndarray
        One record per control period; fields named after the columns, all float64.
    """
    with open(path, "r", encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} values per row but {len(header)} column names")
    out = np.empty(data.shape[0], dtype=[(name, "f8") for name in header])
    for i, name in enumerate(header):
        out[name] = data[:, i]
    return out
