"""MAVLink 2 signing end to end: ``annpd`` and the built-in vehicle with one key.

Costs about 15 s: one short lockstep flight, two ``annpd fail motor`` runs in parallel that wait
out their command retries, one 10 s connect timeout of ``--require-signing``.
"""

from __future__ import annotations

import hashlib
import socket
import time

import pytest
from pymavlink import mavutil
from support_cli import annpd, annpd_background
from support_files import write_short_mission
from support_vehicle import (
    exit_counters,
    mavlink,
    mavlink_client,
    say_hello,
    start_vehicle,
    wait_message,
)

from annpd_cli.link import Link, load_signing_key
from sim.mavlink.signing import load_key

PASSPHRASE = b"a passphrase for annpd"


@pytest.fixture
def key_file(tmp_path):
    path = tmp_path / "passphrase.key"
    path.write_bytes(PASSPHRASE + b"\n")
    return path


@pytest.fixture
def short_mission(tmp_path):
    return write_short_mission(tmp_path)


def test_key_forms_agree_on_both_ends_and_with_mavproxy(tmp_path):
    key = hashlib.sha256(PASSPHRASE).digest()  # MAVProxy's `signing setup PASSPHRASE`
    forms = {"phrase.key": PASSPHRASE + b"\n", "raw.key": key, "hex.key": key.hex().encode() + b"\n"}
    for name, content in forms.items():
        (tmp_path / name).write_bytes(content)
        assert load_key(tmp_path / name) == key, name  # the vehicle
        assert load_signing_key(tmp_path / name) == key, name  # annpd


def test_annpd_sim_names_an_unreadable_key_in_one_line(tmp_path):
    out = annpd("sim", "--signing-key", tmp_path / "missing.key", netns=False, timeout_s=60)
    assert out.returncode == 2 and out.stdout == ""
    assert len(out.stderr.strip().splitlines()) == 1 and "missing.key" in out.stderr


def test_signed_builtin_flight_completes(tmp_path, monkeypatch, key_file, short_mission):
    out = annpd(
        "fly", short_mission, "--speed", "max", "--signing-key", key_file, "--log-dir", tmp_path / "logs", timeout_s=120
    )
    assert out.returncode == 0, out.stderr
    (log_dir,) = (tmp_path / "logs").iterdir()
    counters = exit_counters((log_dir / "vehicle.log").read_text())
    assert counters["bad_signature"] == 0 and counters["handled"] > 100, counters
    # Everything the vehicle sent, as annpd logged it, carries a signature made with the key.
    monkeypatch.setenv("MAVLINK20", "1")  # mavutil picks its MAVLink 2 parser when the log is opened
    tlog = mavutil.mavlink_connection(str(log_dir / "telemetry.tlog"), dialect="common")
    tlog.setup_signing(hashlib.sha256(PASSPHRASE).digest(), sign_outgoing=False, allow_unsigned_callback=None)
    from_vehicle = 0
    while (msg := tlog.recv_msg()) is not None:
        if msg.get_type() != "BAD_DATA" and msg.get_srcSystem() == 1:
            from_vehicle += 1
            assert msg._signed, msg
    assert tlog.mav.signing.badsig_count == 0 and from_vehicle > 100


def test_fail_motor_needs_the_vehicles_key(tmp_path, key_file):
    other_key = tmp_path / "other.key"
    other_key.write_bytes(b"another passphrase")
    with start_vehicle("--signing-key", str(key_file), speed="1") as vehicle:
        url = f"udpin://127.0.0.1:{vehicle.gcs_port}"
        signed = annpd(
            "fail",
            "motor",
            "2",
            "--connect",
            url,
            "--signing-key",
            key_file,
            "--timeout",
            "3",
            netns=False,
            timeout_s=60,
        )
        assert signed.returncode == 0, signed.stderr
        assert "ACCEPTED" in signed.stdout
        # Both refusals wait out the command's retries; run them side by side, each on a link
        # of its own (a UDP port has one listener).
        refused = [
            annpd_background("fail", "motor", "2", "--connect", url, "--timeout", "3", netns=False),
            annpd_background(
                "fail",
                "motor",
                "2",
                "--connect",
                f"udpin://127.0.0.1:{vehicle.offboard_port}",
                "--signing-key",
                other_key,
                "--timeout",
                "3",
                netns=False,
            ),
        ]
        outputs = [process.communicate(timeout=60) for process in refused]
    for process, (stdout, stderr), why in zip(refused, outputs, ("no answer", "not signed with our key"), strict=True):
        assert process.returncode != 0 and "ACCEPTED" not in stdout, stderr
        errors = [line for line in stderr.splitlines() if line.startswith("annpd:")]
        assert len(errors) == 1 and why in errors[0], stderr
    counters = exit_counters(vehicle.stderr_text)
    # The unsigned run sent the command's 4 tries (and parameter reads): all dropped. The run with
    # another key refuses the vehicle's signature itself and sends no command.
    assert counters["bad_signature"] >= 4, counters


def test_signed_vehicle_drops_an_unsigned_clients_commands_and_setpoints(key_file):
    with start_vehicle("--signing-key", str(key_file), speed="max") as vehicle:
        conn = mavlink_client(vehicle.offboard_port)
        try:
            say_hello(conn, vehicle.offboard_local_port)  # an unsigned HEARTBEAT: accepted, as PX4
            first = wait_message(conn, "LOCAL_POSITION_NED", 3.0)
            assert first is not None and first.time_boot_ms == 0  # it woke the lockstep vehicle
            conn.mav.command_long_send(vehicle.sysid, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
            conn.mav.set_attitude_target_send(0, vehicle.sysid, 1, 7, [1.0, 0.0, 0.0, 0.0], 0, 0, 0, 0.9)
            conn.mav.param_request_read_send(vehicle.sysid, 1, b"MPC_THR_HOVER", -1)
            # The setpoint matched the t = 0 sample, yet was dropped: the vehicle waited 0.5 s, then
            # went on at real time. Any answer would have come at once, before it moved on.
            answers = []
            while (msg := wait_message(conn, ["COMMAND_ACK", "PARAM_VALUE", "LOCAL_POSITION_NED"], 10.0)) is not None:
                if msg.get_type() != "LOCAL_POSITION_NED":
                    answers.append(msg.get_type())
                elif msg.time_boot_ms > 0:
                    break
            assert msg is not None and answers == []
            heartbeat = wait_message(conn, "HEARTBEAT", 2.0)
            assert not heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        finally:
            conn.close()
    counters = exit_counters(vehicle.stderr_text)
    assert counters["bad_signature"] >= 3 and counters["handled"] >= 1, counters
    assert "lockstep fallbacks 1," in vehicle.stderr_text


def test_require_signing_refuses_an_unsigned_vehicle_in_one_line(tmp_path, key_file, short_mission):
    with start_vehicle(speed="1") as vehicle:
        out = annpd(
            "fly",
            short_mission,
            "--connect",
            f"udpin://127.0.0.1:{vehicle.offboard_port}",
            "--yes",
            "--signing-key",
            key_file,
            "--require-signing",
            "--log-dir",
            tmp_path / "logs",
            netns=False,
            timeout_s=60,
        )
    assert out.returncode == 3, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "not signed" in lines[0], out.stderr


def test_link_drops_a_heartbeat_signed_with_another_key(udp_ports):
    """Without --require-signing the client accepts unsigned messages, but a message signed with
    another key is an intruder's and must still be dropped (Link's docstring says so)."""
    (port,) = udp_ports(1)
    link = Link(f"udpin://127.0.0.1:{port}", signing_key=hashlib.sha256(b"ours").digest())
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        mav.signing.secret_key = hashlib.sha256(b"theirs").digest()
        mav.signing.sign_outgoing = True
        mav.signing.timestamp = int((time.time() - 1420070400) * 100_000)
        heartbeat = mav.heartbeat_encode(mavlink.MAV_TYPE_HEXAROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 3)
        sender.sendto(heartbeat.pack(mav), ("127.0.0.1", port))
        link.wait_until(lambda: link.rejected_signatures > 0 or link.heartbeats > 0, 10.0, "the heartbeat")
        assert link.heartbeats == 0, "a heartbeat signed with another key was accepted"
        assert link.rejected_signatures == 1
    finally:
        sender.close()
        link.close()
