"""A PX4 mode change that counts only once the vehicle's HEARTBEAT shows it, retried as PX4's clients do.

PX4 acknowledges MAV_CMD_DO_SET_MODE when its commander has taken the request; the mode it flies
is what the next HEARTBEAT's ``custom_mode`` says (``vehicle_status.nav_state``, 1 Hz), and a
failsafe or a mode that cannot run may keep it elsewhere. The clients wait for that heartbeat:
MAVSDK's offboard plugin ignores heartbeats without OFFBOARD for 3 s after ``start()``, then
stops streaming (``offboard_impl.cpp``); QGroundControl's ``_setFlightModeAndValidate``
(``FirmwarePlugin.cc``) sends DO_SET_MODE up to 3 times, each time waiting 1.3 s for a
heartbeat that shows the mode. :class:`ModeChange` does the same: up to :data:`ATTEMPTS`
commands (each with the link's own retries: 0.5 s, 3 retries, as MAVSDK), and after an ACCEPTED
up to :data:`CONFIRM_S` for a heartbeat that shows the mode. DENIED and UNSUPPORTED are final at
once; TEMPORARILY_REJECTED, FAILED, no answer and an ACCEPTED the heartbeat never confirms try
again. The outcome is ``confirmed`` or a one-line ``refusal`` that says what the vehicle answered,
what its heartbeat shows and the vehicle's last warning text (PX4 says why in a STATUSTEXT).

The clock is the caller's: vehicle time from the state samples in the flight's checklist (so
that a lockstep flight stays deterministic), the wall clock in :func:`change_mode`.
"""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import common as mavlink

from .commands import PendingCommand, result_name
from .errors import LinkTimeout
from .system import Link

ATTEMPTS = 3
CONFIRM_S = 1.5  # per attempt, after the ACK: one 1 Hz heartbeat and a margin (QGroundControl: 1.3 s)
# PX4 says why in a STATUSTEXT queued beside the ACK and streamed at 20 Hz (``mavlink_main.cpp``):
# a refusal waits this long for it after the last answer.
TEXT_WAIT_S = 0.3
_FINAL_RESULTS = (mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_UNSUPPORTED)
# Wall seconds one attempt may take at most: the command's 4 sends 0.5 s apart (3 s once IN_PROGRESS)
# and the confirmation.
_ATTEMPT_WALL_S = 3.0 + 0.5 + CONFIRM_S + TEXT_WAIT_S


class ModeChange:
    """DO_SET_MODE to ``mode`` (a PX4 mode name, ``"OFFBOARD"``), sent at once (or right before the
    next setpoint); call :meth:`poll` with the current time until it returns True, then read
    ``confirmed`` or ``refusal``."""

    def __init__(self, link: Link, mode: str, now_s: float, before_next_setpoint: bool = False) -> None:
        self.mode = mode
        self.attempts = 0
        self.confirmed = False
        self.refusal: str | None = None
        self._link = link
        self._before_next_setpoint = before_next_setpoint
        self._texts_seen = len(link.status.status_texts)
        self._accepted_at_s: float | None = None
        self._refusing: tuple[str, float] | None = None  # the refusal's words and when, until a text came
        self._pending = self._send()
        del now_s  # the confirmation window starts at the ACK

    @property
    def done(self) -> bool:
        """Confirmed or refused."""
        return self.confirmed or self.refusal is not None

    def _send(self) -> PendingCommand:
        self.attempts += 1
        self._accepted_at_s = None
        return self._link.modes.send(self.mode, before_next_setpoint=self._before_next_setpoint)

    def poll(self, now_s: float) -> bool:
        """Advance at time ``now_s`` (s, the clock the caller chose); True once done."""
        if self.done:
            return True
        status = self._link.status
        if status.mode == self.mode:
            self.confirmed = True
            return True
        if self._refusing is not None:
            what, since_s = self._refusing
            if status.warnings_since(self._texts_seen) or now_s - since_s >= TEXT_WAIT_S:
                self.refusal = f"the vehicle {what}{status.said_since(self._texts_seen)}"
                return True
            return False
        pending = self._pending
        if pending.result is None:
            return False
        if pending.accepted:
            if self._accepted_at_s is None:
                self._accepted_at_s = now_s
            if now_s - self._accepted_at_s < CONFIRM_S:
                return False
            why = f"ACCEPTED, but its heartbeat still shows {status.mode}"
        else:
            why = result_name(pending.result)
            if pending.result in _FINAL_RESULTS:
                self._refusing = (f"refused {self.mode}: {why}", now_s)
                return self.poll(now_s)
        if self.attempts < ATTEMPTS:
            self._pending = self._send()
            return False
        self._refusing = (f"did not switch to {self.mode}: {why} after {self.attempts} tries", now_s)
        return self.poll(now_s)


def change_mode(link: Link, mode: str) -> ModeChange:
    """:class:`ModeChange` to ``mode`` on the wall clock, waited for (pumping the link): returns it
    confirmed or refused.

    Raises:
        HeartbeatLost: the vehicle went silent meanwhile.
    """
    change = ModeChange(link, mode, time.monotonic())
    try:
        link.wait_until(lambda: change.poll(time.monotonic()), ATTEMPTS * _ATTEMPT_WALL_S + 1.0, f"mode {mode}")
    except LinkTimeout:  # cannot happen while the link answers at all: every attempt ends in time
        change.refusal = change.refusal or f"the vehicle did not switch to {mode}: no outcome in time"
    return change
