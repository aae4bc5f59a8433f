"""COMMAND_LONG with its COMMAND_ACK, retried as MAVSDK does (``mavlink_command_sender.cpp``).

0.5 s per try, 3 retries with an incremented ``confirmation``, an IN_PROGRESS answer extends the
wait to 3 s; no answer after every retry is :data:`RESULT_TIMEOUT`. Parameters not given are NaN
(unset), as MAVSDK sends them to PX4.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from .connection import Connection
from .errors import LinkError
from .setpoints import Outbox

COMMAND_TIMEOUT_S = 0.5
COMMAND_RETRIES = 3
IN_PROGRESS_TIMEOUT_S = 3.0
RESULT_TIMEOUT = -1  # our code for "no COMMAND_ACK after every retry"

_RESULT_NAMES: dict[int, str] = {
    v: k.removeprefix("MAV_RESULT_")
    for k, v in vars(mavlink).items()
    if k.startswith("MAV_RESULT_") and k != "MAV_RESULT_ENUM_END" and isinstance(v, int)
}


def result_name(result: int) -> str:
    """Words for a MAV_RESULT value (or our timeout code)."""
    if result == RESULT_TIMEOUT:
        return "no answer (timeout)"
    return _RESULT_NAMES.get(result, f"result {result}")


@dataclass(slots=True)
class PendingCommand:
    """A COMMAND_LONG on its way: ``result`` is set (MAV_RESULT, or ``RESULT_TIMEOUT``) when done."""

    command: int
    params: tuple[float, ...]
    attempts: int = 0
    sent_wall_s: float = 0.0
    timeout_s: float = COMMAND_TIMEOUT_S
    result: int | None = None

    @property
    def done(self) -> bool:
        return self.result is not None

    @property
    def accepted(self) -> bool:
        return bool(self.result == mavlink.MAV_RESULT_ACCEPTED)


class Commands:
    """Commands to the vehicle on ``connection``; ``before_next_setpoint`` ones go out through ``outbox``."""

    def __init__(self, connection: Connection, outbox: Outbox) -> None:
        self._connection = connection
        self._outbox = outbox
        self._pending: list[PendingCommand] = []
        connection.subscribe("COMMAND_ACK", self._on_ack)
        connection.on_pump(self._retry)

    def send(self, command: int, *params: float, before_next_setpoint: bool = False) -> PendingCommand:
        """Send a COMMAND_LONG without waiting: its :class:`PendingCommand` shows the answer.

        With ``before_next_setpoint`` it goes out right before the next setpoint, so that a
        lockstepping vehicle applies it at a well-defined sample.
        """
        full = tuple(float(p) for p in params) + (math.nan,) * (7 - len(params))
        pending = PendingCommand(command=command, params=full)
        if before_next_setpoint:
            self._outbox.add(lambda: self._transmit(pending))
        else:
            self._transmit(pending)
        return pending

    def run(self, command: int, *params: float, timeout_s: float = 10.0) -> int:
        """Send a command and wait for its ACK (pumping the link); returns the MAV_RESULT (or
        ``RESULT_TIMEOUT``). While setpoints stream (a sample handler is set) it goes out before the next one.

        Raises:
            LinkTimeout: no outcome within ``timeout_s`` wall seconds.
        """
        connection = self._connection
        pending = self.send(command, *params, before_next_setpoint=connection.sample_handler is not None)
        connection.wait_until(lambda: pending.done, timeout_s, f"the answer to command {command}")
        assert pending.result is not None  # done
        return pending.result

    def _transmit(self, pending: PendingCommand) -> None:
        c = self._connection
        if c.target_system is None:
            raise LinkError("no vehicle heard yet: cannot send a command")
        p = pending.params
        c.mav.command_long_send(c.target_system, c.target_component, pending.command, min(pending.attempts, 255), *p)
        pending.attempts += 1
        pending.sent_wall_s = time.monotonic()
        if pending not in self._pending:
            self._pending.append(pending)

    def _retry(self, now: float) -> None:
        if not self._pending:
            return
        for pending in list(self._pending):
            if now - pending.sent_wall_s < pending.timeout_s:
                continue
            if pending.attempts > COMMAND_RETRIES:
                pending.result = RESULT_TIMEOUT
                self._pending.remove(pending)
            else:
                pending.timeout_s = COMMAND_TIMEOUT_S
                self._transmit(pending)

    def _on_ack(self, msg: mavlink.MAVLink_command_ack_message) -> None:
        mav = self._connection.mav
        if msg.target_system not in (0, mav.srcSystem) or msg.target_component not in (0, mav.srcComponent):
            return
        for pending in self._pending:
            if pending.command == msg.command:
                if msg.result == mavlink.MAV_RESULT_IN_PROGRESS:
                    pending.timeout_s = IN_PROGRESS_TIMEOUT_S
                    pending.sent_wall_s = time.monotonic()
                    return
                pending.result = msg.result
                self._pending.remove(pending)
                return
