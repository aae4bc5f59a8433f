"""PX4's actuator failure detector as the 2026-03 build has it (sim/autopilot/failure_detector.py)."""

from __future__ import annotations

import math

from sim.autopilot.failure_detector import FailureDetectorParams, MotorFailureDetector
from sim.physics.airframe import ROTOR_COUNT
from sim.physics.motors import EscReport

ON = FailureDetectorParams(enabled=True)  # PX4's defaults otherwise: 0.2, 35 A, 1000 ms, 10 A, 10 A
SAMPLE_US = 20_000


def reports(time_us: int, currents: list[float], stale: dict[int, int] | None = None) -> tuple[EscReport, ...]:
    """Six reports at ``time_us`` with ``currents``; ``stale`` maps a motor index to an older timestamp."""
    stale = stale or {}
    return tuple(EscReport(stale.get(i, time_us), 6000, 16.0, c, 30.0, True) for i, c in enumerate(currents))


def run(detector, start_us, end_us, currents, commands, armed=True, stale=None):
    """Samples every 20 ms from ``start_us`` up to ``end_us`` (inclusive); returns the time the
    detector first flagged a motor, or None."""
    first = None
    for t in range(start_us, end_us + 1, SAMPLE_US):
        detector.update(t, armed, reports(t, currents, stale), commands)
        if detector.motor_failure and first is None:
            first = t
    return first


def test_undercurrent_trips_after_fd_act_mot_tout_and_latches_until_disarm():
    detector = MotorFailureDetector(ON)
    hover = [9.0] * ROTOR_COUNT  # about what a motor draws at 0.45 (docs/vehicle.md)
    commands = [0.75] + [0.45] * 5  # the dead rotor commanded up by the allocator
    assert run(detector, 0, 1_000_000, [20.0, *hover[1:]], commands) is None
    # Motor 1 stops at 1.02 s: 0 A < 35 A x 0.75 - 10 A.
    dead = [0.0, *hover[1:]]
    assert run(detector, 1_020_000, 2_000_000, dead, commands) is None  # 980 ms
    assert run(detector, 2_020_000, 2_020_000, dead, commands) == 2_020_000  # 1000 ms: strictly "held for"
    assert detector.mask == 0b1
    # Latched: a current that looks healthy again (or a stopped output) does not clear it.
    run(detector, 2_040_000, 3_000_000, [20.0, *hover[1:]], [math.nan, *commands[1:]])
    assert detector.motor_failure and detector.mask == 0b1
    detector.update(3_020_000, False, reports(3_020_000, dead), commands)  # disarm resets
    assert not detector.motor_failure
    assert run(detector, 3_040_000, 3_500_000, [20.0, *hover[1:]], commands) is None
    assert detector.mask == 0


def test_no_undercurrent_below_the_command_threshold_or_for_a_stopped_output():
    detector = MotorFailureDetector(ON)
    run(detector, 0, 100_000, [3.4] * ROTOR_COUNT, [0.25] * ROTOR_COUNT)
    # 0 A at a 0.25 command: 35 x 0.25 - 10 < 0, never "too low" with PX4's defaults.
    assert run(detector, 120_000, 3_000_000, [0.0] + [3.4] * 5, [0.25] * ROTOR_COUNT) is None
    # NaN (stopped on purpose, e.g. MAV_CMD_INJECT_FAILURE motor OFF) counts as no command.
    assert run(detector, 3_020_000, 6_000_000, [0.0] + [3.4] * 5, [math.nan] + [0.25] * 5) is None
    low = MotorFailureDetector(ON._replace(command_threshold=0.9))
    run(low, 0, 100_000, [3.4] * ROTOR_COUNT, [0.8] * ROTOR_COUNT)
    assert run(low, 120_000, 3_000_000, [0.0] + [3.4] * 5, [0.8] * ROTOR_COUNT) is None


def test_overcurrent_trips_without_a_command_gate():
    detector = MotorFailureDetector(ON)
    assert run(detector, 0, 2_000_000, [11.0] + [1.0] * 5, [0.0] * ROTOR_COUNT) == 1_000_000
    assert detector.mask == 0b1


def test_a_telemetry_timeout_flags_at_once_and_clears_when_reports_return():
    detector = MotorFailureDetector(ON)
    run(detector, 0, 100_000, [4.0] * ROTOR_COUNT, [0.25] * ROTOR_COUNT)
    # ESC 3 stops reporting at 100 ms: flagged once its report is more than 300 ms old.
    assert run(detector, 120_000, 1_000_000, [4.0] * ROTOR_COUNT, [0.25] * ROTOR_COUNT, stale={2: 100_000}) == 420_000
    assert detector.mask == 0b100
    run(detector, 1_020_000, 1_020_000, [4.0] * ROTOR_COUNT, [0.25] * ROTOR_COUNT)
    assert not detector.motor_failure  # the timeout does not latch


def test_an_esc_is_checked_only_once_it_has_reported_a_current():
    detector = MotorFailureDetector(ON)
    # ESC 1 never reports current (a sensorless ESC): neither its timeout nor its undercurrent counts.
    never = [0.0] + [20.0] * 5
    assert run(detector, 0, 3_000_000, never, [0.75] * ROTOR_COUNT, stale={0: 0}) is None


def test_disabled_it_does_nothing_and_keeps_its_state():
    detector = MotorFailureDetector(FailureDetectorParams(enabled=False))
    assert run(detector, 0, 3_000_000, [0.0] * ROTOR_COUNT, [0.9] * ROTOR_COUNT) is None
    detector.params = ON
    run(detector, 0, 100_000, [20.0] * ROTOR_COUNT, [0.75] * ROTOR_COUNT)
    run(detector, 120_000, 1_200_000, [0.0] + [20.0] * 5, [0.75] * ROTOR_COUNT)
    assert detector.motor_failure
    detector.params = FailureDetectorParams(enabled=False)
    detector.update(1_220_000, False, reports(1_220_000, [0.0] * ROTOR_COUNT), [0.0] * ROTOR_COUNT)
    assert detector.motor_failure  # PX4 skips the check altogether, disarm included
