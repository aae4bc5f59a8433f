"""The link's parts (annpd_cli/link/) over real MAVLink on UDP loopback, with a scripted autopilot.

The autopilot is a pymavlink socket in this process that sends exactly what a test says (ports
chosen by the OS): which heartbeat is adopted, a long STATUSTEXT put back together, PX4's
bytewise integer parameters both ways, a command held back until the next setpoint and then sent
before it, an IN_PROGRESS answer, and one call of the sample handler per state sample.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Iterator

import pytest
from support_autopilot import ScriptedAutopilot
from support_vehicle import mavlink, wait_message

from annpd_cli.link import Link, px4
from annpd_cli.link.commands import COMMAND_TIMEOUT_S
from annpd_cli.link.transport import UdpInTransport

VEHICLE_SYSID = 7


@pytest.fixture
def link_and_autopilot() -> Iterator[tuple[Link, ScriptedAutopilot]]:
    transport = UdpInTransport("127.0.0.1", 0)
    link = Link(f"udpin://127.0.0.1:{transport.local_port}", transport=transport)
    autopilot = ScriptedAutopilot(transport.local_port, VEHICLE_SYSID)
    try:
        autopilot.heartbeat()
        link.wait_heartbeat(5.0)
        yield link, autopilot
    finally:
        link.close()
        autopilot.close()


def _offboard() -> int:
    main, sub = px4.mode_ids("OFFBOARD")
    return main << 16 | sub << 24


def test_the_first_autopilot_heard_is_adopted_and_its_heartbeat_read():
    transport = UdpInTransport("127.0.0.1", 0)
    link = Link(f"udpin://127.0.0.1:{transport.local_port}", transport=transport)
    autopilot = ScriptedAutopilot(transport.local_port, VEHICLE_SYSID)
    try:
        autopilot.heartbeat(mav_type=mavlink.MAV_TYPE_GCS)  # a ground station on the same link
        link.pump(0.5)
        assert link.target_system is None and link.heartbeats == 0
        autopilot.heartbeat(_offboard(), armed=True)
        link.wait_heartbeat(5.0)
        assert link.target_system == VEHICLE_SYSID and link.heartbeats == 1
        assert link.status.mode == "OFFBOARD" and link.status.armed and link.status.autopilot == 12
        assert link.messages["HEARTBEAT"].type == mavlink.MAV_TYPE_HEXAROTOR
    finally:
        link.close()
        autopilot.close()


def test_a_long_statustext_comes_whole_from_its_chunks(link_and_autopilot):
    link, autopilot = link_and_autopilot
    first, rest = "x" * 50, "the end"
    autopilot.mav.statustext_send(mavlink.MAV_SEVERITY_WARNING, b"short", 0)
    autopilot.mav.statustext_send(mavlink.MAV_SEVERITY_CRITICAL, first.encode(), 5, 0)
    autopilot.mav.statustext_send(mavlink.MAV_SEVERITY_CRITICAL, rest.encode(), 5, 1)
    link.wait_until(lambda: len(link.status.status_texts) == 2, 5.0, "two texts")
    assert link.status.status_texts == [
        (mavlink.MAV_SEVERITY_WARNING, "short"),
        (mavlink.MAV_SEVERITY_CRITICAL, first + rest),
    ]
    assert link.status.said_since(0) == f" (it said: {first + rest!r})" and link.status.said_since(2) == ""


def test_parameters_travel_bytewise_as_px4_encodes_integers(link_and_autopilot):
    link, autopilot = link_and_autopilot
    as_float = struct.unpack("<f", struct.pack("<i", 6))[0]
    autopilot.mav.param_value_send(b"CA_ROTOR_COUNT", as_float, mavlink.MAV_PARAM_TYPE_INT32, 2, 0)
    autopilot.mav.param_value_send(b"MPC_THR_HOVER", 0.25, mavlink.MAV_PARAM_TYPE_REAL32, 2, 1)
    autopilot.mav.param_error_send(255, 190, b"NOT_A_PARAM", -1, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST)
    link.wait_until(lambda: len(link.params.values) == 2 and bool(link.params.errors), 5.0, "the answers")
    assert link.params.values == {"CA_ROTOR_COUNT": 6, "MPC_THR_HOVER": 0.25}
    assert link.params.types["CA_ROTOR_COUNT"] == mavlink.MAV_PARAM_TYPE_INT32
    assert link.params.errors == {"NOT_A_PARAM": mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST}
    link.params.send_set("CA_ROTOR_COUNT", 4)
    param_set = wait_message(autopilot.conn, "PARAM_SET")
    assert param_set.param_id == "CA_ROTOR_COUNT" and param_set.param_type == mavlink.MAV_PARAM_TYPE_INT32
    assert struct.unpack("<i", struct.pack("<f", param_set.param_value))[0] == 4
    assert "CA_ROTOR_COUNT" not in link.params.values  # until the vehicle answers


def test_a_command_held_for_the_next_setpoint_goes_out_right_before_it(link_and_autopilot):
    link, autopilot = link_and_autopilot
    pending = link.commands.send(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, before_next_setpoint=True)
    link.params.send_set("MPC_THR_HOVER", 0.3, before_next_setpoint=True)
    assert autopilot.received("COMMAND_LONG") == []  # held: nothing on the wire (loopback delivers at once)
    link.setpoints.send_attitude(1234, (1.0, 0.0, 0.0, 0.0), 0.5)
    held = ["COMMAND_LONG", "PARAM_SET", "SET_ATTITUDE_TARGET"]
    order = [wait_message(autopilot.conn, held).get_type() for _ in held]
    assert order == ["COMMAND_LONG", "PARAM_SET", "SET_ATTITUDE_TARGET"]
    # IN_PROGRESS extends the wait; the final answer settles it.
    autopilot.heartbeat()
    autopilot.mav.command_ack_send(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_RESULT_IN_PROGRESS, 0, 0, 255, 190)
    past_a_retry = time.monotonic() + 1.5 * COMMAND_TIMEOUT_S
    while time.monotonic() < past_a_retry:
        link.pump(0.05)
    assert not pending.done and pending.attempts == 1  # no retry while the vehicle works on it
    autopilot.heartbeat()
    autopilot.mav.command_ack_send(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_RESULT_ACCEPTED, 0, 0, 255, 190)
    link.wait_until(lambda: pending.done, 5.0, "the answer")
    assert pending.accepted and pending.attempts == 1


def test_each_state_sample_reaches_the_sample_handler_once(link_and_autopilot):
    link, autopilot = link_and_autopilot
    samples: list[int] = []
    link.sample_handler = lambda msg: samples.append(msg.time_boot_ms)
    for time_boot_ms in (20, 20, 40):  # a repeat of the same sample is not a new one
        autopilot.mav.local_position_ned_send(time_boot_ms, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0)
    link.wait_until(lambda: len(samples) == 2, 5.0, "two samples")
    link.pump(0.2)
    assert samples == [20, 40] and link.messages["LOCAL_POSITION_NED"].time_boot_ms == 40
