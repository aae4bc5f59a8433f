"""PX4's actuator failure detector: each motor's ESC current against its command, latched until disarm.

As PX4 of 2026-03 (``src/modules/commander/failure_detector/FailureDetector.cpp``
``updateMotorStatus``, the detector of PX4 main from January to March 2026; the build of
docs/px4.md "Motor failure detection" has its parameters). It runs on every new ESC telemetry
sample while FD_ACT_EN is set, armed only. Per motor, once its ESC has reported a current above
zero:

- **telemetry timeout**: no report for more than 300 ms sets the motor's bit at once (it clears
  when reports come back);
- **undercurrent**: command above FD_ACT_MOT_THR and current below
  FD_ACT_MOT_C2T·command − FD_ACT_LOW_OFF, without a timeout, continuously for FD_ACT_MOT_TOUT ms;
- **overcurrent**: current above FD_ACT_MOT_C2T·command + FD_ACT_HIGH_OFF (no command gate),
  without a timeout, for FD_ACT_MOT_TOUT ms.

The command is the allocator's normalised output 0..1 (PX4 ``actuator_motors``); NaN, a motor the
autopilot stopped on purpose, counts as 0, so an injected stop (MAV_CMD_INJECT_FAILURE motor OFF)
is never detected. The under- and overcurrent states latch ("a reaction could be to stop the
motor and that would be considered healthy again") until disarm resets them.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from sim.autopilot.hysteresis import Hysteresis
from sim.physics.airframe import ROTOR_COUNT
from sim.physics.motors import EscReport

ESC_TIMEOUT_US = 300_000  # FailureDetector.cpp: a report older than 300 ms is a telemetry timeout
FLT_EPSILON = 1.1920929e-07  # a current above this is "reported"


class FailureDetectorParams(NamedTuple):
    """PX4's FD_ACT_* parameters (failure_detector_params.c): units in the names."""

    enabled: bool = False  # FD_ACT_EN
    command_threshold: float = 0.2  # FD_ACT_MOT_THR, normalised command
    current_per_command_a: float = 35.0  # FD_ACT_MOT_C2T, A at a command of 1 ("A/%" in PX4)
    hysteresis_ms: int = 1000  # FD_ACT_MOT_TOUT
    undercurrent_offset_a: float = 10.0  # FD_ACT_LOW_OFF
    overcurrent_offset_a: float = 10.0  # FD_ACT_HIGH_OFF


class MotorFailureDetector:
    """The motor part of PX4's FailureDetector: :meth:`update` on each ESC sample; :attr:`mask`
    (bit n = motor n+1) and :attr:`motor_failure` out."""

    def __init__(self, params: FailureDetectorParams | None = None) -> None:
        self.params = params or FailureDetectorParams()
        self._has_reported_current = [False] * ROTOR_COUNT
        self._undercurrent = [Hysteresis(False) for _ in range(ROTOR_COUNT)]
        self._overcurrent = [Hysteresis(False) for _ in range(ROTOR_COUNT)]
        #: PX4 ``failure_detector_status.motor_failure_mask``.
        self.mask = 0
        #: PX4 ``failure_detector_status.fd_motor``.
        self.motor_failure = False

    def update(self, now_us: int, armed: bool, reports: tuple[EscReport, ...], commands: list[float]) -> None:
        """One new ESC sample at ``now_us``: ``reports`` in motor order, ``commands`` the
        allocator's outputs 0..1 (NaN: stopped by the autopilot)."""
        p = self.params
        if not p.enabled:
            return  # PX4 skips the whole check (the state stays as it was)
        if not armed:
            for i in range(ROTOR_COUNT):
                self._undercurrent[i].set_state_and_update(False, now_us)
                self._overcurrent[i].set_state_and_update(False, now_us)
            self.motor_failure = False
            return
        hold_us = p.hysteresis_ms * 1000
        mask = self.mask
        for i in range(ROTOR_COUNT):
            report = reports[i]
            timeout = now_us > report.timestamp_us + ESC_TIMEOUT_US
            current = report.current_a
            if current > FLT_EPSILON:
                self._has_reported_current[i] = True
            if not self._has_reported_current[i]:
                continue
            bit = 1 << i
            mask &= ~bit
            if timeout:
                mask |= bit
            command = commands[i]
            thrust = 0.0 if math.isnan(command) else abs(command)
            expected_a = thrust * p.current_per_command_a
            too_low = current < expected_a - p.undercurrent_offset_a
            too_high = current > expected_a + p.overcurrent_offset_a
            under, over = self._undercurrent[i], self._overcurrent[i]
            under.time_from_false_us = over.time_from_false_us = hold_us
            if not under.state:
                under.set_state_and_update(thrust > p.command_threshold and too_low and not timeout, now_us)
            if not over.state:
                over.set_state_and_update(too_high and not timeout, now_us)
            if under.state or over.state:
                mask |= bit
        self.mask = mask
        self.motor_failure = mask != 0
