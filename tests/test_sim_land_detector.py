"""PX4's multicopter land detector (sim/autopilot/land_detector.py), alone and on the vehicle. ~3 s.

The pure class is driven at 50 Hz with hand-made inputs; the thresholds each test expects are
worked out here from PX4's rules (``MulticopterLandDetector.cpp``), not read from the class. The
vehicle tests fly the cases PX4 SITL was measured on (a velocity descent lands, a position
setpoint below the ground never does), attitude offboard and AUTO.LAND.
"""

from __future__ import annotations

import math

import pytest

from sim.autopilot.hysteresis import Hysteresis
from sim.autopilot.land_detector import LandDetector, LandDetectorParams
from sim.autopilot.modes import CommandResult, FlightMode, LandedState
from sim.autopilot.setpoints import AttitudeSetpoint, TrajectorySetpoint
from sim.mavlink.setpoints import position_target_local_ned
from sim.vehicle import Vehicle, VehicleConfig

NAN = float("nan")
UNSET = (NAN, NAN, NAN)
TICK_US = 20_000  # 50 Hz
G = 9.80665
STILL = (0.0, 0.0, 0.0)
RESTING = (0.0, 0.0, 0.0)  # kinematic acceleration on the ground: specific force = g

# PX4 defaults: MPC_THR_MIN 0.12, MPC_THR_HOVER 0.5, MPC_MANTHR_MIN 0.08, LNDMC_Z_VEL_MAX 0.25.
PARAMS = LandDetectorParams(thrust_min=0.12, thrust_hover=0.5)
LOW_THRUST = 0.12 + 0.3 * (0.5 - 0.12)  # 0.234: ground contact below this
CLIMB_RATE_MINIMUM = 0.12 + 0.1 * (0.5 - 0.12)  # 0.158: maybe landed below this (climb-rate control)
ATTITUDE_MINIMUM = 0.08 + 0.01  # 0.09: maybe landed below this (attitude control)


def airborne(params: LandDetectorParams = PARAMS) -> tuple[LandDetector, int]:
    """A detector that saw an armed vehicle take off (hover thrust, climbing): landed is False."""
    detector = LandDetector(params)
    detector.set_armed(True)
    detector.set_local_position((0.0, 0.0, -1.0), True)
    detector.set_acceleration(RESTING)
    detector.set_thrust(0.5)
    detector.update(0)
    assert not detector.landed and not detector.maybe_landed and not detector.ground_contact
    return detector, 0


def ticks(detector: LandDetector, t_us: int, seconds: float) -> tuple[int, list[tuple[float, bool, bool, bool]]]:
    """Update at 50 Hz for ``seconds``; returns the new time and (t_s, contact, maybe, landed) per tick."""
    out = []
    for _ in range(round(seconds * 50)):
        t_us += TICK_US
        detector.update(t_us)
        out.append((t_us * 1e-6, detector.ground_contact, detector.maybe_landed, detector.landed))
    return t_us, out


def first_true(trace, column: int) -> float | None:
    """The first time at which column 1 (contact), 2 (maybe) or 3 (landed) is True, or None."""
    return next((row[0] for row in trace if row[column]), None)


def test_hysteresis_takes_a_new_state_only_after_it_held_and_drops_at_once():
    h = Hysteresis(False, time_from_false_us=300)
    assert not h.set_state_and_update(True, 1000)
    assert not h.set_state_and_update(True, 1299)
    assert h.set_state_and_update(True, 1300)
    assert not h.set_state_and_update(False, 1301)  # no delay from true
    assert not h.set_state_and_update(True, 2000)
    assert not h.set_state_and_update(False, 2100)  # the request was withdrawn: the timer restarts
    assert not h.set_state_and_update(True, 2200)
    assert not h.set_state_and_update(True, 2499)
    assert h.set_state_and_update(True, 2500)


def test_disarmed_is_landed_and_boot_is_landed():
    detector = LandDetector(PARAMS)
    detector.set_thrust(0.9)  # whatever the thrust: disarmed means on the ground
    detector.set_local_position((3.0, 0.0, -2.0), True)
    _, trace = ticks(detector, 0, 0.5)
    assert all(row[1:] == (True, True, True) for row in trace)


def test_attitude_control_lands_in_three_stages_of_a_third_of_a_second():
    detector, t_us = airborne()
    detector.set_local_position(STILL, True)
    detector.set_control_mode(climb_rate_control=False)
    detector.set_thrust(0.05)
    start_s = t_us * 1e-6 + 0.02  # the first tick that sees the new inputs
    t_us, trace = ticks(detector, t_us, 2.0)
    assert first_true(trace, 1) - start_s == pytest.approx(1 / 3, abs=0.021)
    assert first_true(trace, 2) - start_s == pytest.approx(2 / 3, abs=0.021)
    assert first_true(trace, 3) - start_s == pytest.approx(1.0, abs=0.021)


def test_attitude_control_needs_the_manual_minimum_thrust_for_maybe_landed():
    detector, t_us = airborne()
    detector.set_local_position(STILL, True)
    detector.set_thrust(0.5 * (LOW_THRUST + ATTITUDE_MINIMUM))  # low, but not at the minimum
    t_us, trace = ticks(detector, t_us, 3.0)
    assert first_true(trace, 1) is not None and first_true(trace, 2) is None
    detector.set_thrust(ATTITUDE_MINIMUM - 0.005)
    t_us, trace = ticks(detector, t_us, 1.0)
    assert first_true(trace, 3) is not None


def test_climb_rate_control_needs_a_commanded_descent_for_ground_contact():
    for velocity_sp_z_mps, lands in ((NAN, False), (0.26, False), (0.28, True), (0.7, True), (-0.5, False)):
        detector, t_us = airborne()
        detector.set_local_position(STILL, True)
        detector.set_thrust(0.12)  # MPC_THR_MIN: below both the low and the minimum thresholds
        detector.set_control_mode(climb_rate_control=True, velocity_sp_z_mps=velocity_sp_z_mps)
        t_us, trace = ticks(detector, t_us, 3.0)
        # 1.1 * LNDMC_Z_VEL_MAX = 0.275 m/s down is the least that counts as a descent.
        assert (first_true(trace, 3) is not None) == lands, velocity_sp_z_mps


def test_climb_rate_control_uses_ten_percent_of_the_range_for_the_minimum_thrust():
    detector, t_us = airborne()
    detector.set_local_position(STILL, True)
    detector.set_control_mode(climb_rate_control=True, velocity_sp_z_mps=0.7)
    detector.set_thrust(CLIMB_RATE_MINIMUM + 0.01)
    t_us, trace = ticks(detector, t_us, 2.0)
    assert first_true(trace, 1) is not None and first_true(trace, 2) is None
    detector.set_thrust(CLIMB_RATE_MINIMUM - 0.01)
    t_us, trace = ticks(detector, t_us, 1.0)
    assert first_true(trace, 3) is not None


@pytest.mark.parametrize(
    ("velocity_ned_mps", "contact"),
    [((0.0, 0.0, 0.2), True), ((0.0, 0.0, -0.3), False), ((1.4, 0.0, 0.0), True), ((1.2, 1.2, 0.0), False)],
)
def test_ground_contact_needs_the_vehicle_still(velocity_ned_mps, contact):
    detector, t_us = airborne()
    detector.set_local_position(velocity_ned_mps, True)
    detector.set_thrust(0.05)
    t_us, trace = ticks(detector, t_us, 1.5)
    # |v_z| < LNDMC_Z_VEL_MAX = 0.25 m/s and |v_xy| <= LNDMC_XY_VEL_MAX = 1.5 m/s (1.2·√2 = 1.7).
    assert (first_true(trace, 1) is not None) == contact


def test_once_landed_speed_and_rotation_limits_widen_two_and_a_half_times():
    detector = LandDetector(PARAMS)
    detector.set_armed(True)  # armed on the ground: landed from boot
    detector.set_acceleration(RESTING)
    detector.set_local_position((0.0, 0.0, 0.5), True)  # < 2.5 · 0.25
    detector.set_angular_rate((math.radians(40.0), 0.0, 0.0))  # < 2.5 · 20 °/s
    _, trace = ticks(detector, 0, 1.0)
    assert all(row[3] for row in trace)
    detector.set_local_position((0.0, 0.0, 0.7), True)
    detector.update(1_020_000)
    assert not detector.landed


def test_rotation_keeps_maybe_landed_off():
    detector, t_us = airborne()
    detector.set_local_position(STILL, True)
    detector.set_thrust(0.05)
    detector.set_angular_rate((0.0, math.radians(25.0), 0.0))  # LNDMC_ROT_MAX = 20 °/s
    _, trace = ticks(detector, t_us, 2.0)
    assert first_true(trace, 1) is not None and first_true(trace, 2) is None


def test_free_fall_keeps_maybe_landed_off():
    detector, t_us = airborne()
    detector.set_local_position(STILL, True)  # the first instants of a fall: no speed yet
    detector.set_thrust(0.0)
    detector.set_acceleration((0.0, 0.0, G - 1.0))  # specific force 1 m/s² < 2 m/s²
    _, trace = ticks(detector, t_us, 2.0)
    assert detector.freefall
    assert first_true(trace, 1) is not None and first_true(trace, 2) is None


def test_a_valid_hover_thrust_estimate_replaces_the_parameter_and_widens_low_thrust():
    estimate = 0.25
    # valid estimate: 0.12 + 0.6·(0.25 − 0.12) = 0.198; stale: 0.12 + 0.3·(0.25 − 0.12) = 0.159
    thrust = 0.18
    for fresh, contact in ((True, True), (False, False)):
        detector, t_us = airborne()
        detector.set_local_position(STILL, True)
        detector.set_thrust(thrust)
        detector.set_hover_thrust_estimate(estimate, t_us)
        if not fresh:
            t_us += 1_100_000  # an estimate counts as valid for 1 s
        contacts = []
        for _ in range(50):
            t_us += TICK_US
            if fresh:
                detector.set_hover_thrust_estimate(estimate, t_us)
            detector.update(t_us)
            contacts.append(detector.ground_contact)
        assert any(contacts) == contact


def test_without_a_vertical_velocity_estimate_the_minimum_thrust_must_hold_eight_seconds():
    detector, t_us = airborne()
    detector.set_local_position(STILL, False)
    detector.set_thrust(0.05)
    start_s = t_us * 1e-6 + 0.02
    _, trace = ticks(detector, t_us, 10.0)
    assert first_true(trace, 2) - start_s == pytest.approx(8.0 + 1 / 3, abs=0.021)  # then the stage's 1/3 s


# ---- on the vehicle -----------------------------------------------------------------------------

STEPS_PER_S = 500


def run(v: Vehicle, seconds: float, each_sample=None) -> list:
    """Step ``seconds``; at 50 Hz call ``each_sample(v)`` and record (t_s, landed state, armed)."""
    trace = []
    for _ in range(round(seconds * STEPS_PER_S)):
        if v.time_us % TICK_US == 0:
            if each_sample is not None:
                each_sample(v)
            t = v.telemetry()
            trace.append((t.time_us * 1e-6, t.landed_state, t.armed))
        v.step()
    return trace


def send_position_target(v: Vehicle, type_mask: int, position, velocity) -> None:
    """SET_POSITION_TARGET_LOCAL_NED (LOCAL_NED) decoded as the endpoint decodes it."""
    t = v.telemetry()
    setpoint = position_target_local_ned(
        type_mask, 1, position, velocity, (0, 0, 0), 0.0, 0.0, t.attitude_q_wxyz, t.position_ned_m
    )
    assert setpoint is not None
    v.set_offboard_setpoint(setpoint)


POSITION_ONLY = 0b110111111000  # x, y, z; velocity, acceleration, yaw rate ignored
VELOCITY_ONLY = 0b110111000111  # vx, vy, vz


def hovering_in_offboard(seed: int = 1) -> Vehicle:
    """A vehicle armed in OFFBOARD and holding 3 m with a position setpoint."""
    v = Vehicle(VehicleConfig(seed=seed))
    run(v, 1.5)
    hold = TrajectorySetpoint((0.0, 0.0, -3.0), UNSET, UNSET, NAN, NAN)
    v.set_offboard_setpoint(hold)
    assert v.set_mode(FlightMode.OFFBOARD) == CommandResult.ACCEPTED
    assert v.arm() == CommandResult.ACCEPTED
    run(v, 10.0, lambda veh: veh.set_offboard_setpoint(hold))
    t = v.telemetry()
    assert t.landed_state == LandedState.IN_AIR and t.armed and -t.position_ned_m[2] == pytest.approx(3.0, abs=0.2)
    return v


def test_a_velocity_only_descent_in_offboard_lands_and_disarms():
    v = hovering_in_offboard()
    t0_s = v.time_us * 1e-6
    trace = run(v, 15.0, lambda veh: send_position_target(veh, VELOCITY_ONLY, (0, 0, 0), (0.0, 0.0, 0.7)))
    landed_s = next(t for t, state, _ in trace if state == LandedState.ON_GROUND) - t0_s
    disarmed_s = next(t for t, _, armed in trace if not armed) - t0_s
    # 3 m at 0.7 m/s is 4.3 s; then the thrust winds down, 1 s of detection and COM_DISARM_LAND 2 s.
    # PX4 SITL (SIH hexarotor) measured 8.6 s from the same 3 m hover to disarmed.
    assert 4.3 < landed_s < 7.0 and disarmed_s == pytest.approx(landed_s + 2.0, abs=0.05)
    texts = [text for _, text in v.pop_status_texts()]
    assert "Landing detected" in texts and "Disarmed by landing" in texts


def test_a_position_setpoint_below_the_ground_never_lands():
    v = hovering_in_offboard()
    trace = run(v, 30.0, lambda veh: send_position_target(veh, POSITION_ONLY, (0.0, 0.0, 1.0), (0, 0, 0)))
    t = v.telemetry()
    assert t.armed and all(state == LandedState.IN_AIR for _, state, _ in trace)
    assert t.true_position_ned_m[2] == pytest.approx(0.0, abs=0.01)  # on the ground, pushing
    assert t.thrust_setpoint == pytest.approx(v.params.get("MPC_THR_MIN"))


def test_attitude_offboard_with_low_thrust_on_the_ground_lands():
    v = hovering_in_offboard()
    level = (1.0, 0.0, 0.0, 0.0)
    hover = v.params.get("MPC_THR_HOVER")
    # Sink at a slightly reduced thrust, then once down command zero thrust.
    run(v, 4.0, lambda veh: veh.set_offboard_setpoint(AttitudeSetpoint(level, 0.0, 0.9 * hover)))
    trace = run(
        v,
        8.0,
        lambda veh: veh.set_offboard_setpoint(
            AttitudeSetpoint(level, 0.0, 0.0 if -veh.telemetry().position_ned_m[2] < 0.1 else 0.9 * hover)
        ),
    )
    assert any(state == LandedState.ON_GROUND for _, state, _ in trace)
    assert not v.telemetry().armed


def test_auto_land_lands_and_disarms():
    v = hovering_in_offboard()
    assert v.land() == CommandResult.ACCEPTED
    trace = run(v, 12.0)
    assert trace[2][1] == LandedState.LANDING
    assert any(state == LandedState.ON_GROUND for _, state, _ in trace)
    t = v.telemetry()
    assert not t.armed and t.true_position_ned_m[2] == pytest.approx(0.0, abs=0.01)
