"""Process faults: ``kill -9`` and Ctrl-C of ``annpd fly`` in flight, and the vehicle's
``--exit-with-parent`` when the process that started it dies.

Costs about 20 s: three flights to 1-1.5 m, each watched on the vehicle's ground-station link.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys

from support_cli import annpd, annpd_background, wait_for
from support_files import write_short_mission
from support_ports import free_udp_ports
from support_vehicle import (
    LISTENING_RE,
    GcsWatcher,
    LockstepClient,
    mavlink,
    mavlink_client,
    say_hello,
    start_vehicle,
)

from annpd_cli.flightlog import FLIGHT_CSV_COLUMNS
from annpd_cli.link.px4 import mode_name

OFFBOARD_LOSS_TIMEOUT_S = 1.0  # COM_OF_LOSS_T's default
GCS_ATTITUDE_RATE_HZ = 100.0  # fine vehicle-time stamps on the watching link


def _fly_until_airborne(tmp_path, vehicle, gcs: GcsWatcher) -> subprocess.Popen:
    """``annpd fly --connect`` the short mission on ``vehicle``; returns once it is above 1 m in OFFBOARD."""
    gcs.warm_up(vehicle.gcs_local_port)
    gcs.set_rate(vehicle.sysid, mavlink.MAVLINK_MSG_ID_ATTITUDE, GCS_ATTITUDE_RATE_HZ)
    fly = annpd_background(
        "fly",
        write_short_mission(tmp_path),
        "--connect",
        f"udpin://127.0.0.1:{vehicle.offboard_port}",
        "--yes",
        "--log-dir",
        tmp_path / "logs",
        netns=False,
    )
    gcs.wait(
        lambda: gcs.armed and mode_name(gcs.custom_mode) == "OFFBOARD" and (gcs.alt_m or 0.0) > 1.0,
        30.0,
        "annpd to climb past 1 m in OFFBOARD",
    )
    return fly


def _rows_complete(log_dir) -> list[list[str]]:
    text = (log_dir / "flight.csv").read_text()
    assert text.endswith("\n")
    rows = list(csv.reader(text.splitlines()))
    assert rows[0] == list(FLIGHT_CSV_COLUMNS)
    assert all(len(row) == len(FLIGHT_CSV_COLUMNS) for row in rows), "a torn row"
    return rows


def test_kill_9_of_annpd_fly_leaves_the_vehicle_failing_safe_and_the_log_readable(tmp_path):
    with start_vehicle(speed="max") as vehicle:
        gcs = GcsWatcher(vehicle.gcs_port)
        try:
            fly = _fly_until_airborne(tmp_path, vehicle, gcs)
            # annpd is killed while the vehicle is stopped: everything the vehicle sent before is
            # then in the watcher's socket, which dates the kill in vehicle time.
            vehicle.process.send_signal(signal.SIGSTOP)
            os.waitpid(vehicle.process.pid, os.WUNTRACED)
            try:
                fly.kill()
                fly.wait()
                gcs.pump_queued()
                kill_seen_ms = gcs.time_ms
            finally:
                vehicle.process.send_signal(signal.SIGCONT)
            gcs.wait(lambda: mode_name(gcs.custom_mode) != "OFFBOARD", 5.0, "the offboard-loss failsafe")
        finally:
            gcs.close()
            fly.stdout.close()
            fly.stderr.close()
    change_ms, failsafe_mode, armed = gcs.mode_changes[-1]
    assert mode_name(failsafe_mode) == "POSCTL" and armed  # COM_OBL_RC_ACT 0: hold position
    # In vehicle time: annpd's last setpoint came at most one sample before the stop (in lockstep
    # the vehicle takes each at the sample it answers), and the ground-station link had sent up to
    # one batch (0.1 s) before it; the failsafe comes COM_OF_LOSS_T after the last setpoint, at the
    # commander's next 50 Hz check, and its heartbeat follows a 100 Hz ATTITUDE.
    loss_s = (change_ms - kill_seen_ms) / 1000.0
    print(f"kill -9 -> failsafe {loss_s:.3f} s of vehicle time after the last stamp seen before it")
    assert OFFBOARD_LOSS_TIMEOUT_S - 0.05 <= loss_s <= OFFBOARD_LOSS_TIMEOUT_S + 0.2
    (log_dir,) = (tmp_path / "logs").iterdir()
    assert len(_rows_complete(log_dir)) > 50
    report = annpd("report", log_dir, "--json", netns=False, timeout_s=60)
    assert report.returncode == 0, report.stderr
    assert json.loads(report.stdout.strip().splitlines()[-1])["completed"] is False


def test_ctrl_c_of_annpd_fly_lands_and_exits_130(tmp_path):
    with start_vehicle(speed="max") as vehicle:
        gcs = GcsWatcher(vehicle.gcs_port)
        try:
            fly = _fly_until_airborne(tmp_path, vehicle, gcs)
            fly.send_signal(signal.SIGINT)
            _, stderr = fly.communicate(timeout=20)
            gcs.wait(lambda: mode_name(gcs.custom_mode) == "AUTO.LAND", 3.0, "AUTO.LAND on the GCS link")
        finally:
            gcs.close()
    assert fly.returncode == 130, stderr
    errors = [line for line in stderr.splitlines() if line.startswith("annpd:")]
    assert len(errors) == 1 and "interrupted" in errors[0] and "Traceback" not in stderr, stderr
    (log_dir,) = (tmp_path / "logs").iterdir()
    _rows_complete(log_dir)
    summary = json.loads((log_dir / "summary.json").read_text())  # written even though cut short
    assert summary["completed"] is False


# A parent that starts the vehicle and waits; the test kills it with SIGKILL.
_PARENT = "import subprocess, sys; sys.exit(subprocess.Popen(sys.argv[1:]).wait())"


def test_exit_with_parent_lands_then_exits(tmp_path):
    offboard_port, offboard_local_port, gcs_port, gcs_local_port = free_udp_ports(4)
    stderr_path = tmp_path / "vehicle.stderr"
    with open(stderr_path, "w") as stderr_file:
        parent = subprocess.Popen(
            [
                sys.executable,
                "-c",
                _PARENT,
                sys.executable,
                "-m",
                "sim",
                "--speed",
                "max",
                "--exit-with-parent",
                "--offboard-port",
                str(offboard_port),
                "--offboard-local-port",
                str(offboard_local_port),
                "--gcs-port",
                str(gcs_port),
                "--gcs-local-port",
                str(gcs_local_port),
            ],
            stdout=subprocess.PIPE,
            stderr=stderr_file,
            text=True,
        )
    conn = mavlink_client(offboard_port)
    gcs = GcsWatcher(gcs_port)
    try:
        match = LISTENING_RE.match(parent.stdout.readline().rstrip("\n"))
        assert match is not None
        client = LockstepClient(conn, int(match[5]))
        say_hello(conn, offboard_local_port)
        client.next_sample()
        client.set_param("COM_OBL_RC_ACT", 4)  # land on offboard loss
        client.take_off_in_offboard(1.0)
        parent.kill()  # the starter dies; nobody streams setpoints
        parent.wait()
        gcs.wait(
            lambda: gcs.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND and not gcs.armed,
            20.0,
            "the orphaned vehicle to land and disarm",
        )
        wait_for(lambda: "sim: stopped at" in stderr_path.read_text(), 20.0, "the vehicle's exit line")
    finally:
        conn.close()
        gcs.close()
        if parent.poll() is None:  # a failed test: orphan the vehicle, which then lands and exits
            parent.kill()
            parent.wait()
        parent.stdout.close()
    stderr = stderr_path.read_text()
    assert "the process that started the vehicle has gone" in stderr
    assert "sim: stopped at" in stderr, stderr  # main() returned: exit status 0
    modes = [mode_name(mode) for _, mode, _ in gcs.mode_changes]
    assert "AUTO.LAND" in modes, modes
