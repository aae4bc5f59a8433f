"""The built-in vehicle: a Y6 coaxial hexacopter that flies and talks like PX4 SITL.

Run it with ``python -m sim`` (or ``annpd sim``). Physics, environment and autopilot are pure and
seeded; only :mod:`sim.mavlink` does I/O. The install compiles the core with mypyc (``setup.py``);
``sim._compiled``, written by that build, records whether it did and makes an edited source win
over its stale compiled module. ``SOURCE_REASON`` says why the Python source runs ("" when the
compiled core does); the vehicle's "listening" line and ``python -m sim --version`` report it.
"""

import importlib
import importlib.util

if importlib.util.find_spec("sim._compiled") is not None:
    _build = importlib.import_module("sim._compiled")
    _build.install()
    SOURCE_REASON: str = _build.source_reason
else:
    SOURCE_REASON = "no build record (not installed with pip install)"
