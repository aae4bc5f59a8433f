"""PX4 flight modes, MAVLink command results and landed states as enums."""

from __future__ import annotations

import enum

from pymavlink.dialects.v20 import common as mavlink


class FlightMode(enum.Enum):
    """A PX4 mode; value = (main mode, sub mode) of PX4's ``px4_custom_mode.h``.

    pymavlink has these numbers only in ``mavutil`` (``PX4_CUSTOM_MAIN_MODE_*``,
    ``PX4_CUSTOM_SUB_MODE_*``), whose import loads a second dialect and sets an environment
    variable; they are written out here and a test checks them against ``mavutil``'s.
    """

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
    def main_mode(self) -> int:
        """PX4's main mode number."""
        return self.value[0]

    @property
    def sub_mode(self) -> int:
        """PX4's sub mode number (AUTO modes; 0 for the others)."""
        return self.value[1]

    @property
    def custom_mode(self) -> int:
        """HEARTBEAT ``custom_mode``: main mode in byte 2, sub mode in byte 3."""
        main, sub = self.value
        return (main << 16) | (sub << 24)

    @property
    def px4_name(self) -> str:
        """PX4's display name (``OFFBOARD``, ``AUTO.LAND``, ...)."""
        return self.name.replace("AUTO_", "AUTO.")

    @property
    def nav_state(self) -> int:
        """PX4's ``vehicle_status.nav_state`` flying this mode; bit ``1 << nav_state`` is its
        ``navigation_mode_group_t`` in the health events (-1: AUTO.READY, which has none)."""
        return _NAV_STATE.get(self, -1)

    @classmethod
    def from_main_sub(cls, main: int, sub: int) -> FlightMode | None:
        """The mode of a (main, sub) pair; AUTO with sub 0 is MISSION as in PX4; None if unknown."""
        auto = cls.AUTO_MISSION.main_mode
        if main == auto and sub == 0:
            sub = cls.AUTO_MISSION.sub_mode
        if main != auto:
            sub = 0
        return _MODE_OF_MAIN_SUB.get((main, sub))


_MODE_OF_MAIN_SUB = {mode.value: mode for mode in FlightMode}
# vehicle_status NAVIGATION_STATE_* (msg/VehicleStatus.msg).
_NAV_STATE = {
    FlightMode.MANUAL: 0,
    FlightMode.ALTCTL: 1,
    FlightMode.POSCTL: 2,
    FlightMode.AUTO_MISSION: 3,
    FlightMode.AUTO_LOITER: 4,
    FlightMode.AUTO_RTL: 5,
    FlightMode.OFFBOARD: 14,
    FlightMode.STABILIZED: 15,
    FlightMode.AUTO_TAKEOFF: 17,
    FlightMode.AUTO_LAND: 18,
}


class CommandResult(enum.IntEnum):
    """MAV_RESULT values."""

    ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
    TEMPORARILY_REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    DENIED = mavlink.MAV_RESULT_DENIED
    UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED
    FAILED = mavlink.MAV_RESULT_FAILED


class LandedState(enum.IntEnum):
    """MAV_LANDED_STATE values."""

    UNDEFINED = mavlink.MAV_LANDED_STATE_UNDEFINED
    ON_GROUND = mavlink.MAV_LANDED_STATE_ON_GROUND
    IN_AIR = mavlink.MAV_LANDED_STATE_IN_AIR
    TAKEOFF = mavlink.MAV_LANDED_STATE_TAKEOFF
    LANDING = mavlink.MAV_LANDED_STATE_LANDING
