"""Link faults: command retries, heartbeat loss on both ends, offboard loss.

Costs about 20 s: a 2 s command timeout, the vehicle at 10x for its 10 s data-link timeout, one
``annpd fly --connect`` whose vehicle is killed, two offboard-loss failsafes over MAVLink.
"""

from __future__ import annotations

import csv
import time

import pytest
from support_autopilot import ScriptedAutopilot
from support_cli import annpd, annpd_background
from support_files import write_short_mission
from support_vehicle import (
    GcsWatcher,
    LockstepClient,
    exit_counters,
    mavlink,
    mavlink_client,
    say_hello,
    start_vehicle,
    wait_message,
)

from annpd_cli.flightlog import FLIGHT_CSV_COLUMNS as COLUMNS
from annpd_cli.link import Link
from annpd_cli.link.commands import COMMAND_RETRIES, COMMAND_TIMEOUT_S, RESULT_TIMEOUT
from annpd_cli.link.px4 import mode_name


def test_unanswered_command_is_sent_four_times_then_times_out(udp_ports):
    """MAVSDK's rule: a try and three retries, COMMAND_TIMEOUT_S apart, then RESULT_TIMEOUT. The
    link retries from its pump, and the test pumps it, knowing when each pump began and ended: a
    try (or the time-out) comes from a pump that ended at least COMMAND_TIMEOUT_S after the last
    try began, and at the latest from the first pump that began that long after it ended."""
    (port,) = udp_ports(1)
    link = Link(f"udpin://127.0.0.1:{port}")
    # An autopilot that never answers: one HEARTBEAT for the link to find it, then it only listens.
    autopilot = ScriptedAutopilot(port)

    def tries_received() -> list[int]:  # the confirmation of each try: 0, then 1, 2, ...
        return [msg.confirmation for msg in autopilot.received("COMMAND_LONG")]

    try:
        autopilot.heartbeat()
        link.wait_heartbeat(5.0)
        began_s = time.monotonic()
        pending = link.commands.send(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        tries = [(began_s, time.monotonic())]  # each try went out between these two
        assert tries_received() == [0]
        while not pending.done:
            began_s = time.monotonic()
            link.pump(0.005)
            ended_s = time.monotonic()
            last_began_s, last_ended_s = tries[-1]
            received = tries_received()  # a datagram sent on loopback is there at once
            if received or pending.done:
                assert ended_s >= last_began_s + COMMAND_TIMEOUT_S, f"try {len(tries)} came sooner"
            else:
                assert began_s < last_ended_s + COMMAND_TIMEOUT_S, f"try {len(tries)} was due and not sent"
            if received:
                assert received == [len(tries)]  # one try per pump, numbered in order
                tries.append((began_s, ended_s))
    finally:
        autopilot.close()
        link.close()
    assert pending.result == RESULT_TIMEOUT
    assert len(tries) == 1 + COMMAND_RETRIES == 4


def test_vehicle_reports_the_loss_of_the_gcs_heartbeat_and_does_not_act():
    # At 10x real time the 10 s data-link timeout (PX4's COM_DL_LOSS_T default) is 1 s of wall time.
    with start_vehicle(speed="10") as vehicle:
        gcs = mavlink_client(vehicle.gcs_port)
        try:
            first = wait_message(gcs, "HEARTBEAT", 3.0)
            for _ in range(10):  # a GCS heartbeat every 0.5 s of vehicle time
                say_hello(gcs, vehicle.gcs_local_port)
                time.sleep(0.05)
            # 10 s of vehicle time: 1 s of wall time at 10x, more on a loaded machine.
            lost = wait_message(gcs, "STATUSTEXT", 10.0, lambda m: "ground station lost" in m.text)
            assert lost is not None and lost.text == "Connection to ground station lost"
            heartbeat = wait_message(gcs, "HEARTBEAT", 1.0)
            assert heartbeat.custom_mode == first.custom_mode  # reported only: no mode change
            say_hello(gcs, vehicle.gcs_local_port)
            regained = wait_message(gcs, "STATUSTEXT", 5.0, lambda m: "regained" in m.text)
            assert regained is not None and regained.text == "Data link regained"
        finally:
            gcs.close()
    assert exit_counters(vehicle.stderr_text)["gcs_link_lost"] == 1


def test_fly_connect_exits_3_in_one_line_when_the_vehicle_dies(tmp_path):
    mission = write_short_mission(tmp_path)
    with start_vehicle(speed="max") as vehicle:
        gcs = GcsWatcher(vehicle.gcs_port)
        gcs.warm_up(vehicle.gcs_local_port)
        fly = annpd_background(
            "fly",
            mission,
            "--connect",
            f"udpin://127.0.0.1:{vehicle.offboard_port}",
            "--yes",
            "--log-dir",
            tmp_path / "logs",
            netns=False,
        )
        try:
            gcs.wait(lambda: gcs.armed and (gcs.alt_m or 0.0) > 1.0, 30.0, "the vehicle to climb past 1 m")
            vehicle.process.kill()
            vehicle.process.wait()
            _, stderr = fly.communicate(timeout=20)
        finally:
            gcs.close()
            if fly.poll() is None:
                fly.kill()
    assert fly.returncode == 3, stderr
    errors = [line for line in stderr.splitlines() if line.startswith("annpd:")]  # the rest is progress
    # The 1.5 s heartbeat timeout ended the flight, not one of its other waits (10 s or more).
    assert len(errors) == 1 and "heartbeat lost" in errors[0] and "Traceback" not in stderr, stderr
    (log_dir,) = (tmp_path / "logs").iterdir()
    text = (log_dir / "flight.csv").read_text()
    assert text.endswith("\n")
    rows = list(csv.reader(text.splitlines()))
    assert rows[0] == list(COLUMNS) and len(rows) > 50
    assert all(len(row) == len(COLUMNS) for row in rows)


@pytest.mark.parametrize(("action", "expected_mode"), [(4, "AUTO.LAND"), (0, "POSCTL")])
def test_offboard_loss_over_mavlink_applies_com_obl_rc_act(action, expected_mode):
    with start_vehicle("--seed", "2", speed="max") as vehicle:
        conn = mavlink_client(vehicle.offboard_port)
        client = LockstepClient(conn, vehicle.sysid)
        try:
            say_hello(conn, vehicle.offboard_local_port)
            client.next_sample()
            client.set_param("COM_OBL_RC_ACT", action)
            last_setpoint_ms = client.take_off_in_offboard(1.5)
            assert mode_name(client.custom_mode) == "OFFBOARD"
            # Stop streaming: the vehicle holds 0.5 s of wall time for the setpoint, falls back to
            # real time, and COM_OF_LOSS_T (1 s) of vehicle time later applies the action.
            heartbeat = after = None
            texts = []
            deadline = time.monotonic() + 5.0
            while (after is None or not texts) and time.monotonic() < deadline:
                msg = conn.recv_match(blocking=True, timeout=0.1)
                kind = None if msg is None else msg.get_type()
                if kind == "HEARTBEAT" and heartbeat is None and mode_name(msg.custom_mode) != "OFFBOARD":
                    heartbeat = msg
                elif kind == "LOCAL_POSITION_NED" and heartbeat is not None and after is None:
                    after = msg  # the first sample after the change
                elif kind == "STATUSTEXT" and "offboard signal lost" in msg.text:
                    texts.append(msg.text)
        finally:
            conn.close()
    assert heartbeat is not None and mode_name(heartbeat.custom_mode) == expected_mode
    assert heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED  # still flying
    assert 1000 <= after.time_boot_ms - last_setpoint_ms <= 1000 + 200 + 20  # + one sample period
    assert texts == ["Failsafe activated: offboard signal lost"]


def test_fly_connect_waits_for_a_freshly_booted_vehicles_gps(tmp_path):
    # A lockstep vehicle stands at t = 0 until a client speaks: its GPS is not fused yet.
    with start_vehicle(speed="max") as vehicle:
        out = annpd(
            "fly",
            write_short_mission(tmp_path),
            "--connect",
            f"udpin://127.0.0.1:{vehicle.offboard_port}",
            "--yes",
            "--log-dir",
            tmp_path / "logs",
            netns=False,
            timeout_s=60,
        )
    assert out.returncode == 0, out.stderr
