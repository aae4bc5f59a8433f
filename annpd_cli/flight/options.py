"""What ``annpd fly`` is asked to do, and where it says and asks things: the flight's option types.

Both ``flight/fly.py`` (which opens the log and the link) and ``flight/session.py`` (the flight
over the link) take them; they live here so that neither imports the other for them.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..mission import Mission
from .landing import FALLBACK_AFTER_S

if TYPE_CHECKING:
    from ..plugin.declaration import ControllerInfo

Say = Callable[[str], None]
"""Where one-line progress messages go."""
Confirm = Callable[[str], bool]
"""Asks a yes/no question before arming a real vehicle."""


@dataclass
class FlyOptions:
    """Everything ``annpd fly`` was asked to do (see ``annpd fly --help`` for each option)."""

    mission: Mission
    mission_path: Path
    controller: ControllerInfo
    """The controller flown (``plugin.registry.find_controller``)."""
    connect: str | None = None
    speed: str = "1"
    instance: int | None = None
    seed: int | None = None
    log_dir: Path = Path("logs")
    yes: bool = False
    signing_key: bytes | None = None
    require_signing: bool = False
    gains: Any = None
    """The flown controller's gains, an instance of its ``gains`` class (None: its defaults); gains
    that are PX4 parameters (PID_FCU's) are set on the built-in vehicle."""
    command_line: list[str] = field(default_factory=lambda: list(sys.argv))
    #: Mission seconds after the plan's end without touchdown before AUTO.LAND (flight/landing.py).
    landing_fallback_after_s: float = FALLBACK_AFTER_S
    #: Further ``python -m sim`` arguments for the built-in vehicle, after the mission's (e.g.
    #: ``["--param", "MPC_THR_HOVER=0.2"]``, docs/contracts.md §2); ignored with ``connect``.
    vehicle_args: list[str] = field(default_factory=list)
    #: ``--set-params``: on a real vehicle, set the autopilot parameters that differ (and restore them).
    set_params: bool = False
