"""PX4's actuator-failure failsafe: what COM_ACT_FAIL_ACT does when the detector flags a motor.

As PX4's ``src/modules/commander/failsafe/failsafe.cpp`` (``fromActuatorFailureActParam``, the
``fd_motor_failure`` check, in every mode and without an in-air condition) and
``framework.cpp`` (``checkFailsafe``, ``notifyUser``) of 2026-03, measured on that build
(docs/px4.md, "Motor failure detection"). The action starts on the flag's rising edge while
armed:

=== ========== ====================================================================================
0   Warn       event "Failsafe warning:" only: no STATUSTEXT, the mode and HEARTBEAT stay
1   Hold       AUTO.LOITER at once: event "Failsafe activated: switching to Hold", "Failsafe activated"
2   Land       Hold for COM_FAIL_ACT_T s first ("... entering Hold for N seconds"), then AUTO.LAND
3   Return     the same, then AUTO.RTL
4   Terminate  flight termination (HEARTBEAT FLIGHT_TERMINATION); the motors stop unless
               CBRK_FLIGHTTERM = 121212 (PX4's default), which leaves the vehicle flying its mode
=== ========== ====================================================================================

A mode the user selects (in the delay too) ends the failsafe; the detector's flag stays latched
until disarm, so the action does not come back. :class:`ActuatorFailsafe` decides; the commander
switches the mode.
"""

from __future__ import annotations

from typing import NamedTuple

from sim.autopilot.events import FailsafeAction
from sim.autopilot.modes import FlightMode

#: COM_ACT_FAIL_ACT → the action (anything else warns, as PX4's ``default:``).
ACTIONS = {
    0: FailsafeAction.WARN,
    1: FailsafeAction.HOLD,
    2: FailsafeAction.LAND,
    3: FailsafeAction.RTL,
    4: FailsafeAction.TERMINATE,
}
#: The mode each action flies (PX4 ``modeFromAction``).
MODE_OF_ACTION = {
    FailsafeAction.HOLD: FlightMode.AUTO_LOITER,
    FailsafeAction.LAND: FlightMode.AUTO_LAND,
    FailsafeAction.RTL: FlightMode.AUTO_RTL,
}
_DELAYED = frozenset({FailsafeAction.LAND, FailsafeAction.RTL})
MIN_DELAY_S = 0.1  # framework.cpp: a delay of COM_FAIL_ACT_T above this holds first
CBRK_FLIGHTTERM_KEY = 121212  # the circuit breaker's value that keeps the motors running on termination


class Step(NamedTuple):
    """What the failsafe does now: ``action`` (Warn, Hold, Land, RTL or Terminate) and, while it
    holds before a Land or RTL, the whole seconds it holds for (else None)."""

    action: FailsafeAction
    hold_s: int | None


class ActuatorFailsafe:
    """Call :meth:`on_motor_failure` on the detector's rising edge, :meth:`update` every tick,
    :meth:`cancel` on a user mode change or disarm; each returns the :class:`Step` to carry out now, or None."""

    def __init__(self) -> None:
        self._pending: FailsafeAction | None = None  # the Land or RTL a hold leads to
        self._due_us = 0

    @property
    def holding(self) -> bool:
        """In the hold before a Land or RTL."""
        return self._pending is not None

    def on_motor_failure(self, now_us: int, action_param: int, delay_s: float) -> Step:
        """The detector has just flagged a motor (armed): the action of COM_ACT_FAIL_ACT =
        ``action_param`` with COM_FAIL_ACT_T = ``delay_s``."""
        action = ACTIONS.get(action_param, FailsafeAction.WARN)
        if action in _DELAYED and delay_s > MIN_DELAY_S:
            self._pending = action
            self._due_us = now_us + round(delay_s * 1e6)
            return Step(action, round(delay_s))
        return Step(action, None)

    def update(self, now_us: int) -> Step | None:
        """The Land or RTL whose hold has just run out, else None."""
        if self._pending is None or now_us < self._due_us:
            return None
        action, self._pending = self._pending, None
        return Step(action, None)

    def cancel(self) -> None:
        """The user took over (a mode change) or the vehicle disarmed."""
        self._pending = None
