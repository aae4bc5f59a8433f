"""Who took the vehicle out of OFFBOARD, and why, in words: PX4's failsafe or someone else.

PX4 leaves OFFBOARD on its own for a failsafe (``failsafe/framework.cpp``): with a motor failure
and ``COM_ACT_FAIL_ACT`` ≥ 1 (Hold, Land, Return, Terminate), an offboard signal lost, a low
battery, a geofence of its own. It says so in an EVENT (``commander_failsafe_enter_generic``
0x01DEDBD0, ``..._hold`` 0x0144B3E0 when a Hold of ``COM_FAIL_ACT_T`` comes first), in the
STATUSTEXT "Failsafe activated" (with ": entering Hold for N seconds") and in HEARTBEAT's
``system_status`` CRITICAL (docs/px4.md, "Motor failure detection"). A mode change with none of
these is someone else's: a pilot, a ground station, another client.
"""

from __future__ import annotations

from collections.abc import Sequence

from pymavlink.dialects.v20 import common as mavlink

from ..link.telemetry import VehicleEvent
from .detection import Detection
from .detection.findings import NAMES

FAILSAFE_EVENTS = {
    0x01DEDBD0: "commander_failsafe_enter_generic",
    0x0144B3E0: "commander_failsafe_enter_generic_hold",
}


def takeover_reason(
    texts: Sequence[tuple[int, str]], events: Sequence[VehicleEvent], system_status: int, detections: list[Detection]
) -> str:
    """Why the vehicle left OFFBOARD, in words, from what it said during the mission (``texts``,
    ``events``), its heartbeat's ``system_status`` and the failures detected so far."""
    said = [text.strip() for _, text in texts if "failsafe" in text.lower()]
    failsafe = [FAILSAFE_EVENTS[e.event_id] for e in events if e.event_id in FAILSAFE_EVENTS]
    if not (said or failsafe or system_status == mavlink.MAV_STATE_CRITICAL):
        return "no failsafe reported: another client, a ground station or the pilot switched it"
    why = f"PX4's failsafe: {said[-1]!r}" if said else "PX4's failsafe" + (f" ({failsafe[-1]})" if failsafe else "")
    if detections:
        first = detections[0]
        motor = f", motor {first.motor}" if first.motor is not None else ""
        why += f", after the motor failure {NAMES[first.by]} found at t = {first.t_s:.2f} s{motor}"
    return why
