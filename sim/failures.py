"""Unannounced motor failures on the vehicle's own clock (``python -m sim --failure ...``).

A real rotor fails without telling anyone: nothing on the MAVLink side announces it, and the
autopilot keeps commanding the motor; only the vehicle's behaviour and its ESC telemetry change.
A :class:`ScheduledFailure` names the motor, the :class:`~sim.physics.motors.FailureKind` and the
vehicle time after arming at which it happens; :class:`FailureSchedule` says which are due. The
vehicle applies them (:meth:`sim.vehicle.Vehicle.step`) and reports each once, for its log only.
"""

from __future__ import annotations

from typing import NamedTuple

from sim.physics.airframe import ROTOR_COUNT
from sim.physics.motors import FailureKind

OPTION_SYNTAX = "motor=N,kind=stop|prop|esc,after_arm_s=S"


class ScheduledFailure(NamedTuple):
    """Motor ``motor`` (1-6) fails as ``kind`` ``after_arm_s`` seconds of vehicle time after arming."""

    motor: int
    kind: FailureKind
    after_arm_s: float


def parse_failure(text: str) -> ScheduledFailure:
    """A failure from its command-line form ``motor=N,kind=K,after_arm_s=S`` (keys in any order,
    each once). Raises ValueError with a one-line reason naming the bad part."""
    fields: dict[str, str] = {}
    for part in text.split(","):
        key, sep, value = part.strip().partition("=")
        if not sep or not key or not value:
            raise ValueError(f"expected {OPTION_SYNTAX}, not {part.strip()!r}")
        if key in fields:
            raise ValueError(f"{key} given twice")
        fields[key] = value.strip()
    unknown = sorted(set(fields) - {"motor", "kind", "after_arm_s"})
    if unknown:
        raise ValueError(f"unknown key {unknown[0]!r} (expected {OPTION_SYNTAX})")
    missing = [key for key in ("motor", "kind", "after_arm_s") if key not in fields]
    if missing:
        raise ValueError(f"missing {missing[0]} (expected {OPTION_SYNTAX})")
    try:
        motor = int(fields["motor"])
    except ValueError:
        raise ValueError(f"motor must be an integer 1-{ROTOR_COUNT}, not {fields['motor']!r}") from None
    if not 1 <= motor <= ROTOR_COUNT:
        raise ValueError(f"motor must be 1-{ROTOR_COUNT}, not {motor}")
    try:
        kind = FailureKind(fields["kind"])
    except ValueError:
        names = "|".join(k.value for k in FailureKind)
        raise ValueError(f"kind must be {names}, not {fields['kind']!r}") from None
    try:
        after_arm_s = float(fields["after_arm_s"])
    except ValueError:
        raise ValueError(f"after_arm_s must be a number of seconds, not {fields['after_arm_s']!r}") from None
    if not 0.0 <= after_arm_s < 1e6:
        raise ValueError(f"after_arm_s must be >= 0 s (and finite), not {fields['after_arm_s']}")
    return ScheduledFailure(motor, kind, after_arm_s)


class FailureSchedule:
    """The failures still to come, earliest first; :meth:`take_due` hands each out once."""

    def __init__(self, failures: tuple[ScheduledFailure, ...] = ()) -> None:
        self._pending = sorted(failures, key=lambda f: f.after_arm_s)

    def __bool__(self) -> bool:
        return bool(self._pending)

    def take_due(self, since_arming_us: int) -> list[ScheduledFailure]:
        """The failures due ``since_arming_us`` µs after arming, removed from the schedule."""
        due: list[ScheduledFailure] = []
        while self._pending and since_arming_us >= round(self._pending[0].after_arm_s * 1e6):
            due.append(self._pending.pop(0))
        return due
