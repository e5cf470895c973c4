# SPDX-License-Identifier: MIT
"""dualmotor: control library for dual-motor actuators (ceiling patient lift).

SI units everywhere; x0 positive up; motor speeds and torques positive when they lift.
The classes come from the C++ core (``dualmotor._dualmotor``); plotting and log helpers are
pure Python.
"""
from ._dualmotor import *  # noqa: F401,F403
from ._dualmotor import __version__  # noqa: F401
