"""Unannounced failures on the vehicle's clock (sim/failures.py; ``python -m sim --failure``)."""

from __future__ import annotations

import pytest

from sim.autopilot.modes import FlightMode
from sim.autopilot.setpoints import AttitudeSetpoint
from sim.failures import FailureSchedule, ScheduledFailure, parse_failure
from sim.physics.motors import FailureKind
from sim.vehicle import Vehicle, VehicleConfig


def test_the_option_parses_in_any_order():
    assert parse_failure("motor=1,kind=stop,after_arm_s=12.5") == ScheduledFailure(1, FailureKind.STOP, 12.5)
    assert parse_failure(" after_arm_s=0 , kind=esc, motor=6") == ScheduledFailure(6, FailureKind.ESC, 0.0)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("motor=1,kind=stop", "missing after_arm_s"),
        ("motor=7,kind=stop,after_arm_s=1", "motor must be 1-6, not 7"),
        ("motor=x,kind=stop,after_arm_s=1", "motor must be an integer 1-6, not 'x'"),
        ("motor=1,kind=fire,after_arm_s=1", "kind must be stop|prop|esc, not 'fire'"),
        ("motor=1,kind=stop,after_arm_s=-1", "after_arm_s must be >= 0 s"),
        ("motor=1,kind=stop,after_arm_s=nan", "after_arm_s must be >= 0 s"),
        ("motor=1,kind=stop,after_arm_s=soon", "after_arm_s must be a number of seconds, not 'soon'"),
        ("motor=1,motor=2,kind=stop,after_arm_s=1", "motor given twice"),
        ("motor=1,kind=stop,after_arm_s=1,when=now", "unknown key 'when'"),
        ("motor 1", "expected motor=N,kind=stop|prop|esc,after_arm_s=S, not 'motor 1'"),
    ],
)
def test_bad_options_say_what_is_wrong(text, reason):
    with pytest.raises(ValueError, match=reason.replace("|", r"\|").replace("(", r"\(")):
        parse_failure(text)


def test_the_schedule_hands_out_each_failure_once_in_time_order():
    schedule = FailureSchedule((ScheduledFailure(2, FailureKind.PROP, 3.0), ScheduledFailure(1, FailureKind.STOP, 1.0)))
    assert schedule
    assert schedule.take_due(999_999) == []
    assert schedule.take_due(1_000_000) == [ScheduledFailure(1, FailureKind.STOP, 1.0)]
    assert schedule.take_due(5_000_000) == [ScheduledFailure(2, FailureKind.PROP, 3.0)]
    assert not schedule and schedule.take_due(9_000_000) == []


def test_the_vehicle_fails_the_rotor_at_the_time_after_its_first_arming():
    config = VehicleConfig(noise=False, failures=(ScheduledFailure(3, FailureKind.STOP, 2.5),))
    v = Vehicle(config)
    hover = v.params.get("MPC_THR_HOVER")
    for _ in range(5000):  # 10 s disarmed: the clock starts at arming, not at boot
        v.set_offboard_setpoint(AttitudeSetpoint((1.0, 0.0, 0.0, 0.0), 0.0, hover))
        v.step()
    assert v.set_mode(FlightMode.OFFBOARD) == 0 and v.arm() == 0
    arm_us = v.time_us
    failed_at = None
    for _ in range(2000):
        v.set_offboard_setpoint(AttitudeSetpoint((1.0, 0.0, 0.0, 0.0), 0.0, 0.4))
        v.step()
        if failed_at is None and v.telemetry().motor_failed[2]:
            failed_at = v.time_us
    assert failed_at == arm_us + 2_500_000
    assert v.pop_log_lines() == [f"sim: motor 3 stopped (kind stop) at t={failed_at / 1e6:.3f} s, 2.500 s after arming"]
    t = v.telemetry()
    # Unannounced: no text, and the autopilot keeps commanding the motor (its output is not 0).
    assert not any("motor 3" in text for _, text in v.pop_status_texts())
    assert t.motor_outputs[2] > 0.0 and t.esc_reports is not None and t.esc_reports[2].rpm == 0
