"""What a failure detector found, and who found it: the detectors' common vocabulary.

Each detector is fed what the vehicle says (or the controller's own signals) once per state
sample and returns a :class:`Finding` the first time it sees a motor failure; the monitor
(``monitor.py``) stamps it with the sample's time into a :class:`Detection`. ``BY_TRUST`` lists
the detectors in the order they are trusted: the autopilot's own verdict first, then what it
says it did to a motor, then the ESCs' telemetry, last the model-free detector, which infers the
failure from the flight alone and so is the one a mission may decline to act on
(``[failure] model_free = "warn"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

PX4_EVENT = "px4_event"  # PX4's health report: an EVENT of its failure detector or ESC checks
PX4_TEXT = "px4_text"  # the same verdict in the legacy STATUSTEXT
PX4_HEALTH = "px4_health"  # SYS_STATUS: MOTOR_OUTPUTS present and enabled but not healthy
MOTOR_OUTPUT = "motor_output"  # SERVO_OUTPUT_RAW: the autopilot stopped a motor's output in flight
ESC_TELEMETRY = "esc_telemetry"  # ESC_STATUS / ESC_INFO: a motor's rpm or current against the others', or silence
MODEL_FREE = "model_free"  # the vertical thrust the collective command should give, and does not

#: Each detector in words ("found by ...").
NAMES: dict[str, str] = {
    PX4_EVENT: "PX4's health report",
    PX4_TEXT: "PX4's status text",
    PX4_HEALTH: "PX4's SYS_STATUS",
    MOTOR_OUTPUT: "the motor outputs",
    ESC_TELEMETRY: "the ESC telemetry",
    MODEL_FREE: "the model-free detector",
}
BY_TRUST: tuple[str, ...] = (PX4_EVENT, PX4_TEXT, PX4_HEALTH, MOTOR_OUTPUT, ESC_TELEMETRY, MODEL_FREE)
#: Detectors whose word alone a mission may choose not to act on.
UNTRUSTED: frozenset[str] = frozenset({MODEL_FREE})


class Finding(NamedTuple):
    """A detector's verdict: the motor (1-based) where it can tell, and what it saw, in words."""

    motor: int | None
    detail: str


@dataclass(frozen=True, slots=True)
class Detection:
    """A failure found by detector ``by`` at the state sample of vehicle time ``time_boot_ms``
    (mission time ``t_s``); ``motor`` 1-based where known; ``detail`` what it saw."""

    by: str
    time_boot_ms: int
    t_s: float
    motor: int | None
    detail: str

    @property
    def trusted(self) -> bool:
        """Whether a mission always acts on it (every detector but the model-free one)."""
        return self.by not in UNTRUSTED

    @property
    def motor_suffix(self) -> str:
        """``:<motor>`` when the motor is known, else "" (its flight.csv event ends so)."""
        return f":{self.motor}" if self.motor is not None else ""

    def describe(self) -> str:
        """One line for the live view and ``fly``'s output."""
        motor = f" of motor {self.motor}" if self.motor is not None else ""
        return f"failure{motor} detected at t = {self.t_s:.2f} s by {NAMES[self.by]}: {self.detail}"
