"""Offboard setpoints: SET_ATTITUDE_TARGET and SET_POSITION_TARGET_LOCAL_NED, and what goes out before them.

A lockstepping vehicle (the built-in one) steps its physics only once it has the setpoint of a
sample, so whatever a command or a parameter write should change is sent right before a
setpoint (:class:`Outbox`): it then takes effect at a sample that the samples alone chose, and
a lockstep flight is repeatable to the bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from ..state import Quaternion, Vector3
from .connection import Connection

# SET_ATTITUDE_TARGET: attitude and thrust only, body rates ignored.
_ATTITUDE_TYPE_MASK = (
    mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
    | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
    | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
)
# SET_POSITION_TARGET_LOCAL_NED: position, velocity and yaw, no acceleration or yaw rate; a
# position or velocity component that is not given gets its ignore bit.
_POSITION_TYPE_MASK = (
    mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
)
_POSITION_IGNORE_BITS = (
    mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE,
    mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE,
    mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE,
)
_VELOCITY_IGNORE_BITS = (
    mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE,
    mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE,
    mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE,
)
_NAN3 = (math.nan, math.nan, math.nan)


def _with_ignore_bits(values: Vector3, bits: tuple[int, int, int]) -> tuple[int, Vector3]:
    """(the ignore bits of the NaN components, the values with NaN sent as 0)."""
    mask = 0
    sent = [0.0, 0.0, 0.0]
    for i in range(3):
        if math.isnan(values[i]):
            mask |= bits[i]
        else:
            sent[i] = values[i]
    return mask, (sent[0], sent[1], sent[2])


class Outbox:
    """Sends held back until right before the next setpoint, in the order added."""

    def __init__(self) -> None:
        self._sends: list[Callable[[], None]] = []

    def add(self, send: Callable[[], None]) -> None:
        """Call ``send()`` right before the next setpoint goes out."""
        self._sends.append(send)

    def flush(self) -> None:
        """Call every send held (the setpoint goes next)."""
        if self._sends:
            sends, self._sends = self._sends, []
            for send in sends:
                send()


class Setpoints:
    """The offboard setpoint stream on ``connection``; each setpoint first flushes ``outbox``."""

    def __init__(self, connection: Connection, outbox: Outbox) -> None:
        self._connection = connection
        self._outbox = outbox

    def send_attitude(self, time_boot_ms: int, q_wxyz: Quaternion, thrust: float) -> None:
        """SET_ATTITUDE_TARGET: attitude (NED→FRD) + normalised collective thrust, body rates ignored."""
        self._outbox.flush()
        c = self._connection
        c.mav.set_attitude_target_send(
            time_boot_ms, c.target_system, c.target_component, _ATTITUDE_TYPE_MASK, q_wxyz, 0.0, 0.0, 0.0, thrust
        )

    def send_position(
        self, time_boot_ms: int, position_ned_m: Vector3, velocity_ned_mps: Vector3 | None, yaw_rad: float
    ) -> None:
        """SET_POSITION_TARGET_LOCAL_NED (LOCAL_NED): position (+ velocity feed-forward when given)
        and yaw. A NaN component is not sent: its ignore bit is set (PX4 then leaves that axis to
        the others, e.g. a climb rate with position z NaN and velocity z set)."""
        self._outbox.flush()
        position_ignored, (x, y, z) = _with_ignore_bits(position_ned_m, _POSITION_IGNORE_BITS)
        velocity_ignored, (vx, vy, vz) = _with_ignore_bits(
            velocity_ned_mps if velocity_ned_mps is not None else _NAN3, _VELOCITY_IGNORE_BITS
        )
        mask = _POSITION_TYPE_MASK | position_ignored | velocity_ignored
        c = self._connection
        c.mav.set_position_target_local_ned_send(
            time_boot_ms,
            c.target_system,
            c.target_component,
            mavlink.MAV_FRAME_LOCAL_NED,
            mask,
            x,
            y,
            z,
            vx,
            vy,
            vz,
            0.0,
            0.0,
            0.0,
            yaw_rad,
            0.0,
        )
