"""PX4 flight modes, MAVLink command results and landed states as enums."""

from __future__ import annotations

import enum


class FlightMode(enum.Enum):
    """A PX4 mode; value = (main mode, sub mode) of ``px4_custom_mode.h``."""

    MANUAL = (1, 0)
    ALTCTL = (2, 0)
    POSCTL = (3, 0)
    OFFBOARD = (6, 0)
    STABILIZED = (7, 0)
    AUTO_READY = (4, 1)
    AUTO_TAKEOFF = (4, 2)
    AUTO_LOITER = (4, 3)
    AUTO_MISSION = (4, 4)
    AUTO_RTL = (4, 5)
    AUTO_LAND = (4, 6)

    @property
    def custom_mode(self) -> int:
        """HEARTBEAT ``custom_mode``: main mode in byte 2, sub mode in byte 3."""
        main, sub = self.value
        return (main << 16) | (sub << 24)

    @property
    def px4_name(self) -> str:
        """PX4's display name (``OFFBOARD``, ``AUTO.LAND``, ...)."""
        return self.name.replace("AUTO_", "AUTO.")

    @classmethod
    def from_main_sub(cls, main: int, sub: int) -> "FlightMode | None":
        """The mode of a (main, sub) pair; AUTO with sub 0 is MISSION as in PX4; None if unknown."""
        if main == 4 and sub == 0:
            sub = 4
        if main != 4:
            sub = 0
        for mode in cls:
            if mode.value == (main, sub):
                return mode
        return None


class CommandResult(enum.IntEnum):
    """MAV_RESULT values."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4


class LandedState(enum.IntEnum):
    """MAV_LANDED_STATE values."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4
