"""PX4 modes commanded by name: MAV_CMD_DO_SET_MODE as MAVSDK sends it (``system_impl.cpp``).

p1 is the base mode with MAV_MODE_FLAG_CUSTOM_MODE_ENABLED (and SAFETY_ARMED while armed, so that
the command does not ask to disarm), p2 PX4's main mode, p3 its sub mode (:mod:`.px4`). The mode
counts once the heartbeat shows it: :class:`~annpd_cli.link.mode_change.ModeChange`.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from . import px4
from .commands import Commands, PendingCommand
from .telemetry import VehicleStatus


class Modes:
    """DO_SET_MODE by mode name through ``commands``; ``status`` says whether the vehicle is armed."""

    def __init__(self, commands: Commands, status: VehicleStatus) -> None:
        self._commands = commands
        self._status = status

    def send(self, name: str, before_next_setpoint: bool = False) -> PendingCommand:
        """Command PX4 mode ``name`` (``"OFFBOARD"``, ``"AUTO.LAND"``, ...) without waiting: the
        pending MAV_CMD_DO_SET_MODE (``before_next_setpoint``: see :meth:`Commands.send`).

        Raises:
            KeyError: not a PX4 mode name.
        """
        main, sub = px4.mode_ids(name)
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self._status.armed else 0
        )
        return self._commands.send(
            mavlink.MAV_CMD_DO_SET_MODE, base, main, sub, before_next_setpoint=before_next_setpoint
        )
