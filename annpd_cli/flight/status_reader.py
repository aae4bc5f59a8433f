"""What the vehicle says of its state, read once per state sample: its heartbeat and its land detector.

The link keeps the vehicle's status as it arrives (:class:`~annpd_cli.link.VehicleStatus`); the
reader turns it into what the flight loop uses: the mode and armed state, and whether the land
detector says ON_GROUND. What the vehicle says of its motors (PX4's verdict, its motor outputs,
its ESC telemetry) the failure monitor beside it reads (``flight/detection/``).
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from ..link.telemetry import VehicleStatus, landed_state_name

DEFAULT_MOTORS = 6  # the vehicle's motors when it does not say (the Y6)


class StatusReader:
    """Reads ``status`` (the link's, updated as messages arrive) for one flight."""

    def __init__(self, status: VehicleStatus) -> None:
        self.status = status

    @property
    def on_ground(self) -> bool:
        """The vehicle's land detector says ON_GROUND (EXTENDED_SYS_STATE)."""
        return self.status.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND

    @property
    def landed_state_name(self) -> str:
        """The land detector's state in words (``ON_GROUND``, ``IN_AIR``, ...)."""
        return landed_state_name(self.status.landed_state)
