"""PX4's encodings (sim.mavlink.px4, sim.mavlink.parameters) and the per-link stream schedule
(sim.mavlink.streams)."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot.modes import FlightMode
from sim.mavlink import messages, px4, streams
from sim.mavlink.parameters import param_from_wire, param_id_bytes, param_id_str, param_to_wire
from sim.mavlink.streams import StreamSchedule

ATTITUDE = mavlink.MAVLINK_MSG_ID_ATTITUDE
LOCAL_POSITION_NED = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED
ACTUATOR_OUTPUT_STATUS = mavlink.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS


@pytest.mark.parametrize(
    ("mode", "expected"),
    [
        (FlightMode.MANUAL, 65536),
        (FlightMode.ALTCTL, 131072),
        (FlightMode.POSCTL, 196608),
        (FlightMode.OFFBOARD, 393216),
        (FlightMode.STABILIZED, 458752),
        (FlightMode.AUTO_READY, 17039360),
        (FlightMode.AUTO_TAKEOFF, 33816576),
        (FlightMode.AUTO_LOITER, 50593792),
        (FlightMode.AUTO_MISSION, 67371008),
        (FlightMode.AUTO_RTL, 84148224),
        (FlightMode.AUTO_LAND, 100925440),
    ],
)
def test_heartbeat_custom_mode_matches_px4_table(mode, expected):
    assert mode.custom_mode == expected  # what the endpoint puts in HEARTBEAT.custom_mode


def test_flight_mode_numbers_are_mavutils():
    """FlightMode writes PX4's main/sub mode numbers out; mavutil has them too."""
    for mode in FlightMode:
        main, _, sub = mode.name.partition("_")
        assert mode.main_mode == getattr(mavutil, f"PX4_CUSTOM_MAIN_MODE_{main}"), mode
        if sub:
            assert mode.sub_mode == getattr(mavutil, f"PX4_CUSTOM_SUB_MODE_AUTO_{sub}"), mode
        else:
            assert mode.sub_mode == 0, mode
    assert px4.MAIN_MODE_ACRO == mavutil.PX4_CUSTOM_MAIN_MODE_ACRO


@pytest.mark.parametrize(
    ("main", "armed", "expected"),
    [
        (3, False, 81),
        (3, True, 209),
        (1, False, 81),
        (7, True, 209),
        (5, False, 65),
        (5, True, 193),
        (4, False, 29),
        (4, True, 157),
        (6, False, 17),
        (6, True, 145),
    ],
)
def test_base_mode_matches_px4_table(main, armed, expected):
    assert px4.base_mode(main, armed) == expected


def test_base_mode_offboard_body_rates():
    assert px4.base_mode(6, True, body_rate_offboard=True) == 129


def test_requested_mode_custom_and_base_flags():
    assert px4.requested_mode(1, 6, 0) == (6, 0)
    assert px4.requested_mode(129, 4, 3) == (4, 3)
    assert px4.requested_mode(4, 0, 0) == (4, 4)  # base flags: AUTO → MISSION
    assert px4.requested_mode(64 | 8, 0, 0) == (3, 0)  # MANUAL + GUIDED → POSCTL
    assert px4.requested_mode(64 | 16, 0, 0) == (7, 0)  # MANUAL + STABILIZE → STABILIZED
    assert px4.requested_mode(64, 0, 0) == (1, 0)
    assert px4.requested_mode(0, 6, 0) is None


def test_int_param_is_bytewise():
    wire, wire_type = param_to_wire(1, is_int=True)
    assert wire_type == mavlink.MAV_PARAM_TYPE_INT32
    assert wire == pytest.approx(1.4e-45, rel=0.01)  # what MAVSDK sends for SYS_FAILURE_EN=1
    assert struct.pack("<f", wire) == struct.pack("<i", 1)


# Integers whose bits are a signalling float32 NaN (|v| near 2**31 or in -2**23..-2**22) lose their
# quiet bit in a Python float, so they cannot cross pymavlink bytewise; no PX4 parameter has such values.
@given(st.integers(min_value=-(2**22), max_value=2**30))
def test_int_param_round_trip(value):
    wire, wire_type = param_to_wire(value, is_int=True)
    wire = struct.unpack("<f", struct.pack("<f", wire))[0]  # as pymavlink packs it
    assert param_from_wire(wire, wire_type, is_int=True) == value


@given(st.floats(width=32, allow_nan=False, allow_infinity=False))
def test_float_param_round_trip(value):
    wire, wire_type = param_to_wire(value, is_int=False)
    assert wire_type == mavlink.MAV_PARAM_TYPE_REAL32
    assert param_from_wire(wire, wire_type, is_int=False) == value


def test_int_param_sent_as_real32_is_rounded_and_nan_refused():
    assert param_from_wire(2.0, mavlink.MAV_PARAM_TYPE_REAL32, is_int=True) == 2
    assert param_from_wire(math.nan, mavlink.MAV_PARAM_TYPE_REAL32, is_int=True) is None
    assert param_from_wire(math.inf, mavlink.MAV_PARAM_TYPE_REAL32, is_int=False) is None


def test_param_id_helpers():
    assert param_id_bytes("SYS_FAILURE_EN") == b"SYS_FAILURE_EN"
    assert param_id_bytes("A" * 20) == b"A" * 16
    assert param_id_str(b"MPC_THR_HOVER") == "MPC_THR_HOVER"
    assert param_id_str("MPC_THR_HOVER\x00junk") == "MPC_THR_HOVER"


def test_euler_from_quaternion_zyx():
    # roll 10°, pitch 5°, yaw 30° (MAVSDK's own quaternion→Euler check; docs/px4.md, "Clients")
    roll, pitch, yaw = px4.euler_from_quaternion(0.962318, 0.072859, 0.064509, 0.253917)
    assert math.degrees(roll) == pytest.approx(10.0, abs=1e-3)
    assert math.degrees(pitch) == pytest.approx(5.0, abs=1e-3)
    assert math.degrees(yaw) == pytest.approx(30.0, abs=1e-3)


def test_statustext_chunks():
    assert px4.statustext_chunks("Armed by external command") == [b"Armed by external command"]
    assert px4.statustext_chunks("x" * 50) == [b"x" * 50]
    assert px4.statustext_chunks("x" * 70) == [b"x" * 50, b"x" * 20]
    assert px4.statustext_chunks("x" * 100) == [b"x" * 50, b"x" * 50, b""]


STEP_US = 2000


def test_every_default_stream_has_a_builder():
    defaults = set(streams.ONBOARD_RATES_HZ) | set(streams.GCS_RATES_HZ)
    assert defaults <= messages.STREAMABLE_IDS <= set(messages.BUILDERS) | set(messages.EXTRA_BUILDERS)
    assert ACTUATOR_OUTPUT_STATUS in messages.STREAMABLE_IDS  # on request (SET_MESSAGE_INTERVAL) only
    assert mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION in set(messages.BUILDERS) - messages.STREAMABLE_IDS


def test_schedule_default_rates_in_whole_steps():
    schedule = StreamSchedule(streams.ONBOARD_RATES_HZ, STEP_US, messages.STREAMABLE_IDS)
    assert schedule.interval_us(ATTITUDE) == 10_000
    assert schedule.interval_us(LOCAL_POSITION_NED) == 34_000  # 30 Hz → 16.67 → 17 steps
    assert schedule.interval_us(ACTUATOR_OUTPUT_STATUS) == -1  # on request only
    sent = dict.fromkeys(streams.ONBOARD_RATES_HZ, 0)
    for step in range(500):  # one vehicle second
        for msg_id in schedule.take_due(step):
            sent[msg_id] += 1
    assert sent[ATTITUDE] == 100
    assert sent[mavlink.MAVLINK_MSG_ID_HEARTBEAT] == 1
    assert sent[mavlink.MAVLINK_MSG_ID_HOME_POSITION] == 1
    assert sent[LOCAL_POSITION_NED] == 30  # steps 0, 17, ..., 493


def test_set_interval_rules():
    schedule = StreamSchedule(streams.ONBOARD_RATES_HZ, STEP_US, messages.STREAMABLE_IDS)
    assert schedule.take_due(0)  # everything at t = 0
    assert schedule.set_interval(LOCAL_POSITION_NED, 20_000, step=3)  # 50 Hz
    assert schedule.next_any_due <= 10
    due_steps = [s for s in range(1, 60) if LOCAL_POSITION_NED in schedule.take_due(s)]
    assert due_steps == [10, 20, 30, 40, 50]  # one new interval after the last sample, no repeat
    assert schedule.set_interval(LOCAL_POSITION_NED, -1, step=60)
    assert schedule.interval_us(LOCAL_POSITION_NED) == -1
    assert schedule.set_interval(LOCAL_POSITION_NED, 0, step=61)  # back to default
    assert schedule.interval_us(LOCAL_POSITION_NED) == 34_000
    assert schedule.set_interval(ACTUATOR_OUTPUT_STATUS, 100_000, step=61)
    assert ACTUATOR_OUTPUT_STATUS in schedule.take_due(61)
    assert schedule.set_interval(ACTUATOR_OUTPUT_STATUS, 0, step=62)  # default = off
    assert schedule.interval_us(ACTUATOR_OUTPUT_STATUS) == -1
    assert not schedule.set_interval(12345, 1000, step=62)  # cannot stream it
    assert schedule.set_interval(ATTITUDE, 1, step=62)  # rounds up to 1 step
    assert schedule.interval_us(ATTITUDE) == STEP_US
