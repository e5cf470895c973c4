# SPDX-License-Identifier: MIT
"""dualmotor: control library for dual-motor actuators (ceiling patient lift).

SI units everywhere; x0 positive up; motor speeds and torques positive when they lift.
The classes come from the C++ core (``dualmotor._dualmotor``): parameters, every control block,
the lift controller, the simulator, scenarios, identification and the paper's experiments.
Pure-Python helpers: :mod:`dualmotor.plotting` (paper-style figures, matplotlib),
:mod:`dualmotor.logs` (CSV logs as numpy structured arrays) and :mod:`dualmotor.reports`
(tables, structured arrays from run logs).

Quick start::

    import dualmotor as dm
    log = dm.run_scenario(dm.builtin_scenario("complete_trial"))   # dict of numpy arrays
    dm.plotting.plot_trial(log, "trial.png")
"""
from ._dualmotor import *  # noqa: F401,F403
from ._dualmotor import __version__  # noqa: F401
from . import logs, reports  # noqa: F401


def __getattr__(name):
    # dualmotor.plotting is imported on first use: matplotlib stays optional, and
    # `python -m dualmotor.plotting` does not find the module already imported.
    if name == "plotting":
        import importlib

        return importlib.import_module(".plotting", __name__)
    raise AttributeError(f"module 'dualmotor' has no attribute {name!r}")
