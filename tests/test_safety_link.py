"""Link faults (issue 6 item 2): command retries, heartbeat loss on both ends, offboard loss.

Costs about 20 s: a 2 s command timeout, the vehicle at 10x for its 10 s data-link timeout, one
``annpd fly --connect`` whose vehicle is killed, two offboard-loss failsafes over MAVLink.
"""

from __future__ import annotations

import csv
import itertools
import socket
import threading
import time

import pytest
from support_cli import annpd, annpd_background
from support_vehicle import (
    GcsWatcher,
    LockstepClient,
    exit_counters,
    mavlink,
    mavlink_client,
    say_hello,
    start_vehicle,
    wait_message,
    write_short_mission,
)

from annpd_cli.flightlog import FLIGHT_CSV_COLUMNS as COLUMNS
from annpd_cli.link import Link
from annpd_cli.link.commands import RESULT_TIMEOUT
from annpd_cli.link.px4 import mode_name


class SilentAutopilot:
    """A raw UDP socket that looks like an autopilot (HEARTBEAT at 2 Hz) but never answers a
    command: it only counts the COMMAND_LONGs it receives."""

    def __init__(self, client_port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.1)
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.client = ("127.0.0.1", client_port)
        self.command_times_s: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        next_heartbeat_s = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_heartbeat_s:
                next_heartbeat_s = now + 0.5
                heartbeat = self.mav.heartbeat_encode(mavlink.MAV_TYPE_HEXAROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 3)
                self.sock.sendto(heartbeat.pack(self.mav), self.client)
            try:
                data = self.sock.recv(2048)
            except TimeoutError:
                continue
            for msg in self.mav.parse_buffer(data) or ():
                if msg.get_type() == "COMMAND_LONG":
                    self.command_times_s.append(time.monotonic())

    def __enter__(self) -> SilentAutopilot:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        self.sock.close()


def test_unanswered_command_is_sent_four_times_then_times_out(udp_ports):
    (port,) = udp_ports(1)
    link = Link(f"udpin://127.0.0.1:{port}")
    try:
        with SilentAutopilot(port) as autopilot:
            link.wait_heartbeat(5.0)
            start_s = time.monotonic()
            result = link.commands.run(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            elapsed_s = time.monotonic() - start_s
            time.sleep(0.2)  # let the last datagram reach the counter
    finally:
        link.close()
    assert result == RESULT_TIMEOUT
    sends = autopilot.command_times_s
    assert len(sends) == 4  # MAVSDK: 1 try + 3 retries
    # 0.5 s between tries, never sooner; a loaded machine may only add delay (the link retries
    # from its pump, which wakes every 50 ms), so the upper bounds are generous.
    gaps = [b - a for a, b in itertools.pairwise(sends)]
    assert all(0.45 <= gap <= 1.5 for gap in gaps), gaps
    assert 1.95 <= elapsed_s <= 5.0, elapsed_s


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
            killed_s = time.monotonic()
            _, stderr = fly.communicate(timeout=20)
            exit_after_s = time.monotonic() - killed_s
        finally:
            gcs.close()
            if fly.poll() is None:
                fly.kill()
    assert fly.returncode == 3, stderr
    errors = [line for line in stderr.splitlines() if line.startswith("annpd:")]  # the rest is progress
    assert len(errors) == 1 and "heartbeat lost" in errors[0] and "Traceback" not in stderr, stderr
    assert exit_after_s < 8.0  # the 1.5 s heartbeat timeout, then out: every other wait of a flight is 10 s or more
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
