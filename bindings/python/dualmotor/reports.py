# SPDX-License-Identifier: MIT
"""Pretty reports and array helpers for experiment results (pure Python).

- :func:`as_structured` turns a run's log (``dict`` of 1-D arrays, as returned by
  :func:`dualmotor.run_scenario` or :meth:`dualmotor.ScenarioRunner.log`) into a numpy
  structured array, the same layout as :func:`dualmotor.logs.load_log` gives for a CSV log.
- :func:`fidelity_table`, :func:`fall_table` and :func:`trial_summary` format the results of
  :func:`dualmotor.run_fidelity`, :func:`dualmotor.run_fall_table` and :func:`dualmotor.run_trial`
  as plain-text tables next to the paper's numbers; the ``print_*`` variants print them.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping

import numpy as np

__all__ = [
    "as_structured",
    "split_by_speed",
    "fidelity_table",
    "fall_table",
    "trial_summary",
    "print_fidelity_table",
    "print_fall_table",
    "print_trial_summary",
    "MODE_NAMES",
]

#: Names of the lift controller's modes, indexed by the ``mode`` column.
MODE_NAMES = ("Transfer", "Assistance", "FallArrest", "FallRecovery", "Fault")

_LABELS = {
    "OPEN_LOOP": "a) current",
    "FRICTION_COMP": "b) friction comp.",
    "FRICTION_COMP_OFFSET": "c) friction comp. + EM1",
    "PID": "d) PID",
    "DOB": "e) DOB",
    "FRICTION_OFFSET_DOB": "b+c+e combined",
}


def as_structured(log: Mapping[str, np.ndarray]) -> np.ndarray:
    """Convert a log given as a mapping of equal-length 1-D arrays into a structured array.

    Parameters
    ----------
    log : mapping of str to array_like
        Columns by name (e.g. the dict returned by :func:`dualmotor.run_scenario`).

    Returns
    -------
    numpy.ndarray
        One float64 field per column, in the mapping's order.

    Raises
    ------
    ValueError
        When the columns are not one-dimensional or differ in length.
    """
    if isinstance(log, np.ndarray) and log.dtype.names is not None:
        return log
    names = list(log.keys())
    cols = [np.asarray(log[n], dtype=float) for n in names]
    if not cols:
        return np.empty(0, dtype=[])
    n = cols[0].shape[0]
    for name, c in zip(names, cols):
        if c.ndim != 1 or c.shape[0] != n:
            raise ValueError(f"column {name!r} has shape {c.shape}, expected ({n},)")
    out = np.empty(n, dtype=[(name, "f8") for name in names])
    for name, c in zip(names, cols):
        out[name] = c
    return out


def split_by_speed(log, split: float = 0.3, mode: int = 1):
    """Mean absolute force error of a log split at an output speed (the paper's 0.3 m/s).

    Parameters
    ----------
    log : mapping or structured array
        Needs ``mode``, ``v0`` [m/s], ``force_measured`` and ``force_desired`` [N].
    split : float
        Speed threshold [m/s]: ``|v0| >= split`` counts as standing/sitting.
    mode : int
        Only rows in this mode count (1 = Assistance).

    Returns
    -------
    tuple of float
        ``(mae_fast, mae_slow)`` [N]; NaN when a part has no samples.
    """
    m = np.asarray(log["mode"]) == mode
    v = np.abs(np.asarray(log["v0"], dtype=float))
    err = np.abs(np.asarray(log["force_measured"], dtype=float) -
                 np.asarray(log["force_desired"], dtype=float))
    fast = m & (v >= split)
    slow = m & (v < split)
    mae_fast = float(err[fast].mean()) if fast.any() else math.nan
    mae_slow = float(err[slow].mean()) if slow.any() else math.nan
    return mae_fast, mae_slow


def _label(algorithm) -> str:
    name = getattr(algorithm, "name", str(algorithm))
    return _LABELS.get(name, name)


def _num(x, fmt="{:.1f}") -> str:
    try:
        if x is None or (isinstance(x, float) and math.isnan(x)):
            return "-"
    except TypeError:
        return str(x)
    return fmt.format(x)


def fidelity_table(rows: Iterable) -> str:
    """Format fidelity rows (:class:`dualmotor.FidelityRow`) as the paper's force table.

    Columns: controller, simulated standing/sitting and walking mean absolute error [N]
    (mean +- sd over participants), and the paper's values.
    """
    lines = [
        f"{'controller':<26}{'stand/sit sim [N]':>20}{'paper':>8}{'walking sim [N]':>20}"
        f"{'paper':>8}",
        "-" * 82,
    ]
    for r in rows:
        fast = f"{r.fast:.1f} +- {r.fast_sd:.1f}"
        slow = f"{r.slow:.1f} +- {r.slow_sd:.1f}"
        lines.append(f"{_label(r.algorithm):<26}{fast:>20}{_num(r.paper_fast):>8}{slow:>20}"
                     f"{_num(r.paper_slow):>8}")
    return "\n".join(lines)


def fall_table(rows: Iterable) -> str:
    """Format fall rows (:class:`dualmotor.FallRow`) as the paper's fall table.

    For each mass and test: theory (a [m/s^2], x [m], F [N]), simulation and the paper's
    measurement side by side.
    """
    head = (f"{'mass':>5} {'test':<9}| {'theory a   x     F':<20}| {'sim a   x     F':<20}"
            f"| {'paper a   x     F':<20}")
    lines = [head, "-" * len(head)]
    for r in rows:
        th = f"{r.theory_a:4.1f} {r.theory_x:5.2f} {r.theory_F:6.0f}"
        sm = f"{r.a:4.1f} {r.x:5.2f} {r.F:6.0f}"
        pp = f"{_num(r.paper_a)} {_num(r.paper_x, '{:.2f}')} {_num(r.paper_F, '{:.0f}')}"
        lines.append(f"{r.mass:5.0f} {r.test:<9}| {th:<20}| {sm:<20}| {pp:<20}")
    return "\n".join(lines)


def trial_summary(result) -> str:
    """Format a :class:`dualmotor.TrialResult` (force error, fall arrest, time per mode)."""
    a, f = result.assistance, result.fall
    lines = [
        f"scenario {result.scenario}: {result.mass:.0f} kg, {_label(result.algorithm)}, "
        f"{result.duration:.1f} s simulated in {result.wall_time:.2f} s",
        "time in mode: " + ", ".join(
            f"{name} {t:.2f} s" for name, t in zip(MODE_NAMES, result.mode_time) if t > 0),
    ]
    if a.samples > 0:
        lines.append(f"assistance: MAE {a.mae:.1f} N (standing/sitting {_num(a.mae_fast)} N, "
                     f"walking {_num(a.mae_slow)} N), RMS {a.rms:.1f} N, max {a.max_abs:.0f} N "
                     f"at {a.force_desired:.0f} N unloading")
    if f.detected:
        lines.append(f"fall: detected at {f.detect_speed:.2f} m/s, stopped in {f.distance:.3f} m "
                     f"(a = {f.mean_decel:.2f} m/s^2, F = {f.mean_force:.0f} N, peak "
                     f"{f.peak_force:.0f} N), recovered={f.recovered} "
                     f"(height error {f.recovery_error * 1000:.1f} mm)")
    if result.refusals:
        lines.append(f"refused requests: {result.refusals} (last: {result.last_refusal})")
    if result.fault:
        lines.append(f"FAULT: {result.fault_message}")
    return "\n".join(lines)


def print_fidelity_table(rows, file=None) -> None:
    """Print :func:`fidelity_table`."""
    print(fidelity_table(rows), file=file)


def print_fall_table(rows, file=None) -> None:
    """Print :func:`fall_table`."""
    print(fall_table(rows), file=file)


def print_trial_summary(result, file=None) -> None:
    """Print :func:`trial_summary`."""
    print(trial_summary(result), file=file)
