"""The Vehicle facade (sim/vehicle.py): determinism, telemetry, parameters, mode encoding. ~4 s.

Setpoints go in as a client's MAVLink fields through the decoders of :mod:`sim.mavlink.setpoints`,
the path the endpoint takes.
"""

from __future__ import annotations

import hashlib
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot.modes import CommandResult, FlightMode, LandedState
from sim.autopilot.setpoints import AttitudeSetpoint, BodyRateSetpoint
from sim.mavlink import messages
from sim.mavlink.setpoints import attitude_target, position_target_local_ned
from sim.vehicle import Telemetry, Vehicle, VehicleConfig


def send_attitude_target(v: Vehicle, type_mask: int, q_wxyz, body_rates_frd_radps, thrust: float) -> None:
    """SET_ATTITUDE_TARGET's fields, decoded as the endpoint decodes them."""
    setpoint = attitude_target(type_mask, q_wxyz, body_rates_frd_radps, thrust)
    if setpoint is not None:
        v.set_offboard_setpoint(setpoint)


def send_position_target(v: Vehicle, type_mask: int, frame: int, position, velocity, acceleration, yaw, yaw_rate):
    """SET_POSITION_TARGET_LOCAL_NED's fields, decoded as the endpoint decodes them; False if dropped."""
    t = v.telemetry()
    setpoint = position_target_local_ned(
        type_mask, frame, position, velocity, acceleration, yaw, yaw_rate, t.attitude_q_wxyz, t.position_ned_m
    )
    if setpoint is not None:
        v.set_offboard_setpoint(setpoint)
    return setpoint is not None


def _scripted_flight(config: VehicleConfig, steps: int = 3000) -> list[Telemetry]:
    """A fixed command sequence: attitude stream, OFFBOARD, arm, climb, a motor failure, telemetry at 50 Hz."""
    v = Vehicle(config)
    hover = v.params.get("MPC_THR_HOVER")
    out = []
    for k in range(steps):
        if k % 10 == 0:
            thrust = 0.0 if k < 600 else (0.6 if k < 1200 else hover)
            pitch = 0.05 * math.sin(k * 0.01)
            q = (math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0)
            v.set_offboard_setpoint(AttitudeSetpoint(q, 0.0, thrust))
            out.append(v.telemetry())
        if k == 600:
            assert v.set_mode(FlightMode.OFFBOARD) == CommandResult.ACCEPTED
            assert v.arm() == CommandResult.ACCEPTED
        if k == 2000:
            v.inject_failure(101, 1, 3)
        v.step()
    return out


def test_same_config_and_commands_give_a_bit_identical_trajectory():
    config = VehicleConfig(seed=9, wind_speed_mps=4.0, turbulence="light")
    first = _scripted_flight(config)
    second = _scripted_flight(config)
    assert first == second
    other_seed = _scripted_flight(VehicleConfig(seed=10, wind_speed_mps=4.0, turbulence="light"))
    assert other_seed[-1].true_position_ned_m != first[-1].true_position_ned_m
    assert first[-1].motor_failed[2] and first[-1].motor_outputs[2] == 0.0


def test_telemetry_at_boot_is_a_disarmed_vehicle_on_the_ground_at_home():
    config = VehicleConfig(noise=False)
    v = Vehicle(config)
    t = v.telemetry()
    assert t.time_us == 0 and not t.armed and t.mode == FlightMode.POSCTL
    assert t.landed_state == LandedState.ON_GROUND and t.system_status == 3  # MAV_STATE_STANDBY
    assert (t.lat_deg, t.lon_deg, t.alt_msl_m, t.alt_rel_m) == (config.home_lat_deg, config.home_lon_deg, 488.0, 0.0)
    assert t.home_ned_m == (0.0, 0.0, 0.0) and t.local_position_valid and t.sensors_healthy
    assert t.motor_outputs == (0.0,) * 6 and t.motor_failed == (False,) * 6
    assert t.battery_remaining_pct == 100.0 and 16.0 < t.battery_voltage_v <= 16.8
    assert t.can_arm and not t.offboard_body_rates
    assert not Vehicle(VehicleConfig()).telemetry().can_arm  # with noise: no GPS fix yet
    v.step()
    assert v.time_us == 2000 == v.telemetry().time_us


def test_state_revision_and_status_texts_follow_arming_and_modes():
    v = Vehicle(VehicleConfig(noise=False))
    r0 = v.state_revision
    assert v.set_mode(FlightMode.AUTO_LOITER) == CommandResult.ACCEPTED
    assert v.state_revision > r0
    r1 = v.state_revision
    assert v.arm() == CommandResult.ACCEPTED
    assert v.state_revision > r1 and v.telemetry().system_status == 4  # MAV_STATE_ACTIVE
    assert (6, "Armed by external command") in v.pop_status_texts()
    assert v.pop_status_texts() == []


def test_body_rate_setpoints_fly_in_offboard_and_are_reported():
    v = Vehicle(VehicleConfig(noise=False))
    v.set_offboard_setpoint(BodyRateSetpoint((0.0, 0.0, 0.0), None))  # rates, thrust left out
    v.set_offboard_setpoint(BodyRateSetpoint((0.0, 0.0, 0.5), 0.6))  # yaw at 0.5 rad/s, thrust 0.6
    assert v.set_mode(FlightMode.OFFBOARD) == CommandResult.ACCEPTED and v.arm() == CommandResult.ACCEPTED
    for _ in range(1000):
        if v.time_us % 20000 == 0:
            v.set_offboard_setpoint(BodyRateSetpoint((0.0, 0.0, 0.5), 0.6))
        v.step()
    t = v.telemetry()
    assert t.offboard_body_rates and t.landed_state == LandedState.IN_AIR
    assert t.angular_rate_frd_radps[2] == pytest.approx(0.5, abs=0.05)
    # PX4 reports OFFBOARD with body rates without STABILIZE: base_mode 129, not 145 (control_mode.cpp).
    heartbeat = messages.heartbeat(mavlink.MAVLink(None), t, v.params)
    assert heartbeat.base_mode == (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def test_parameters_are_px4_named_typed_and_settable():
    v = Vehicle(VehicleConfig(noise=False))
    p = v.params
    names = p.names()
    for name in (
        "MPC_THR_HOVER",
        "SYS_FAILURE_EN",
        "COM_OF_LOSS_T",
        "COM_OBL_RC_ACT",
        "MPC_XY_VEL_MAX",
        "MPC_TILTMAX_AIR",
        "MAV_TYPE",
        "MAV_SYS_ID",
        "CA_FAILURE_MODE",
        "CA_ROTOR_COUNT",
        "MIS_TAKEOFF_ALT",
        "COM_DISARM_LAND",
    ):
        assert name in names
    assert names == Vehicle(VehicleConfig()).params.names()  # stable order
    assert (p.get("SYS_FAILURE_EN"), p.get("COM_OF_LOSS_T"), p.get("COM_OBL_RC_ACT")) == (1, 1.0, 0)
    # PX4's defaults (the paper's 20 m/s and 50° are missions/paper.toml's [autopilot] params).
    assert (p.get("MPC_XY_VEL_MAX"), p.get("MPC_TILTMAX_AIR")) == (12.0, 45.0)
    assert (p.get("MAV_TYPE"), p.get("CA_ROTOR_COUNT")) == (13, 6)  # the airframe's, as a PX4 airframe sets them
    assert p.get("MPC_THR_HOVER") == pytest.approx(0.250, abs=0.001)
    assert p.is_int("MAV_TYPE") and not p.is_int("MPC_THR_HOVER")
    assert p.set("COM_OF_LOSS_T", 0.5) and p.get("COM_OF_LOSS_T") == 0.5
    assert p.set("COM_OBL_RC_ACT", 4.0) and p.get("COM_OBL_RC_ACT") == 4 and isinstance(p.get("COM_OBL_RC_ACT"), int)
    assert not p.set("NO_SUCH_PARAM", 1.0)
    assert not p.set("MPC_Z_P", float("nan"))
    with pytest.raises(ValueError):
        Vehicle(VehicleConfig(mass_kg=0.0))
    heavy = Vehicle(VehicleConfig(mass_kg=2.6, noise=False))
    assert heavy.params.get("MPC_THR_HOVER") == p.get("MPC_THR_HOVER")  # params keep the nominal vehicle


def test_flight_mode_custom_mode_encoding_matches_px4():
    assert FlightMode.OFFBOARD.custom_mode == 393216
    assert FlightMode.POSCTL.custom_mode == 196608
    assert FlightMode.AUTO_LOITER.custom_mode == 50593792
    assert FlightMode.AUTO_TAKEOFF.custom_mode == 33816576
    assert FlightMode.AUTO_LAND.custom_mode == 100925440
    assert FlightMode.AUTO_RTL.custom_mode == 84148224
    assert FlightMode.from_main_sub(4, 0) == FlightMode.AUTO_MISSION
    assert FlightMode.from_main_sub(6, 3) == FlightMode.OFFBOARD
    assert FlightMode.from_main_sub(9, 0) is None
    assert FlightMode.AUTO_LAND.px4_name == "AUTO.LAND"


_ANY_FLOAT = st.one_of(st.floats(-50.0, 50.0), st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e30]))
_CALL = st.one_of(
    st.tuples(
        st.just("attitude"),
        st.integers(0, 255),
        st.tuples(_ANY_FLOAT, _ANY_FLOAT, _ANY_FLOAT, _ANY_FLOAT),
        st.tuples(_ANY_FLOAT, _ANY_FLOAT, _ANY_FLOAT),
        _ANY_FLOAT,
    ),
    st.tuples(
        st.just("position"),
        st.integers(0, 4095),
        st.sampled_from([1, 8, 9]),
        st.tuples(_ANY_FLOAT, _ANY_FLOAT, _ANY_FLOAT),
        st.tuples(_ANY_FLOAT, _ANY_FLOAT, _ANY_FLOAT),
        st.tuples(_ANY_FLOAT, _ANY_FLOAT, _ANY_FLOAT),
        _ANY_FLOAT,
        _ANY_FLOAT,
    ),
    st.tuples(st.just("mode"), st.sampled_from(list(FlightMode))),
    st.tuples(st.just("arm"), st.booleans()),
    st.tuples(st.just("disarm"), st.booleans()),
    st.tuples(st.just("takeoff"), _ANY_FLOAT),
    st.tuples(st.just("failure"), st.integers(100, 102), st.integers(0, 3), st.integers(-1, 7)),
)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 60), _CALL), min_size=1, max_size=12))
def test_any_sequence_of_inputs_keeps_the_state_finite(script):
    """Garbage in (NaN, inf, odd masks and frames, commands in any order) never breaks the core."""
    v = Vehicle(VehicleConfig(seed=1, noise=False))
    for steps, call in script:
        kind, *args = call
        if kind == "attitude":
            send_attitude_target(v, *args)
        elif kind == "position":
            send_position_target(v, *args)
        elif kind == "mode":
            v.set_mode(args[0])
        elif kind == "arm":
            v.arm(args[0])
        elif kind == "disarm":
            v.disarm(args[0])
        elif kind == "takeoff":
            v.takeoff(args[0])
        else:
            v.inject_failure(*args)
        for _ in range(steps):
            v.step()
        t = v.telemetry()
        state = t.true_position_ned_m + t.true_velocity_ned_mps + t.true_attitude_q_wxyz + t.position_ned_m
        assert all(math.isfinite(x) for x in state + t.motor_outputs + (t.thrust_setpoint,)), (call, t)
        assert t.true_position_ned_m[2] <= 0.0


#: The telemetry fields the digests were recorded with; fields added since (the ESC telemetry and
#: the motors' health) are pinned by their own tests (tests/test_sim_motors.py, test_sim_health.py).
DIGEST_FIELDS = Telemetry._fields[: Telemetry._fields.index("hover_thrust_estimate_valid") + 1]


def _digest(value) -> str:
    """An exact text form of a telemetry value: floats as hex, so one bit of difference shows."""
    if isinstance(value, float):
        return value.hex()
    if isinstance(value, tuple):
        return "(" + ",".join(_digest(v) for v in value) + ")"
    if isinstance(value, FlightMode):
        return value.px4_name
    return repr(int(value))


def _golden_flight(config: VehicleConfig) -> str:
    """SHA-256 of every telemetry field at 50 Hz, the status texts and state revisions of a fixed script.

    The script goes through AUTO.TAKEOFF, OFFBOARD position and velocity setpoints (with a 20 m/s
    dash, so tilt and allocation saturate), a rotor failure, body rates, AUTO.RTL and AUTO.LAND.
    """
    v = Vehicle(config)
    h = hashlib.sha256()
    fields = DIGEST_FIELDS
    for k in range(9000):
        if k == 600:
            v.arm()
            v.takeoff(6.0)
        if 3000 <= k < 6000 and k % 10 == 0:
            if k < 4000:
                send_position_target(v, 0b110111111000, 1, (3.0, -2.0, -6.0), (0, 0, 0), (0, 0, 0), 0.5, 0)
            elif k < 5000:
                send_position_target(v, 0b110111000111, 1, (0, 0, 0), (20.0, 0.0, 0.0), (0, 0, 0), 0, 0)
            else:
                send_attitude_target(v, 128, (1, 0, 0, 0), (0.1, 0.0, 0.3), 0.3)
        if k == 3100:
            v.set_mode(FlightMode.OFFBOARD)
        if k == 4500:
            v.inject_failure(101, 1, 2)
        if k == 6000:
            v.return_to_launch()
        if k == 7500:
            v.land()
        if k % 10 == 0:
            t = v.telemetry()
            h.update(",".join(_digest(getattr(t, f)) for f in fields).encode())
            h.update(repr((v.pop_status_texts(), v.state_revision)).encode())
        v.step()
    return h.hexdigest()


def test_a_scripted_flight_reproduces_its_recorded_digest():
    """Pins the core's results bit for bit (the digests were recorded before any speed-up work).

    A change here is a change of results: only an intended change of the model may update them.
    Updated: the Dryden v/w filters now step in normalised time, which fixed wind spikes of
    ~200 m/s after a change of airspeed (the clean flight, without turbulence, kept its digest);
    PX4's land detector (three stages, "Landing detected" / "Takeoff detected", minimum thrust on
    ground contact) replaced the one-stage detector; PX4's hover-thrust estimator feeds the
    position controller and the land detector (and two telemetry fields report it). The script
    flies with the paper's MPC_XY_VEL_MAX and MPC_TILTMAX_AIR, once the vehicle's defaults (since
    they became PX4's, 12 m/s and 45°). The rotor drag coefficient became PX4 SITL's iris value
    (1.75e-4, was 5e-5): the fast-flight drag of a real multirotor (docs/vehicle.md, "Parameters").
    The injected failure no longer announces itself in a STATUSTEXT ("Failure injected: motor 2
    off"), as PX4 does not: the texts the digests hash changed, the flight did not.
    """
    paper = {"MPC_XY_VEL_MAX": 20.0, "MPC_TILTMAX_AIR": 50.0}
    noisy = VehicleConfig(
        seed=3,
        wind_speed_mps=5.0,
        wind_from_deg=30.0,
        turbulence="moderate",
        gust_start_s=8.0,
        gust_duration_s=2.0,
        gust_speed_mps=3.0,
        params=paper,
    )
    assert _golden_flight(noisy) == "a75682928850ae811b5947599a9cb51bc03525d44d83787184c4b66932659954"
    clean = VehicleConfig(noise=False, wind_speed_mps=3.0, params=paper)
    assert _golden_flight(clean) == "d518ca7b104b3fdab0616248346089bca751d53cd8017a21be14ce9d0654e5a0"
