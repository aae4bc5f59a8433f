"""annpd: ANN-assisted PD position control for multirotors over MAVLink offboard.

The install compiles the control core with mypyc (``setup.py``); ``annpd_cli._compiled``, written
by that build, records whether it did and makes an edited source win over its stale compiled
module. ``SOURCE_REASON`` says why the Python source runs ("" when the compiled core does;
:mod:`annpd_cli.core` reports it).
"""

import importlib
import importlib.util

__version__ = "0.1.0"

if importlib.util.find_spec("annpd_cli._compiled") is not None:
    _build = importlib.import_module("annpd_cli._compiled")
    _build.install()
    SOURCE_REASON: str = _build.source_reason
    BUILD_ID: str = _build.BUILD_ID
else:
    SOURCE_REASON = "no build record (not installed with pip install)"
    BUILD_ID = ""
