"""PX4's flight modes as they travel in HEARTBEAT.custom_mode (``src/modules/commander/px4_custom_mode.h``).

``custom_mode = main_mode << 16 | sub_mode << 24``; a mode is commanded with MAV_CMD_DO_SET_MODE
(p1 = base_mode with MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, p2 = main, p3 = sub), as MAVSDK does
(``system_impl.cpp`` ``make_command_px4_mode``).
"""

from __future__ import annotations

MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128

# (main, sub) -> name, the names QGroundControl and pymavlink's px4_map use.
_MODES: dict[tuple[int, int], str] = {
    (1, 0): "MANUAL",
    (2, 0): "ALTCTL",
    (3, 0): "POSCTL",
    (3, 1): "POSCTL.ORBIT",
    (4, 1): "AUTO.READY",
    (4, 2): "AUTO.TAKEOFF",
    (4, 3): "AUTO.LOITER",
    (4, 4): "AUTO.MISSION",
    (4, 5): "AUTO.RTL",
    (4, 6): "AUTO.LAND",
    (4, 8): "AUTO.FOLLOW_TARGET",
    (4, 9): "AUTO.PRECLAND",
    (5, 0): "ACRO",
    (6, 0): "OFFBOARD",
    (7, 0): "STABILIZED",
    (10, 0): "TERMINATION",
}
_BY_NAME = {name: key for key, name in _MODES.items()}


def mode_name(custom_mode: int) -> str:
    """Name of the PX4 mode in a HEARTBEAT's ``custom_mode`` (``"UNKNOWN(<n>)"`` if not PX4's)."""
    main = (custom_mode >> 16) & 0xFF
    sub = (custom_mode >> 24) & 0xFF
    name = _MODES.get((main, sub)) or _MODES.get((main, 0))
    return name if name is not None else f"UNKNOWN({custom_mode})"


def mode_ids(name: str) -> tuple[int, int]:
    """(main, sub) of a PX4 mode name such as ``"OFFBOARD"`` or ``"AUTO.LAND"``.

    Raises:
        KeyError: not a PX4 mode name.
    """
    return _BY_NAME[name]
