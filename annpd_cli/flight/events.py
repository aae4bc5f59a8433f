"""Timed motor events: each of the plan's motor failures and restores sent at the sample it falls due.

An event at mission time ``t_s`` goes out (MAV_CMD_INJECT_FAILURE, PX4's failure injection) right
before the setpoint of the first sample at or after ``t_s``: a lockstepping vehicle then stops the
motor at a sample the samples alone chose. The motors this flight knows to be off are one set,
``failed_motors``, which the status reader also updates from what the vehicle says.
"""

from __future__ import annotations

from typing import Protocol

from pymavlink.dialects.v20 import common as mavlink

from ..mission import MotorEvent


class CommandSender(Protocol):
    """Where commands go: the link's (:meth:`annpd_cli.link.commands.Commands.send`)."""

    def send(self, command: int, *params: float, before_next_setpoint: bool = False) -> object: ...


class EventScheduler:
    """The timed motor events of one flight, sent through ``commands``; ``failed_motors`` (motor
    numbers, 1-based) is updated as each goes out."""

    def __init__(self, commands: CommandSender, failed_motors: set[int]) -> None:
        self._commands = commands
        self.failed_motors = failed_motors
        self._due: list[MotorEvent] = []

    def schedule(self, events: list[MotorEvent]) -> None:
        """Send the announced of ``events`` (sorted by ``t_s``, mission seconds) as they fall due,
        instead of any left; an unannounced one the built-in vehicle makes happen itself."""
        self._due = [event for event in events if event.announced]

    def fire_due(self, t_s: float, tokens: list[str]) -> None:
        """Send every event due at mission time ``t_s``; each appends ``motor_failure:N`` or
        ``motor_restore:N`` to ``tokens``."""
        while self._due and self._due[0].t_s <= t_s:
            event = self._due.pop(0)
            failure_type = mavlink.FAILURE_TYPE_OK if event.restore else mavlink.FAILURE_TYPE_OFF
            self._commands.send(
                mavlink.MAV_CMD_INJECT_FAILURE,
                mavlink.FAILURE_UNIT_SYSTEM_MOTOR,
                failure_type,
                event.motor,
                before_next_setpoint=True,
            )
            if event.restore:
                self.failed_motors.discard(event.motor)
                tokens.append(f"motor_restore:{event.motor}")
            else:
                self.failed_motors.add(event.motor)
                tokens.append(f"motor_failure:{event.motor}")
