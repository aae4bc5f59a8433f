"""Which message each link streams when, in vehicle time: PX4's default rates and SET_MESSAGE_INTERVAL.

Pure bookkeeping on integer physics-step indices (no I/O, no clock): the endpoint asks, after each
physics step, which messages are due and builds only those. Intervals are whole physics steps
(docs/contracts.md §3), so the schedule is exact and identical from run to run.
"""

from __future__ import annotations

from collections.abc import Mapping

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink.extra_messages import ESC_INFO as _ESC_INFO
from sim.mavlink.extra_messages import ESC_STATUS as _ESC_STATUS

# ESC telemetry (not in pymavlink's dialect); without ESC telemetry nothing is sent, as PX4 sends
# nothing without esc_status.
ESC_INFO = _ESC_INFO.msg_id
ESC_STATUS = _ESC_STATUS.msg_id

#: PX4 MAVLINK_MODE_ONBOARD defaults in Hz, the SITL offboard link 14580 -> 14540
#: (mavlink_main.cpp configure_streams_to_default; px4-rc.mavlink starts it with ``-m onboard``).
#: ACTUATOR_OUTPUT_STATUS is not in PX4's default list: on request only. Measured on PX4 SITL of
#: 2026-03 (``mavlink status streams``): ESC_INFO and ESC_STATUS at 10 Hz here, 1 Hz on the
#: ground-station link.
ONBOARD_RATES_HZ: Mapping[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 100.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 50.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 50.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 30.0,
    mavlink.MAVLINK_MSG_ID_ODOMETRY: 30.0,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 10.0,
    ESC_INFO: 10.0,
    ESC_STATUS: 10.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 5.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 5.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
}

#: The SITL ground-station link 18570 -> 14550: PX4's MAVLINK_MODE_NORMAL defaults for these
#: streams (mavlink_main.cpp). PX4 SITL's px4-rc.mavlink raises five of them to 50 Hz; that would
#: double the endpoint's cost at ``--speed max`` for a link that usually has no listener, and a
#: ground station sees the vehicle just as well at these rates.
GCS_RATES_HZ: Mapping[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 15.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 10.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 1.0,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 1.0,
    ESC_INFO: 1.0,
    ESC_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
}


def interval_steps(interval_us: float, step_us: int) -> int:
    """An interval in µs rounded to whole physics steps, at least one step."""
    return max(1, round(interval_us / step_us))


class StreamSchedule:
    """The streams of one link and when each is next due, in physics steps.

    ``default_rates_hz`` maps message id → rate in Hz; ``step_us`` is the physics step in µs;
    ``streamable_ids`` are the messages SET_MESSAGE_INTERVAL may start.
    A stream is due at step ``n`` when ``n >= next_due``; after it is sent the next one is due
    one interval later. Every stream starts due at step 0.
    """

    __slots__ = ("_defaults", "_interval", "_last_sent", "_next_due", "_streamable", "next_any_due", "step_us")

    def __init__(self, default_rates_hz: Mapping[int, float], step_us: int, streamable_ids: frozenset[int]) -> None:
        self.step_us = step_us
        self._streamable = streamable_ids
        self._defaults = {
            msg_id: interval_steps(1e6 / rate_hz, step_us)
            for msg_id, rate_hz in default_rates_hz.items()
            if rate_hz > 0.0
        }
        self._interval: dict[int, int] = dict(self._defaults)
        self._next_due: dict[int, int] = dict.fromkeys(self._interval, 0)
        self._last_sent: dict[int, int] = {}
        #: The smallest ``next_due`` of all streams (a cheap "anything due?" test per step).
        self.next_any_due = 0

    def interval_us(self, msg_id: int) -> int:
        """The current interval of a stream in µs; -1 if it is not streamed (as MESSAGE_INTERVAL)."""
        steps = self._interval.get(msg_id)
        return -1 if steps is None else steps * self.step_us

    def streamed_ids(self) -> list[int]:
        """The ids of the messages this link streams now, in a fixed order."""
        return list(self._interval)

    def set_interval(self, msg_id: int, interval_us: float, step: int) -> bool:
        """Apply SET_MESSAGE_INTERVAL at physics step ``step``: ``interval_us`` -1 stops the
        stream, 0 restores the default rate, > 0 sets it (rounded to whole steps). Returns False
        for a message the vehicle cannot stream (PX4 then ACKs FAILED).

        The next message is due one new interval after the last one sent (now if that is past),
        so a rate change never sends a duplicate sample.
        """
        if msg_id not in self._streamable:
            return False
        if interval_us < 0:
            steps = None
        elif interval_us == 0:
            steps = self._defaults.get(msg_id)  # None for an on-request-only message: off
        else:
            steps = interval_steps(interval_us, self.step_us)
        if steps is None:
            self._interval.pop(msg_id, None)
            self._next_due.pop(msg_id, None)
        else:
            self._interval[msg_id] = steps
            last = self._last_sent.get(msg_id)
            self._next_due[msg_id] = step if last is None else max(step, last + steps)
        self._refresh_next_any()
        return True

    def take_due(self, step: int) -> list[int]:
        """The ids of the streams due at ``step`` (in a fixed order), marked as sent."""
        due = [msg_id for msg_id, next_step in self._next_due.items() if next_step <= step]
        for msg_id in due:
            self._next_due[msg_id] = step + self._interval[msg_id]
            self._last_sent[msg_id] = step
        self._refresh_next_any()
        return due

    def mark_sent(self, msg_id: int, step: int) -> None:
        """Record an out-of-schedule send of a stream (the immediate HEARTBEAT of a state change)
        so its next regular send is one interval later."""
        if msg_id in self._next_due:
            self._next_due[msg_id] = step + self._interval[msg_id]
            self._last_sent[msg_id] = step
            self._refresh_next_any()

    def _refresh_next_any(self) -> None:
        self.next_any_due = min(self._next_due.values(), default=1 << 62)
