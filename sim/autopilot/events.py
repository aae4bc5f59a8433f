"""PX4 events as the autopilot emits them: ids, log levels and packed arguments (no sequence, no I/O).

PX4's events (``src/lib/events``, ``platforms/common/include/px4_platform_common/events.h``) carry
a 32-bit id, ``(FNV-1a-32(name) & 0xFFFFFF) | (component << 24)`` with component 1 for PX4's own
events, a byte of log levels (internal << 4 | external) and up to 40 bytes of little-endian packed
arguments. The MAVLink endpoint numbers them and sends them as EVENT messages
(:mod:`sim.mavlink.events`). The names, texts and argument types are those of the PX4 build's
``etc/extras/all_events.json.xz`` (docs/px4.md, "Motor failure detection").
"""

from __future__ import annotations

import enum
import struct
from typing import NamedTuple

PX4_EVENT_COMPONENT = 1
_FNV_OFFSET = 0x811C9DC5
_FNV_PRIME = 0x01000193


class Log(enum.IntEnum):
    """PX4 ``events::Log`` (MAVLink's MAV_SEVERITY order, with Protocol for summaries)."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7
    PROTOCOL = 8
    DISABLED = 9


def event_id(name: str) -> int:
    """PX4's ``events::ID(name)``: the 24-bit FNV-1a hash of the name, component 1 on top."""
    h = _FNV_OFFSET
    for byte in name.encode("ascii"):
        h = ((h ^ byte) * _FNV_PRIME) & 0xFFFFFFFF
    return (h & 0xFFFFFF) | (PX4_EVENT_COMPONENT << 24)


def log_levels(external: Log, internal: Log | None = None) -> int:
    """EVENT.log_levels: the internal level (the external one when not given) in the high nibble."""
    return ((external if internal is None else internal) << 4) | external


class Event(NamedTuple):
    """One event as emitted: id, log levels, packed arguments, vehicle time in ms."""

    id: int
    log_levels: int
    arguments: bytes
    time_boot_ms: int


# The events the vehicle emits (PX4 name → id). Health checks (Common.cpp ``healthFailure``) carry
# the modes they block (u32 navigation_mode_group_t) and the health component's bit index (u8)
# before their own arguments.
ARMING_CHECK_SUMMARY = event_id("commander_arming_check_summary")  # u8 chunk, u32 error, warning, can_arm, can_run
HEALTH_SUMMARY = event_id("commander_health_summary")  # u8 chunk, u32 is_present, error, warning
MOTOR_FAILURE = event_id("check_failure_detector_motor")  # "Motor failure detected"
ESC_OFFLINE = event_id("check_escs_offline")  # "ESC {3} offline": u8 motor number
ESC_TELEMETRY_MISSING = event_id("check_escs_telem_missing")  # "ESC telemetry missing"
FAILSAFE_WARN = event_id("commander_failsafe_enter_generic_warn")  # "Failsafe warning:": u32 custom mode
FAILSAFE = event_id("commander_failsafe_enter_generic")  # "... switching to {2}": u32 mode, u8 action
FAILSAFE_HOLD = event_id("commander_failsafe_enter_generic_hold")  # "... in {3} seconds": u32, u8, u16 s


class FailsafeAction(enum.IntEnum):
    """PX4 ``failsafe_action_t`` (enums.json), as the failsafe events carry it."""

    NONE = 0
    WARN = 1
    HOLD = 5
    RTL = 6
    LAND = 7
    TERMINATE = 10


_U32 = struct.Struct("<I")
_HEALTH_FAILURE = struct.Struct("<IB")
_SUMMARY_ARMING = struct.Struct("<BIIII")
_SUMMARY_HEALTH = struct.Struct("<BIII")
_FAILSAFE = struct.Struct("<IB")
_FAILSAFE_HOLD = struct.Struct("<IBH")


def health_failure_arguments(modes: int, component_index: int, *extra_u8: int) -> bytes:
    """Arguments of a health-check event: the modes it reports, the component's index, then its own u8s."""
    return _HEALTH_FAILURE.pack(modes, component_index) + bytes(extra_u8)


def arming_summary_arguments(error: int, warning: int, can_arm: int, can_run: int) -> bytes:
    """``commander_arming_check_summary`` (one chunk)."""
    return _SUMMARY_ARMING.pack(0, error, warning, can_arm, can_run)


def health_summary_arguments(is_present: int, error: int, warning: int) -> bytes:
    """``commander_health_summary`` (one chunk)."""
    return _SUMMARY_HEALTH.pack(0, is_present, error, warning)


def failsafe_arguments(custom_mode: int, action: FailsafeAction | None = None, delay_s: int | None = None) -> bytes:
    """The failsafe events': the user's mode (HEARTBEAT custom_mode), the action, the hold delay in s."""
    if action is None:
        return _U32.pack(custom_mode)
    if delay_s is None:
        return _FAILSAFE.pack(custom_mode, int(action))
    return _FAILSAFE_HOLD.pack(custom_mode, int(action), delay_s)
