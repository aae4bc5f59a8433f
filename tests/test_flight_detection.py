"""The failure detectors on their own, fed message sequences: PX4's verdict, the motor outputs, the
ESC telemetry and the model-free detector, each returning what it found once and nothing before.

The sequences are what the vehicle sends (PX4's texts and events as docs/px4.md records them,
ESC reports as the built-in vehicle's motor model gives them) and what a flight's estimate does
(the vertical dynamics of a multirotor whose thrust falls short of the command); the monitor is
fed a real VehicleStatus and real pymavlink messages.
"""

from __future__ import annotations

import math
import struct

import pytest
from pymavlink.dialects.v20 import common as mavlink

from annpd_cli.flight.detection import FailureMonitor
from annpd_cli.flight.detection.esc import HOLD_S, EscCheck
from annpd_cli.flight.detection.model_free import DRIFT_MPS2, G_MPS2, HoverCollective, ThrustResidual
from annpd_cli.flight.detection.monitor import thrust_axis
from annpd_cli.flight.detection.outputs import STOPPED_FOR_S, MotorOutputs
from annpd_cli.flight.detection.verdict import Px4Verdict, event_finding, text_finding
from annpd_cli.link.telemetry import EscReport, VehicleEvent, VehicleStatus
from annpd_cli.state import Estimate

HEALTH_ARGS = struct.pack("<IB", 0xFFFFFFFF, 8)  # all modes, the motors/ESCs component


@pytest.mark.parametrize(
    "text, motor",
    [
        ("Preflight Fail: Motor failure detected", None),  # PX4 of 2026-03, measured
        ("Motor failure: Motor 3 undercurrent detected\t", 3),
        ("Motor failure: Motor 5 overcurrent detected\t", 5),
        ("ESC2 ESC4 offline. Land now!\t", 2),
        ("Motor 6 not spinning after arming\t", 6),
        ("ESC1: over current. Land now! \t", 1),
    ],
)
def test_px4s_texts_of_a_failed_motor_are_its_verdict(text, motor):
    finding = text_finding(text)
    assert finding is not None and finding.motor == motor


@pytest.mark.parametrize(
    "text", ["Failure injected: motor 1 off", "Failsafe activated\t", "Takeoff detected", "ESC telemetry missing"]
)
def test_other_texts_are_not(text):
    assert text_finding(text) is None


def test_px4s_events_name_the_motor_after_the_health_arguments():
    undercurrent = VehicleEvent(0x01625319, 1000, 0x22, HEALTH_ARGS + bytes([4]) + bytes(34))
    assert event_finding(undercurrent).motor == 4
    unnamed = VehicleEvent(0x010A2B6F, 1000, 0x22, HEALTH_ARGS + bytes(35))  # check_failure_detector_motor
    assert event_finding(unnamed).motor is None
    assert event_finding(VehicleEvent(0x01CA98D9, 1000, 0x44, bytes(40))) is None  # a failsafe warning


def test_the_verdict_reads_only_what_came_during_the_mission_each_once():
    verdict = Px4Verdict()
    texts = [(2, "Preflight Fail: Motor failure detected")]  # before arming: not this flight's
    verdict.begin(len(texts), 0)
    assert verdict.check_texts(texts) is None
    texts += [(6, "Takeoff detected"), (2, "Preflight Fail: Motor failure detected")]
    assert verdict.check_texts(texts) is not None and verdict.check_texts(texts) is None
    bit = mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    assert verdict.check_health(bit, bit, bit) is None  # healthy at first
    assert verdict.check_health(bit, bit, 0).detail == "SYS_STATUS: MOTOR_OUTPUTS unhealthy"
    assert verdict.check_health(bit, bit, 0) is None  # once


def test_unhealthy_from_the_start_is_not_a_failure_of_this_flight():
    verdict = Px4Verdict()
    bit = mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    assert verdict.check_health(bit, bit, 0) is None and verdict.check_health(bit, bit, 0) is None
    assert verdict.check_health(0, 0, 0) is None  # no ESC telemetry: not present, nothing to say


def test_motor_outputs_say_their_unit_before_arming_and_a_stopped_one_in_flight():
    pwm = MotorOutputs(6)
    pwm.observe_disarmed([900] * 6 + [0] * 10)
    assert pwm.normalised([1330] * 6 + [0] * 10) == pytest.approx([0.33] * 6)
    direct = MotorOutputs(6)
    direct.observe_disarmed([0] * 16)
    assert direct.normalised([250] * 6) == pytest.approx([0.25] * 6)
    outputs = [0.0, 0.3, 0.25, 0.3, 0.25, 0.3]
    assert direct.check_stopped(10.0, outputs, in_air=False) is None  # on the ground: nothing
    assert direct.check_stopped(10.0, outputs, in_air=True) is None
    assert direct.check_stopped(10.0 + STOPPED_FOR_S - 0.1, outputs, in_air=True) is None
    finding = direct.check_stopped(10.0 + STOPPED_FOR_S, outputs, in_air=True)
    assert finding is not None and finding.motor == 1
    assert direct.check_stopped(11.0, outputs, in_air=True) is None  # once
    idle = MotorOutputs(6)
    assert idle.check_stopped(1.0, [0.0] * 6, True) is None and idle.check_stopped(2.0, [0.0] * 6, True) is None


def _hover_reports(rpm: float = 6600.0, seed: int = 0) -> list[EscReport]:
    """Six ESCs of a healthy hover: rpm within 10 % of each other, current ∝ rpm³ (the load)."""
    spread = [1.0, 1.05, 0.95, 1.08, 0.93, 1.02]
    reports = []
    for k in range(6):
        r = rpm * spread[(k + seed) % 6]
        reports.append(EscReport(0, round(r), 3.4 * (r / 6600.0) ** 3, True))
    return reports


def _run_escs(check: EscCheck, reports_at, t0_s: float, t1_s: float, in_air: bool = True):
    """Feed ``reports_at(t)`` at 10 Hz from ``t0_s`` to ``t1_s``; the first finding and its time."""
    t_s = t0_s
    while t_s <= t1_s + 1e-9:
        reports = reports_at(t_s)
        for report in reports:
            report.time_us = round(t_s * 1e6)
        finding = check.check(t_s, reports, in_air)
        if finding is not None:
            return finding, t_s
        t_s = round(t_s + 0.1, 6)
    return None, None


def test_healthy_escs_say_nothing_and_a_stopped_motor_is_found_within_the_hold():
    check = EscCheck(6)
    assert _run_escs(check, lambda t: _hover_reports(seed=int(t * 10)), 0.0, 5.0) == (None, None)

    def stopped_at_6(t_s: float) -> list[EscReport]:
        reports = _hover_reports(seed=int(t_s * 10))
        if t_s >= 6.0:
            reports[2] = EscReport(0, 0, 0.0, True)
        return reports

    finding, t_s = _run_escs(check, stopped_at_6, 5.1, 8.0)
    assert finding is not None and finding.motor == 3 and "stopped" in finding.detail
    assert 6.0 + HOLD_S <= t_s <= 6.0 + HOLD_S + 0.1


def test_a_lost_propeller_spins_up_unloaded():
    check = EscCheck(6)

    def prop_lost(t_s: float) -> list[EscReport]:
        reports = _hover_reports()
        if t_s >= 2.0:
            reports[0] = EscReport(0, 10_800, 0.45, True)  # the motor model's: faster, no-load current
        return reports

    finding, t_s = _run_escs(check, prop_lost, 0.0, 4.0)
    assert finding is not None and finding.motor == 1 and "unloaded" in finding.detail and t_s <= 2.3


def test_an_esc_that_goes_offline_is_found_at_once_and_one_gone_silent_after_the_timeout():
    offline = EscCheck(6)

    def gone(t_s: float) -> list[EscReport]:
        reports = _hover_reports()
        if t_s >= 1.0:
            reports[5] = EscReport(0, 0, 0.0, False)
        return reports

    finding, t_s = _run_escs(offline, gone, 0.0, 2.0)
    assert finding is not None and finding.motor == 6 and "offline" in finding.detail and t_s == 1.0
    silent = EscCheck(6)
    reports = _hover_reports()
    assert silent.check(0.0, reports, True) is None
    for t_s in (0.1, 0.2, 0.3, 0.4):
        for number, report in enumerate(reports):
            report.time_us = round(t_s * 1e6) if number != 4 else 0  # ESC 5's last report stays at 0
        finding = silent.check(t_s, reports, True)
    assert finding is not None and finding.motor == 5 and "silent" in finding.detail


def test_on_the_ground_or_before_a_motor_has_turned_nothing_is_judged():
    check = EscCheck(6)
    stopped = _hover_reports()
    stopped[1] = EscReport(0, 0, 0.0, True)  # never turned: not yet heard
    assert _run_escs(check, lambda t: [EscReport(r.time_us, r.rpm, r.current_a) for r in stopped], 0.0, 2.0) == (
        None,
        None,
    )
    assert _run_escs(EscCheck(6), lambda t: _hover_reports(rpm=500.0), 0.0, 2.0, in_air=False) == (None, None)


class _Vertical:
    """A vehicle's vertical dynamics at 50 Hz, fed to ``residual``: the command at ``ratio`` times
    the hover collective 0.3, the thrust ``1 - shortfall`` of what it commands, tilted 30° into a
    motion at ``speed_mps`` (the rotor drag lifting it by 0.28/s·√ratio·(v·t̂)·cosθ)."""

    def __init__(self, residual: ThrustResidual) -> None:
        self.residual = residual
        self.t_s = 0.0
        self.v_up = 0.0

    def fly(self, seconds: float, ratio: float = 1.0, shortfall: float = 0.0, speed_mps: float = 0.0) -> float | None:
        """The time of the sample at which it detects, or None."""
        tilt = math.radians(30.0) if speed_mps else 0.0
        along, cos = speed_mps * math.sin(tilt), math.cos(tilt)
        ratio = ratio / cos  # the command that holds the altitude when tilted, times ``ratio``
        lift = 0.28 * math.sqrt(ratio) * along * cos
        accel = G_MPS2 * (ratio * (1.0 - shortfall) * cos - 1.0) + lift
        end_s = self.t_s + seconds
        while self.t_s < end_s - 1e-9:
            if self.residual.update(self.t_s, self.v_up, cos, along, ratio * 0.3, 0.3, True):
                return self.t_s
            self.v_up += accel * 0.02
            self.t_s = round(self.t_s + 0.02, 6)
        return None


def test_the_model_free_detector_finds_a_rotor_lost_within_a_second_and_no_manoeuvre():
    flight = _Vertical(ThrustResidual())
    assert flight.fly(5.0) is None and flight.fly(2.0, ratio=1.4) is None and flight.fly(2.0, ratio=0.7) is None
    assert flight.residual.peak_mps == pytest.approx(0.0, abs=1e-9)
    # A sixth of the thrust gone while the controller holds the command: 1.6 m/s², within the drift.
    assert flight.fly(5.0, shortfall=1.0 / 6.0) is None and G_MPS2 / 6.0 < DRIFT_MPS2
    # ... and once it raises the command by a third, as it does: found.
    t_s = flight.fly(5.0, ratio=1.35, shortfall=1.0 / 6.0)
    assert t_s is not None and t_s - 14.0 < 5.0
    sharp = _Vertical(ThrustResidual())  # a Y6 arm's rotor and the attitude loop's answer to it
    sharp.fly(10.0)
    t_s = sharp.fly(5.0, ratio=1.3, shortfall=0.35)
    assert t_s is not None and t_s - 10.0 < 0.5


def test_the_model_free_detector_learns_the_rotor_drag_of_fast_flight():
    flight = _Vertical(ThrustResidual())
    assert flight.fly(20.0, speed_mps=15.0) is None
    assert flight.residual.drag_per_s == pytest.approx(0.28, rel=1e-6)
    learnt = flight.fly(5.0, ratio=1.3, shortfall=0.35, speed_mps=15.0)
    assert learnt is not None and learnt - 20.0 < 0.5
    naive = _Vertical(ThrustResidual(learn_drag=False))  # without the drag: fast flight hides the deficit
    naive.fly(20.0, speed_mps=15.0)
    late = naive.fly(5.0, ratio=1.3, shortfall=0.35, speed_mps=15.0)
    assert late is None or late - 20.0 > learnt - 20.0


def test_the_model_free_detector_takes_the_hover_thrust_a_second_late_and_rests_on_the_ground():
    residual = ThrustResidual()
    hover, v_up = 0.3, 0.0
    for step in range(200):
        t_s = step * 0.02
        # From 2 s the command gives two thirds of the lift, and an estimator that learnt it at
        # once says so: only the hover thrust of a second before shows the deficit.
        learnt = hover * 1.5 if t_s >= 2.0 else hover
        accel = 0.0 if t_s < 2.0 else G_MPS2 * (1.0 / 1.5 - 1.0)
        found = residual.update(t_s, v_up, 1.0, 0.0, hover, learnt, True)
        v_up += accel * 0.02
        if found:
            break
    assert residual.detected and 2.0 < t_s < 3.0
    grounded = ThrustResidual()
    for step in range(100):  # on the ground: the command says climb, the ground says no
        assert not grounded.update(step * 0.02, 0.0, 1.0, 0.0, 0.6, 0.3, active=False)
    assert grounded.sum_mps == 0.0


def test_the_hover_collective_of_pid_fcu_is_learnt_in_slow_steady_flight_only():
    hover = HoverCollective()
    for step in range(500):
        hover.update(step * 0.02, 0.25, 1.0, 0.0, 0.0, hold=False)
    assert hover.value == pytest.approx(0.25)
    for step in range(500, 600):  # fast flight: not learnt there
        hover.update(step * 0.02, 0.4, 0.8, 0.0, 12.0, hold=False)
    assert hover.value == pytest.approx(0.25)
    for step in range(600, 700):  # a deficit building up: held
        hover.update(step * 0.02, 0.35, 1.0, 0.0, 0.0, hold=True)
    assert hover.value == pytest.approx(0.25)


def test_the_thrust_axis_of_a_pitched_vehicle():
    pitch = math.radians(20.0)  # nose down (FRD): the thrust axis leans north
    q = (math.cos(pitch / 2), 0.0, -math.sin(pitch / 2), 0.0)
    assert thrust_axis(q) == pytest.approx((math.sin(pitch), 0.0, -math.cos(pitch)))


def test_the_monitor_stamps_each_detectors_first_finding_once(tmp_path):
    status = VehicleStatus(armed=True, landed_state=mavlink.MAV_LANDED_STATE_IN_AIR)
    messages: dict[str, mavlink.MAVLink_message] = {}
    monitor = FailureMonitor(status, messages)
    status.status_texts.append((2, "Preflight Fail: Motor failure detected"))  # before the mission
    monitor.begin(6, 0.0)
    here = Estimate(20.0, (0.0, 0.0, -3.0), (0.0, 0.0, 0.0))
    tokens: list[str] = []
    assert monitor.update(5.0, here, 0.25, 0.25, True, tokens) == [] and tokens == []
    status.events.append(VehicleEvent(0x01625319, 20_000, 0x22, HEALTH_ARGS + bytes([2])))
    status.status_texts.append((2, "Motor failure: Motor 2 undercurrent detected\t"))
    found = monitor.update(5.02, Estimate(20.02, (0.0, 0.0, -3.0), (0.0, 0.0, 0.0)), 0.25, 0.25, True, tokens)
    assert [(d.by, d.motor, d.t_s, d.time_boot_ms) for d in found] == [
        ("px4_event", 2, 5.02, 20020),
        ("px4_text", 2, 5.02, 20020),
    ]
    assert tokens == ["failure_detected:px4_event:2", "failure_detected:px4_text:2"]
    status.status_texts.append((2, "Motor failure: Motor 2 undercurrent detected\t"))
    assert monitor.update(5.04, here, 0.25, 0.25, True, tokens) == []  # once per detector
    assert [d.by for d in monitor.detections] == ["px4_event", "px4_text"]
    assert "detected at t = 5.02 s by PX4's health report" in monitor.detections[0].describe()
