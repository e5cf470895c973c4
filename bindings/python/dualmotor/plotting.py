# SPDX-License-Identifier: MIT
"""Paper-style figures of a simulated trial (pure Python: numpy + matplotlib).

``python -m dualmotor.plotting LOG.csv OUT.png`` draws the complete-trial figure (paper Fig.
"fulltrial"): strap force, the speed contributions of EM1 and EM2 (``r w1/R1``, ``r w2/R2``),
the brake servo angle, the output and body positions, and the controller mode.
"""
from __future__ import annotations

import sys

import numpy as np

__all__ = ["plot_trial", "main"]

_MODES = ("Transfer", "Assistance", "FallArrest", "FallRecovery", "Fault")
_MODE_COLOURS = ("#dddddd", "#cfe8ff", "#ffd6cc", "#fff2b3", "#ff9999")


def _col(log, name):
    try:
        return np.asarray(log[name], dtype=float)
    except (KeyError, ValueError, IndexError):
        return None


def plot_trial(log, path, title=None):
    """Draw the paper-style trial figure into ``path`` (PNG).

    Parameters
    ----------
    log : mapping or numpy structured array
        Columns by name: ``time`` [s], ``mode``, ``force_measured``/``force_true`` [N],
        ``force_desired`` [N] (optional), ``em1_speed``, ``em2_speed``, ``v0`` [m/s],
        ``brake_angle``/``brake_angle_cmd`` [rad], ``x0``, ``patient_y`` [m].
    path : str or os.PathLike
        Output file.
    title : str, optional
        Figure title.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = _col(log, "time")
    mode = _col(log, "mode")
    fig, ax = plt.subplots(5, 1, figsize=(10, 11), sharex=True,
                           gridspec_kw={"height_ratios": [3, 3, 2, 2, 1]})
    # Mode bands behind every panel.
    if mode is not None and len(t) > 1:
        edges = np.flatnonzero(np.diff(mode) != 0) + 1
        starts = np.concatenate(([0], edges))
        ends = np.concatenate((edges, [len(t) - 1]))
        for a in ax[:4]:
            for s, e in zip(starts, ends):
                m = int(mode[s])
                if 0 <= m < len(_MODE_COLOURS):
                    a.axvspan(t[s], t[e], color=_MODE_COLOURS[m], alpha=0.5, lw=0)
    ax[0].plot(t, _col(log, "force_measured"), lw=0.8, label="load cell")
    ft = _col(log, "force_true")
    if ft is not None:
        ax[0].plot(t, ft, lw=0.8, alpha=0.7, label="true tension")
    fd = _col(log, "force_desired")
    if fd is not None:
        ax[0].plot(t, np.where(mode == 1, fd, np.nan), "k--", lw=1, label="unloading set-point")
    ax[0].set_ylabel("strap force [N]")
    ax[0].legend(loc="upper left", fontsize=8)
    ax[1].plot(t, _col(log, "v0"), "k", lw=1, label="output v0")
    ax[1].plot(t, _col(log, "em1_speed"), lw=1, label="EM1 r w1/R1")
    ax[1].plot(t, _col(log, "em2_speed"), lw=1, label="EM2 r w2/R2")
    ax[1].set_ylabel("speed [m/s]")
    ax[1].legend(loc="upper left", fontsize=8)
    ax[2].plot(t, _col(log, "brake_angle"), lw=1, label="servo angle")
    cmd = _col(log, "brake_angle_cmd")
    if cmd is not None:
        ax[2].plot(t, cmd, "--", lw=0.8, label="command")
    ax[2].set_ylabel("brake servo [rad]")
    ax[2].legend(loc="upper left", fontsize=8)
    ax[3].plot(t, _col(log, "x0"), lw=1, label="strap x0")
    py = _col(log, "patient_y")
    if py is not None:
        ax[3].plot(t, py, lw=1, label="body centre of mass")
    ax[3].set_ylabel("position [m]")
    ax[3].legend(loc="upper left", fontsize=8)
    if mode is not None:
        ax[4].step(t, mode, where="post", color="k", lw=1)
    ax[4].set_yticks(range(len(_MODES)))
    ax[4].set_yticklabels(_MODES, fontsize=7)
    ax[4].set_ylabel("mode")
    ax[4].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    """Command line: ``python -m dualmotor.plotting LOG.csv OUT.png [TITLE]``."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) < 2:
        print("usage: python -m dualmotor.plotting LOG.csv OUT.png [TITLE]", file=sys.stderr)
        return 2
    from .logs import load_log

    plot_trial(load_log(argv[0]), argv[1], argv[2] if len(argv) > 2 else None)
    print(f"wrote {argv[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
