"""PX4's health report for the motors (sim/autopilot/health.py), the events it carries
(sim/autopilot/events.py) and the actuator-failure failsafe (sim/autopilot/failsafe.py), alone and
in the vehicle (a motor failing on the vehicle's clock, FD_ACT_EN on, each COM_ACT_FAIL_ACT)."""

from __future__ import annotations

import struct

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot import events
from sim.autopilot.events import FailsafeAction, Log
from sim.autopilot.failsafe import ActuatorFailsafe, Step
from sim.autopilot.health import ALL_MODES, MOTORS_ESCS, PRESENT_WITHOUT_MOTORS, HealthChecks
from sim.autopilot.modes import FlightMode
from sim.autopilot.setpoints import TrajectorySetpoint
from sim.autopilot.state import Report
from sim.failures import ScheduledFailure
from sim.physics.motors import EscReport, FailureKind
from sim.vehicle import Vehicle, VehicleConfig

CAN_RUN = 0x0006C037  # the vehicle's modes: MANUAL ALTCTL POSCTL LOITER RTL OFFBOARD STAB TAKEOFF LAND


def test_event_ids_and_log_levels_are_those_of_the_px4_build():
    # all_events.json.xz of the PX4 SITL build of 2026-03 (component 1), and EVENTs it sent.
    assert events.MOTOR_FAILURE == 0x010A2B6F
    assert events.ARMING_CHECK_SUMMARY == 0x01A893E0 and events.HEALTH_SUMMARY == 0x011D3727
    assert events.ESC_OFFLINE == 0x01DE429E and events.ESC_TELEMETRY_MISSING == 0x018C4019
    assert (events.FAILSAFE, events.FAILSAFE_HOLD, events.FAILSAFE_WARN) == (0x01DEDBD0, 0x0144B3E0, 0x01CA98D9)
    assert events.log_levels(Log.CRITICAL) == 0x22 and events.log_levels(Log.CRITICAL, Log.WARNING) == 0x42
    assert events.log_levels(Log.PROTOCOL) == 0x88


def esc_reports(time_us: int, offline: tuple[int, ...] = ()) -> tuple[EscReport, ...]:
    return tuple(EscReport(time_us, 6500, 16.0, 3.4, 30.0, i not in offline) for i in range(6))


def test_a_motor_failure_is_reported_with_px4s_events_and_text():
    report = Report()
    checks = HealthChecks(report)
    checks.run(2_000_000, True, CAN_RUN, esc_reports(1_980_000), False, False)
    assert [e.id for e in report.pop_events()] == [events.ARMING_CHECK_SUMMARY, events.HEALTH_SUMMARY]
    assert checks.present == PRESENT_WITHOUT_MOTORS | MOTORS_ESCS and checks.error == 0
    checks.run(5_000_000, True, CAN_RUN, esc_reports(4_980_000), True, False)
    assert report.pop_texts() == [(mavlink.MAV_SEVERITY_CRITICAL, "Preflight Fail: Motor failure detected")]
    arming, motor, health = report.pop_events()
    # As PX4 sent them: no mode can arm any more, the failure blocks all modes (0xffffffff) on
    # component 8 (motors/ESCs), the health summary shows component 8 present and in error.
    assert arming.arguments == struct.pack("<BIIII", 0, 0, 0, 0, CAN_RUN) and arming.log_levels == 0x88
    assert (motor.id, motor.log_levels, motor.arguments) == (events.MOTOR_FAILURE, 0x22, bytes.fromhex("ffffffff08"))
    assert health.arguments == struct.pack("<BIII", 0, 0x3802190A, MOTORS_ESCS, 0)
    assert motor.time_boot_ms == 5000
    assert checks.arming_blocked == ALL_MODES and checks.can_arm(CAN_RUN) == 0


def test_reports_go_out_on_a_change_at_most_every_2_s_unless_forced():
    report = Report()
    checks = HealthChecks(report)
    checks.run(2_000_000, True, CAN_RUN, esc_reports(2_000_000), False, False)
    report.pop_events()
    checks.run(2_100_000, True, CAN_RUN, esc_reports(2_100_000), False, False)
    assert report.pop_events() == []  # nothing changed
    checks.run(2_500_000, True, CAN_RUN, esc_reports(2_500_000, offline=(2,)), False, False)
    assert report.pop_events() == [] and checks.error == MOTORS_ESCS  # changed, but within 2 s
    checks.run(3_900_000, True, CAN_RUN, esc_reports(3_900_000, offline=(2,)), False, False)
    assert report.pop_events() == []
    checks.run(4_000_000, True, CAN_RUN, esc_reports(4_000_000, offline=(2,)), False, False)
    assert [e.id for e in report.pop_events()] == [
        events.ARMING_CHECK_SUMMARY,
        events.ESC_OFFLINE,
        events.HEALTH_SUMMARY,
    ]
    assert report.pop_texts() == [(mavlink.MAV_SEVERITY_CRITICAL, "ESC3 offline. Land now!\t")]
    checks.run(4_050_000, False, CAN_RUN, esc_reports(4_050_000, offline=(2,)), False, False, force=True)
    assert len(report.pop_events()) == 3 and report.pop_texts() == [(mavlink.MAV_SEVERITY_CRITICAL, "ESC3 offline. \t")]
    # Without COM_ARM_CHK_ESCS an offline ESC is a health failure that does not block arming.
    assert checks.arming_blocked == 0


def test_esc_checks_with_com_arm_chk_escs():
    report = Report()
    checks = HealthChecks(report)
    checks.run(2_000_000, False, CAN_RUN, None, False, True)
    assert checks.error == 0 and checks.present == PRESENT_WITHOUT_MOTORS  # PWM ESCs: nothing present
    checks.run(5_100_000, False, CAN_RUN, None, False, True)  # 5 s after boot: telemetry missing
    assert checks.error == MOTORS_ESCS and checks.arming_blocked == ALL_MODES
    assert (mavlink.MAV_SEVERITY_CRITICAL, "Preflight Fail: ESC telemetry missing") in report.pop_texts()
    assert events.ESC_TELEMETRY_MISSING in [e.id for e in report.pop_events()]
    checks.run(5_200_000, False, CAN_RUN, esc_reports(5_200_000, offline=(0,)), False, True)
    assert checks.arming_blocked == ALL_MODES  # with COM_ARM_CHK_ESCS an offline ESC blocks arming
    # Telemetry older than 700 ms is no telemetry.
    checks.run(6_000_000, False, CAN_RUN, esc_reports(5_200_000), False, False)
    assert checks.present == PRESENT_WITHOUT_MOTORS


def test_the_failsafe_actions_and_the_hold_before_land_or_return():
    assert ActuatorFailsafe().on_motor_failure(0, 0, 5.0) == Step(FailsafeAction.WARN, None)
    assert ActuatorFailsafe().on_motor_failure(0, 1, 5.0) == Step(FailsafeAction.HOLD, None)
    assert ActuatorFailsafe().on_motor_failure(0, 4, 5.0) == Step(FailsafeAction.TERMINATE, None)
    assert ActuatorFailsafe().on_motor_failure(0, 9, 5.0) == Step(FailsafeAction.WARN, None)
    failsafe = ActuatorFailsafe()
    assert failsafe.on_motor_failure(1_000_000, 2, 5.0) == Step(FailsafeAction.LAND, 5)
    assert failsafe.holding and failsafe.update(5_999_999) is None
    assert failsafe.update(6_000_000) == Step(FailsafeAction.LAND, None) and not failsafe.holding
    assert ActuatorFailsafe().on_motor_failure(0, 3, 0.0) == Step(FailsafeAction.RTL, None)  # no delay
    cancelled = ActuatorFailsafe()
    cancelled.on_motor_failure(0, 3, 5.0)
    cancelled.cancel()
    assert cancelled.update(10_000_000) is None


NAN = float("nan")
HOLD_5M = TrajectorySetpoint((0.0, 0.0, -5.0), (NAN, NAN, NAN), (NAN, NAN, NAN), NAN, NAN)


def fly_with_failure(action: int, kind: FailureKind = FailureKind.STOP, **params: float):
    """Hover at 5 m in OFFBOARD, motor 1 fails (``kind``) 8 s after arming, FD_ACT_EN on and
    COM_ACT_FAIL_ACT ``action``; returns per 20 ms (time s, mode, MAV_STATE, texts, event ids)."""
    config = VehicleConfig(
        noise=False,
        params={"FD_ACT_EN": 1, "COM_ACT_FAIL_ACT": action, **params},
        failures=(ScheduledFailure(1, kind, 8.0),),
    )
    v = Vehicle(config)
    for _ in range(600):
        v.set_offboard_setpoint(HOLD_5M)
        v.step()
    assert v.set_mode(FlightMode.OFFBOARD) == 0 and v.arm() == 0
    arm_s = v.time_us / 1e6
    log = []
    for k in range(12_000):
        if k % 10 == 0:
            v.set_offboard_setpoint(HOLD_5M)
        v.step()
        if k % 10 == 9:
            t = v.telemetry()
            log.append((t.time_us / 1e6 - arm_s, t.mode, t.system_status, v.pop_status_texts(), v.pop_events(), t))
    return log, v


def first(log, predicate):
    return next(row for row in log if predicate(row))


@pytest.mark.parametrize(
    ("action", "mode_after_s", "texts"),
    [
        (0, [(5.0, FlightMode.OFFBOARD)], []),
        (1, [(0.1, FlightMode.AUTO_LOITER)], ["Failsafe activated\t"]),
        (
            2,
            [(0.1, FlightMode.AUTO_LOITER), (4.9, FlightMode.AUTO_LOITER), (5.1, FlightMode.AUTO_LAND)],
            ["Failsafe activated: entering Hold for 5 seconds\t", "Failsafe activated\t"],
        ),
        (3, [(0.1, FlightMode.AUTO_LOITER), (5.1, FlightMode.AUTO_RTL)], None),
    ],
)
def test_a_motor_that_stops_unannounced_is_detected_and_com_act_fail_act_applies(action, mode_after_s, texts):
    log, vehicle = fly_with_failure(action)
    detected = first(
        log, lambda row: (mavlink.MAV_SEVERITY_CRITICAL, "Preflight Fail: Motor failure detected") in row[3]
    )
    # Failure at 8.0 s; undercurrent held FD_ACT_MOT_TOUT = 1000 ms on 50 Hz samples.
    assert 9.0 <= detected[0] <= 9.05
    assert events.MOTOR_FAILURE in [e.id for e in detected[4]]
    assert not detected[5].motors_healthy and detected[5].health_blocks_arming
    # Only the vehicle's own log says when the rotor went; nothing on MAVLink did until detection.
    assert vehicle.pop_log_lines() == ["sim: motor 1 stopped (kind stop) at t=9.200 s, 8.000 s after arming"]
    assert [row[3] for row in log if 7.9 < row[0] < detected[0]] == [[]] * len(
        [r for r in log if 7.9 < r[0] < detected[0]]
    )
    after = [row for row in log if row[0] >= detected[0]]
    failsafe_events = [
        e for row in after for e in row[4] if e.id in (events.FAILSAFE, events.FAILSAFE_HOLD, events.FAILSAFE_WARN)
    ]
    failsafe_texts = [text for row in after for _, text in row[3] if text.startswith("Failsafe")]
    for delay_s, mode in mode_after_s:
        row = first(after, lambda r, d=delay_s: r[0] >= detected[0] + d)
        assert row[1] == mode, (delay_s, row[1])
        assert row[2] == (mavlink.MAV_STATE_ACTIVE if action == 0 else mavlink.MAV_STATE_CRITICAL)
    if action == 0:
        assert [(e.id, e.log_levels) for e in failsafe_events] == [(events.FAILSAFE_WARN, 0x44)]
        assert failsafe_events[0].arguments == struct.pack("<I", FlightMode.OFFBOARD.custom_mode)
    if texts is not None:
        assert failsafe_texts == texts


def test_failsafe_arguments_name_the_users_mode_the_action_and_the_delay():
    log, _ = fly_with_failure(2)
    emitted = [e for row in log for e in row[4] if e.id in (events.FAILSAFE, events.FAILSAFE_HOLD)]
    offboard = FlightMode.OFFBOARD.custom_mode
    assert [(e.id, e.log_levels, e.arguments) for e in emitted] == [
        (events.FAILSAFE_HOLD, 0x42, struct.pack("<IBH", offboard, FailsafeAction.LAND, 5)),
        (events.FAILSAFE, 0x42, struct.pack("<IB", offboard, FailsafeAction.LAND)),
    ]
    assert emitted[1].time_boot_ms - emitted[0].time_boot_ms == 5000


def test_terminate_reports_flight_termination_and_cuts_the_motors_only_without_the_circuit_breaker():
    log, _ = fly_with_failure(4)
    end = log[-1]
    assert end[2] == mavlink.MAV_STATE_FLIGHT_TERMINATION and end[5].true_position_ned_m[2] < -3.0  # breaker: flies on
    log, _ = fly_with_failure(4, CBRK_FLIGHTTERM=0)
    end = log[-1]
    assert end[2] == mavlink.MAV_STATE_FLIGHT_TERMINATION and end[5].motor_outputs == (0.0,) * 6
    assert end[5].true_position_ned_m[2] == 0.0  # it fell


def test_ca_failure_mode_1_takes_the_detected_motor_out_of_the_allocation():
    log, _ = fly_with_failure(0, CA_FAILURE_MODE=1)
    detected = first(log, lambda row: not row[5].motors_healthy)
    before = first(log, lambda row: row[0] >= detected[0] - 0.1)[5]
    assert before.motor_outputs[0] > 0.5  # the dead rotor, commanded up by the unchanged allocation
    after = log[-1][5]
    assert after.motor_outputs[0] == 0.0  # removed: stopped on purpose
    assert abs(after.true_position_ned_m[2] + 5.0) < 0.3  # and the five others hold the hover


def test_a_lost_propeller_and_a_dead_esc_are_detected_too():
    log, _ = fly_with_failure(0, FailureKind.PROP)
    assert 9.0 <= first(log, lambda row: not row[5].motors_healthy)[0] <= 9.05
    # A dead ESC: "ESC1 offline" at the next sample, and the detector's telemetry timeout 300 ms later.
    log, _ = fly_with_failure(0, FailureKind.ESC)
    offline = first(log, lambda row: any("ESC1 offline" in text for _, text in row[3]))
    assert 8.0 <= offline[0] <= 8.03
    texts = [text for row in log for _, text in row[3]]
    assert "Preflight Fail: Motor failure detected" in texts
