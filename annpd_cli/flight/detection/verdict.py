"""PX4's own verdict on its motors: its health report (EVENT and STATUSTEXT) and SYS_STATUS's health bit.

What a PX4 says when its failure detector flags a motor (docs/px4.md, "Motor failure detection",
measured on PX4 main of 2026-03; the later texts from ``HealthAndArmingChecks/checks/escCheck.cpp``):

- PX4 of January to March 2026 (``failureDetectorCheck.cpp``): the health failure "Motor failure
  detected", EVENT ``check_failure_detector_motor`` (0x010A2B6F), STATUSTEXT "Preflight Fail:
  Motor failure detected"; which motor it is, it does not say.
- Later PX4 (``escCheck.cpp``), per motor: "Motor N undercurrent detected" and "... overcurrent
  ..." (``check_motor_undercurrent`` 0x01625319, ``check_motor_overcurrent`` 0x012F070D; the
  short-lived ``check_failure_detector_motor_uc`` 0x011F4014 and ``_oc`` 0x015FB50A), "ESC1 ESC3
  offline. Land now!" (``check_escs_offline`` 0x01DE429E), "Motor N not spinning after arming"
  (``check_esc_motor_not_spinning`` 0x011257DC), "ESCn: <fault>" (``check_failure_detector_arm_esc``
  0x01F0FC16). A health event's arguments begin with the modes it applies to (u32) and the health
  component (u8); the motor or ESC number, 1-based, follows (u8).
- SYS_STATUS: MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS present and enabled with its health bit clear
  (``streams/SYS_STATUS.hpp``: a health failure of the motors/ESCs component).

:class:`Px4Verdict` reads the vehicle's texts and events since the mission began, each once, and
SYS_STATUS's bits; it sends nothing and knows nothing of what annpd commanded.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from pymavlink.dialects.v20 import common as mavlink

from ...link.telemetry import VehicleEvent
from .findings import Finding

# PX4 events::ID(name) -> (name, whether a motor/ESC number follows the health arguments).
MOTOR_EVENTS: dict[int, tuple[str, bool]] = {
    0x010A2B6F: ("check_failure_detector_motor", False),
    0x01625319: ("check_motor_undercurrent", True),
    0x012F070D: ("check_motor_overcurrent", True),
    0x011F4014: ("check_failure_detector_motor_uc", True),
    0x015FB50A: ("check_failure_detector_motor_oc", True),
    0x01DE429E: ("check_escs_offline", True),
    0x011257DC: ("check_esc_motor_not_spinning", True),
    0x01F0FC16: ("check_failure_detector_arm_esc", True),
}
_HEALTH_ARGUMENT_BYTES = 5  # u32 navigation modes, u8 health component
MAX_MOTOR = 12  # PX4's largest motor count (MotorFailureDetector kMaxMotors)

# PX4's texts of a failed motor or ESC (a tab may end them: a GCS with events hides those).
_TEXTS = (
    re.compile(r"Motor failure detected"),
    re.compile(r"Motor (?P<motor>\d+) (?:under|over)current detected"),
    re.compile(r"ESC ?(?P<motor>\d+)(?: ESC ?\d+)* offline"),
    re.compile(r"Motor (?P<motor>\d+) not spinning"),
    re.compile(r"ESC failure detected"),
    re.compile(r"^ESC ?(?P<motor>\d+): "),
)
_MOTOR_OUTPUTS = mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS


def text_finding(text: str) -> Finding | None:
    """The motor failure PX4 reports in STATUSTEXT ``text``, or None."""
    for pattern in _TEXTS:
        match = pattern.search(text)
        if match is not None:
            number = match.groupdict().get("motor")
            return Finding(_motor(int(number)) if number else None, f"PX4 says {text.strip()!r}")
    return None


def event_finding(event: VehicleEvent) -> Finding | None:
    """The motor failure PX4 reports in ``event``, or None."""
    known = MOTOR_EVENTS.get(event.event_id)
    if known is None:
        return None
    name, numbered = known
    motor = None
    if numbered and len(event.arguments) > _HEALTH_ARGUMENT_BYTES:
        motor = _motor(event.arguments[_HEALTH_ARGUMENT_BYTES])
    return Finding(motor, f"PX4's health report: {name}")


def health_unhealthy(present: int, enabled: int, health: int) -> bool:
    """SYS_STATUS says the motors/ESCs component is present, enabled and not healthy."""
    return bool(present & enabled & _MOTOR_OUTPUTS) and not health & _MOTOR_OUTPUTS


def _motor(number: int) -> int | None:
    return number if 1 <= number <= MAX_MOTOR else None


class Px4Verdict:
    """PX4's verdict, read once per state sample from the vehicle's texts, events and SYS_STATUS.

    :meth:`begin` skips what the vehicle said before the mission (a health report of the
    preflight); then each ``check_*`` returns the first finding of its kind, once.
    """

    def __init__(self) -> None:
        self._texts_seen = 0
        self._events_seen = 0
        self._unhealthy_at_begin: bool | None = None

    def begin(self, texts_so_far: int, events_so_far: int) -> None:
        """From now on: only the texts and events after the first ``texts_so_far`` and ``events_so_far``."""
        self._texts_seen = texts_so_far
        self._events_seen = events_so_far

    def check_texts(self, texts: Sequence[tuple[int, str]]) -> Finding | None:
        """The first new STATUSTEXT (of ``texts``, every one so far) that reports a failed motor."""
        found = None
        while self._texts_seen < len(texts):
            _, text = texts[self._texts_seen]
            self._texts_seen += 1
            found = found or text_finding(text)
        return found

    def check_events(self, events: Sequence[VehicleEvent]) -> Finding | None:
        """The first new EVENT (of ``events``, every one so far) that reports a failed motor."""
        found = None
        while self._events_seen < len(events):
            event = events[self._events_seen]
            self._events_seen += 1
            found = found or event_finding(event)
        return found

    def check_health(self, present: int, enabled: int, health: int) -> Finding | None:
        """SYS_STATUS's bits: a finding when the motors/ESCs component turns unhealthy (not when it
        already was at the first SYS_STATUS of the mission)."""
        unhealthy = health_unhealthy(present, enabled, health)
        if self._unhealthy_at_begin is None:
            self._unhealthy_at_begin = unhealthy
        if unhealthy and not self._unhealthy_at_begin:
            self._unhealthy_at_begin = True  # reported once
            return Finding(None, "SYS_STATUS: MOTOR_OUTPUTS unhealthy")
        return None
