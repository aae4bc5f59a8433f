"""The autopilot's motor outputs (SERVO_OUTPUT_RAW): the collective they add up to, and a motor it stopped.

PX4 streams its outputs at 10 Hz on an onboard link. Their unit is the output driver's: PX4's SITL
ESC outputs and the built-in vehicle write the motor command 0..1 as 0..1000 with 0 for a stopped
motor; a PWM output writes microseconds, 1000..2000 with PX4's defaults (PWM_MAIN_MINn, _MAXn) and
900 for a stopped or disarmed motor (PX4 SITL's SIH). Which one a vehicle uses shows before
arming, when every motor output reads its disarmed value: :class:`MotorOutputs` learns it there.
The motors are the first outputs, in PX4's motor order (a real vehicle's actuator mapping may
place them elsewhere: then this reads the wrong outputs).

Two things are read from them: the collective command (their mean, 0..1), which the model-free
detector needs for PID_FCU, whose thrust is PX4's own; and a motor whose output the autopilot
stopped in flight while the others run, which a PX4 does only to a motor it means to stop
(``CA_FAILURE_MODE`` removing a failed one, a failure injection): the autopilot says so itself,
so it is trusted next to its verdict.
"""

from __future__ import annotations

from collections.abc import Sequence

from .findings import Finding

PWM_DISARMED_AT_LEAST = 800  # a disarmed output at or above this is PWM microseconds (PX4: 900)
PWM_MIN_US = 1000.0  # PX4's PWM_MAIN_MINn default: command 0
PWM_RANGE_US = 1000.0  # to PWM_MAIN_MAXn's default 2000: command 1
DIRECT_FULL_SCALE = 1000.0  # PX4 SITL's ESC outputs (SIM_GZ_EC_MAX) and the built-in vehicle
STOPPED_BELOW = 0.02  # a normalised output this low in flight: the motor is stopped
OTHERS_RUNNING_ABOVE = 0.1  # ... while the other motors' mean is above this
STOPPED_FOR_S = 0.3  # ... for this long (three of PX4's 10 Hz outputs)


class MotorOutputs:
    """The motor outputs of a vehicle with ``motors`` motors, normalised to 0..1 (module docstring)."""

    def __init__(self, motors: int) -> None:
        self.motors = motors
        self.pwm: bool | None = None  # unknown until a disarmed reading
        self._stopped_since: list[float | None] = [None] * motors
        self._reported = False

    def observe_disarmed(self, raw: Sequence[int]) -> None:
        """The outputs of a disarmed vehicle: their disarmed value says their unit."""
        self.pwm = max(raw[: self.motors]) >= PWM_DISARMED_AT_LEAST

    def normalised(self, raw: Sequence[int]) -> list[float]:
        """Each motor's output as a command 0..1 (PX4 SITL's 0..1000 until a disarmed reading said PWM)."""
        if self.pwm:
            return [min(1.0, max(0.0, (value - PWM_MIN_US) / PWM_RANGE_US)) for value in raw[: self.motors]]
        return [min(1.0, value / DIRECT_FULL_SCALE) for value in raw[: self.motors]]

    def check_stopped(self, t_s: float, outputs: Sequence[float], in_air: bool) -> Finding | None:
        """At vehicle time ``t_s``, ``outputs`` (normalised) of a vehicle ``in_air``: the first motor
        whose output has been stopped for :data:`STOPPED_FOR_S` while the others run, once."""
        if self._reported:
            return None
        for index, output in enumerate(outputs):
            others = (sum(outputs) - output) / max(1, len(outputs) - 1)
            if not (in_air and output < STOPPED_BELOW and others > OTHERS_RUNNING_ABOVE):
                self._stopped_since[index] = None
                continue
            since = self._stopped_since[index]
            if since is None:
                self._stopped_since[index] = t_s
            elif t_s - since >= STOPPED_FOR_S:
                self._reported = True
                return Finding(
                    index + 1, f"the autopilot stopped motor {index + 1}'s output (the others at {others:.2f})"
                )
        return None
