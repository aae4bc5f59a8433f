"""The vehicle's MAVLink surface as a plain pymavlink client sees it (``python -m sim --speed 1``).

One vehicle serves the module (about 1 s to start); tests that change its state put it back.
"""

from __future__ import annotations

import itertools
import math
import socket
import struct
import time

import pytest
from support_vehicle import (
    command_long,
    drain,
    mavlink,
    mavlink_client,
    mavutil,
    messages_within,
    say_hello,
    start_vehicle,
    wait_message,
)

POSCTL_CUSTOM_MODE = 196608
LOITER_CUSTOM_MODE = 50593792
OFFBOARD_CUSTOM_MODE = 393216


@pytest.fixture(scope="module")
def vehicle():
    with start_vehicle("--seed", "7", speed="1") as v:
        yield v


@pytest.fixture(scope="module")
def conn(vehicle):
    c = mavlink_client(vehicle.offboard_port)
    assert wait_message(c, "HEARTBEAT", 5.0) is not None
    yield c
    c.close()


@pytest.fixture(autouse=True)
def drained(request):
    """Empty the shared client socket before each test: left unread between tests it fills up and
    the kernel drops the very replies a test waits for."""
    if "conn" in request.fixturenames:
        drain(request.getfixturevalue("conn"))


def vehicle_ms_until_heartbeat(conn, timeout_s: float = 10.0):
    """The next HEARTBEAT, and how much vehicle time (ms, from ATTITUDE at 100 Hz) passed before it."""
    first_ms = last_ms = None
    deadline = time.monotonic() + timeout_s
    while (left_s := deadline - time.monotonic()) > 0:
        msg = conn.recv_match(type=["HEARTBEAT", "ATTITUDE"], blocking=True, timeout=left_s)
        if msg is None:
            break
        if msg.get_type() == "HEARTBEAT":
            return msg, (0 if first_ms is None else last_ms - first_ms)
        first_ms = msg.time_boot_ms if first_ms is None else first_ms
        last_ms = msg.time_boot_ms
    return None, None


def test_heartbeat_identifies_a_px4_hexarotor(vehicle, conn):
    hb = wait_message(conn, "HEARTBEAT")
    assert (hb.get_srcSystem(), hb.get_srcComponent()) == (vehicle.sysid, 1)
    assert hb.type == mavlink.MAV_TYPE_HEXAROTOR and hb.autopilot == mavlink.MAV_AUTOPILOT_PX4
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mavlink.MAV_STATE_STANDBY
    assert hb.get_header().incompat_flags == 0 and conn.WIRE_PROTOCOL_VERSION == "2.0"


def test_gcs_link_streams_too(vehicle):
    gcs = mavlink_client(vehicle.gcs_port)
    try:
        # 1 Hz streams: 10 s of wall time is an outer bound only, for a loaded machine.
        assert wait_message(gcs, "HEARTBEAT", 10.0) is not None
        assert wait_message(gcs, "LOCAL_POSITION_NED", 10.0) is not None  # 1 Hz on this link
    finally:
        gcs.close()


def test_stream_intervals_follow_px4_onboard_rates(conn):
    stamps: dict[str, list[int]] = {
        "ATTITUDE": [],
        "ATTITUDE_QUATERNION": [],
        "LOCAL_POSITION_NED": [],
        "GLOBAL_POSITION_INT": [],
    }
    drain(conn)
    deadline = time.monotonic() + 5.0  # about 0.3 s unloaded: six samples of the slowest stream
    while time.monotonic() < deadline and min(len(t) for t in stamps.values()) < 6:
        msg = conn.recv_match(type=list(stamps), blocking=True, timeout=0.1)
        if msg is not None:
            stamps[msg.get_type()].append(msg.time_boot_ms)
    steps = {name: {b - a for a, b in itertools.pairwise(t)} for name, t in stamps.items()}
    assert steps["ATTITUDE"] == {10}  # 100 Hz
    assert steps["ATTITUDE_QUATERNION"] == {20}  # 50 Hz
    assert steps["GLOBAL_POSITION_INT"] == {20}  # 50 Hz
    assert steps["LOCAL_POSITION_NED"] == {34}  # 30 Hz, rounded to whole 2 ms steps


def test_mode_change_while_disarmed_is_accepted_and_announced_at_once(vehicle, conn):
    ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_DO_SET_MODE, 1, 4, 3)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert (ack.target_system, ack.target_component) == (245, 190)
    hb, waited_ms = vehicle_ms_until_heartbeat(conn)
    assert waited_ms < 100  # at once, not at the next 1 Hz one (vehicle time: load cannot stretch it)
    assert hb.custom_mode == LOITER_CUSTOM_MODE and hb.base_mode == 29
    assert mavutil.interpret_px4_mode(hb.base_mode, hb.custom_mode) == "LOITER"
    # the SET_MODE message is the same request; PX4 acks it as DO_SET_MODE
    conn.mav.set_mode_send(vehicle.sysid, 1, POSCTL_CUSTOM_MODE)
    ack = wait_message(conn, "COMMAND_ACK", 2.0, lambda m: m.command == mavlink.MAV_CMD_DO_SET_MODE)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert wait_message(conn, "HEARTBEAT", 2.0, lambda m: m.custom_mode == POSCTL_CUSTOM_MODE)


def test_command_int_is_handled_like_command_long(vehicle, conn):
    conn.mav.command_int_send(
        vehicle.sysid, 1, 0, mavlink.MAV_CMD_DO_SET_MODE, 0, 0, 1, 3, 0, 0, 0x7FFFFFFF, 0x7FFFFFFF, float("nan")
    )
    ack = wait_message(conn, "COMMAND_ACK", 2.0, lambda m: m.command == mavlink.MAV_CMD_DO_SET_MODE)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED


def test_offboard_refused_while_armed_without_setpoints(vehicle, conn):
    sys_status = wait_message(
        conn, "SYS_STATUS", 10.0, lambda m: m.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK
    )
    assert sys_status is not None
    assert command_long(conn, vehicle.sysid, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    assert wait_message(conn, "HEARTBEAT", 1.0, lambda m: m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    try:
        ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_DO_SET_MODE, 129, 6, 0)
        assert ack.result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    finally:
        ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED


def test_unknown_command_is_unsupported_and_off_target_is_ignored(vehicle, conn):
    ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_DO_SET_SERVO, 1, 1500)
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED
    assert command_long(conn, vehicle.sysid + 40, mavlink.MAV_CMD_DO_SET_SERVO, timeout_s=0.5) is None
    assert command_long(conn, vehicle.sysid, mavlink.MAV_CMD_DO_SET_SERVO, compid=55, timeout_s=0.5) is None


def request_message(vehicle, conn, msg_id: int, reply_type: str):
    """REQUEST_MESSAGE: PX4 sends the message, then the ACK; returns (ack, message or None)."""
    conn.mav.command_long_send(vehicle.sysid, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, *[math.nan] * 6)
    reply = None
    while (msg := wait_message(conn, [reply_type, "COMMAND_ACK"], 2.0)) is not None:
        if msg.get_type() == reply_type:
            reply = msg
        elif msg.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
            return msg, reply
    return None, reply


def test_request_message_autopilot_version_and_home(vehicle, conn):
    ack, version = request_message(vehicle, conn, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION")
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert version.capabilities == 59647
    assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    conn.mav.command_long_send(0, 0, mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 0, 1, 0, 0, 0, 0, 0, 0)
    assert wait_message(conn, "AUTOPILOT_VERSION", 1.0) is not None  # broadcast is fine for 520
    ack, home = request_message(vehicle, conn, mavlink.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION")
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert (home.latitude, home.longitude, home.altitude) == (473977420, 85455940, 488000)
    ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_REQUEST_MESSAGE, 9999)
    assert ack.result == mavlink.MAV_RESULT_DENIED


def test_set_message_interval_starts_and_stops_actuator_output_status(vehicle, conn):
    msg_id = mavlink.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS
    ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 20_000)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    status = wait_message(conn, "ACTUATOR_OUTPUT_STATUS", 1.0)
    assert status.active == 6 and len(status.actuator) == 32
    ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert messages_within(conn, "ACTUATOR_OUTPUT_STATUS", 300) == []  # 15 periods of it after the ACK
    ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 1000)
    assert ack.result == mavlink.MAV_RESULT_FAILED


def request_all_params(vehicle, conn) -> dict:
    conn.mav.param_request_list_send(vehicle.sysid, 1)
    params = {}
    while (msg := wait_message(conn, "PARAM_VALUE", 1.0)) is not None:
        params[msg.param_id] = msg
        if len(params) == msg.param_count:
            break
    return params


def int_value(msg) -> int:
    return struct.unpack("<i", struct.pack("<f", msg.param_value))[0]


def test_param_list_is_complete_and_bytewise(vehicle, conn):
    params = request_all_params(vehicle, conn)
    count = next(iter(params.values())).param_count
    assert len(params) == count
    assert sorted(m.param_index for m in params.values()) == list(range(count))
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
        "MIS_TAKEOFF_ALT",
        "COM_DISARM_LAND",
    ):
        assert name in params, name
    assert params["SYS_FAILURE_EN"].param_type == mavlink.MAV_PARAM_TYPE_INT32
    assert int_value(params["SYS_FAILURE_EN"]) == 1
    assert int_value(params["MAV_TYPE"]) == 13
    assert int_value(params["MAV_SYS_ID"]) == vehicle.sysid
    assert params["MPC_XY_VEL_MAX"].param_type == mavlink.MAV_PARAM_TYPE_REAL32
    assert params["MPC_XY_VEL_MAX"].param_value == 12.0
    assert params["COM_OF_LOSS_T"].param_value == 1.0
    assert 0.1 < params["MPC_THR_HOVER"].param_value < 0.8
    # read by index gives the same parameter
    index = params["MPC_TILTMAX_AIR"].param_index
    conn.mav.param_request_read_send(vehicle.sysid, 1, b"", index)
    msg = wait_message(conn, "PARAM_VALUE", 1.0)
    assert (msg.param_id, msg.param_value) == ("MPC_TILTMAX_AIR", 45.0)


def set_param(vehicle, conn, name: str, value: float, param_type: int):
    conn.mav.param_set_send(vehicle.sysid, 1, name.encode(), value, param_type)
    return wait_message(conn, "PARAM_VALUE", 1.0, lambda m: m.param_id == name)


def test_param_set_round_trip_and_failure_injection_gate(vehicle, conn):
    wire_zero = struct.unpack("<f", struct.pack("<i", 0))[0]
    wire_one = struct.unpack("<f", struct.pack("<i", 1))[0]
    msg = set_param(vehicle, conn, "SYS_FAILURE_EN", wire_zero, mavlink.MAV_PARAM_TYPE_INT32)
    assert int_value(msg) == 0
    try:
        ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_INJECT_FAILURE, 101, 1, 1)
        assert ack.result == mavlink.MAV_RESULT_DENIED
    finally:
        msg = set_param(vehicle, conn, "SYS_FAILURE_EN", wire_one, mavlink.MAV_PARAM_TYPE_INT32)
        assert int_value(msg) == 1
    ack = command_long(conn, vehicle.sysid, mavlink.MAV_CMD_INJECT_FAILURE, 101, 0, 0)  # restore all: no-op
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    msg = set_param(vehicle, conn, "COM_OF_LOSS_T", 1.5, mavlink.MAV_PARAM_TYPE_REAL32)
    assert msg.param_value == 1.5
    msg = set_param(vehicle, conn, "COM_OF_LOSS_T", 1.0, mavlink.MAV_PARAM_TYPE_REAL32)
    assert msg.param_value == 1.0
    # A name the vehicle does not have: PARAM_ERROR DOES_NOT_EXIST (PX4's mavlink_parameters.cpp), no value.
    for send in (
        lambda: conn.mav.param_request_read_send(vehicle.sysid, 1, b"NO_SUCH_PARAM", -1),
        lambda: conn.mav.param_set_send(vehicle.sysid, 1, b"NO_SUCH_PARAM", 1.0, mavlink.MAV_PARAM_TYPE_REAL32),
    ):
        send()
        error = wait_message(conn, "PARAM_ERROR", 1.0)
        assert (error.param_id, error.param_index, error.error) == (
            "NO_SUCH_PARAM",
            -1,
            mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST,
        )
        assert messages_within(conn, "PARAM_VALUE", 300) == []


def test_ping_mission_list_and_timesync(vehicle, conn):
    conn.mav.ping_send(123456, 42, 0, 0)
    pong = wait_message(conn, "PING", 1.0)
    assert (pong.seq, pong.time_usec, pong.target_system, pong.target_component) == (42, 123456, 245, 190)
    conn.mav.mission_request_list_send(vehicle.sysid, 1)
    assert wait_message(conn, "MISSION_COUNT", 1.0).count == 0
    conn.mav.timesync_send(0, 987654321)
    reply = wait_message(conn, "TIMESYNC", 1.0, lambda m: m.tc1 != 0)
    assert reply.ts1 == 987654321


def test_garbage_is_counted_and_survived():
    with start_vehicle(speed="1") as v:
        conn = mavlink_client(v.offboard_port)
        assert wait_message(conn, "HEARTBEAT", 5.0) is not None
        good = conn.mav.ping_encode(1, 1, 0, 0).pack(conn.mav)
        bad_crc = bytearray(good)
        bad_crc[-1] ^= 0xFF
        unknown_id = bytearray(good)
        unknown_id[7] = 0xEE  # message id 0xEE-low: not in common.xml → well framed but unknown
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            for junk in (b"\x00" * 40, bytes(range(256)), good[:7], bytes(bad_crc), b"\xfd\xff" + b"\x01" * 5):
                sock.sendto(junk, ("127.0.0.1", v.offboard_local_port))
            conn.mav.ping_send(77, 9, 0, 0)  # still alive and answering
            assert wait_message(conn, "PING", 2.0, lambda m: m.seq == 9) is not None
        finally:
            sock.close()
            conn.close()
    assert v.returncode == 0
    counters = dict(kv.split("=") for kv in v.stderr_text.strip().splitlines()[-1].split("; ")[-1].split())
    assert int(counters["malformed"]) >= 5
    assert int(counters["handler_errors"]) == 0
    assert math.isfinite(float(counters["sent"]))


def test_each_link_answers_whoever_last_sent_to_it(vehicle):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    try:
        sender = mavlink.MAVLink(None, srcSystem=250, srcComponent=1)
        two_pings = sender.ping_encode(5, 1, 0, 0).pack(sender) + sender.ping_encode(6, 2, 0, 0).pack(sender)
        sock.sendto(two_pings, ("127.0.0.1", vehicle.gcs_local_port))  # two frames in one datagram
        parser = mavlink.MAVLink(None)
        pongs, streamed = set(), set()
        deadline = time.monotonic() + 10.0  # an outer bound: the 1 Hz HEARTBEAT ends it in a second or so
        while time.monotonic() < deadline and not (pongs == {1, 2} and "HEARTBEAT" in streamed):
            data, _ = sock.recvfrom(4096)
            for msg in parser.parse_buffer(data) or ():
                if msg.get_type() == "PING":
                    pongs.add(msg.seq)
                streamed.add(msg.get_type())
        assert pongs == {1, 2}
        assert {"HEARTBEAT", "ATTITUDE"} <= streamed  # the GCS link now streams to this socket
    finally:
        sock.close()
        # Put the link back: a client on its default remote port speaks, and is answered again.
        gcs = mavlink_client(vehicle.gcs_port)
        say_hello(gcs, vehicle.gcs_local_port)
        assert wait_message(gcs, "HEARTBEAT", 10.0) is not None
        gcs.close()


def test_ftp_is_answered_as_an_empty_file_system(vehicle, conn):
    path = b"@PARAM/param.pck"  # what QGC asks PX4 for first
    open_ro = bytearray(251)
    struct.pack_into("<HBBB", open_ro, 0, 7, 0, 4, len(path))  # seq 7, session 0, OpenFileRO
    open_ro[12 : 12 + len(path)] = path
    conn.mav.file_transfer_protocol_send(0, vehicle.sysid, 1, open_ro)
    reply = wait_message(conn, "FILE_TRANSFER_PROTOCOL", 1.0)
    seq, _, opcode, size, req_opcode = struct.unpack_from("<HBBBB", bytes(reply.payload))
    assert (seq, opcode, size, req_opcode, reply.payload[12]) == (8, 129, 1, 4, 10)  # NAK FileNotFound
    reset = bytearray(251)
    struct.pack_into("<HBB", reset, 0, 9, 0, 2)
    conn.mav.file_transfer_protocol_send(0, vehicle.sysid, 1, reset)
    reply = wait_message(conn, "FILE_TRANSFER_PROTOCOL", 1.0)
    assert struct.unpack_from("<HBB", bytes(reply.payload)) == (10, 0, 128)  # ACK


def test_gps_unhealthy_until_the_estimate_is_valid():
    with start_vehicle(speed="max") as v:  # lockstep: the t = 0 state stands still
        conn = mavlink_client(v.offboard_port)
        try:
            say_hello(conn, v.offboard_local_port)
            status = wait_message(conn, "SYS_STATUS", 2.0)
        finally:
            conn.close()
    gps, prearm = mavlink.MAV_SYS_STATUS_SENSOR_GPS, mavlink.MAV_SYS_STATUS_PREARM_CHECK
    assert status.onboard_control_sensors_present & gps
    assert not status.onboard_control_sensors_health & (gps | prearm)
    assert status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO


def test_odometry_as_px4_streams_the_ekf_output(vehicle, conn):
    ack, odometry = request_message(vehicle, conn, mavlink.MAVLINK_MSG_ID_ODOMETRY, "ODOMETRY")
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert (odometry.frame_id, odometry.child_frame_id) == (mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_NED)
    assert odometry.estimator_type == mavlink.MAV_ESTIMATOR_TYPE_AUTOPILOT
    assert sum(c * c for c in odometry.q) == pytest.approx(1.0, abs=1e-5)
    assert all(math.isnan(c) for c in odometry.pose_covariance)
