"""``python -m sim``'s command line (docs/contracts.md §2): ports, help, the listening line, signals."""

from __future__ import annotations

import json
import os
import signal
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from support_ports import free_udp_ports
from support_vehicle import LISTENING_RE, mavlink_client, say_hello, start_vehicle, wait_message

from sim.__main__ import build_parser, link_configs


def configs(*argv: str):
    """The (offboard, gcs) UDP configs of a command line."""
    offboard, gcs = link_configs(build_parser().parse_args(list(argv)))
    assert (offboard.name, gcs.name) == ("offboard", "gcs")
    return offboard.transport, gcs.transport


def test_ports_follow_px4_sitl_instances():
    offboard, gcs = configs()
    assert (offboard.local_port, offboard.remote_port, gcs.local_port, gcs.remote_port) == (14580, 14540, 18570, 14550)
    offboard, gcs = configs("--instance", "3")
    assert (offboard.local_port, offboard.remote_port, gcs.local_port, gcs.remote_port) == (14583, 14543, 18573, 14550)
    offboard, _ = configs("--instance", "12")
    assert (offboard.local_port, offboard.remote_port) == (14592, 14549)  # PX4 caps the remote at 14549
    offboard, gcs = configs("--instance", "2", "--offboard-port", "30000", "--gcs-local-port", "0")
    assert (offboard.local_port, offboard.remote_port, gcs.local_port) == (14582, 30000, 0)


@pytest.mark.parametrize(
    "bad",
    [
        ["--speed", "0"],
        ["--speed", "fast"],
        ["--instance", "-1"],
        ["--offboard-port", "70000"],
        ["--mass-kg", "0"],
        ["--turbulence", "gale"],
    ],
)
def test_bad_options_are_refused(bad):
    with pytest.raises(SystemExit) as exit_info:
        build_parser().parse_args(bad)
    assert exit_info.value.code == 2


def test_help_documents_every_option():
    out = subprocess.run([sys.executable, "-m", "sim", "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    for option in (
        "--speed",
        "--seed",
        "--instance",
        "--wind-mps",
        "--wind-from-deg",
        "--turbulence",
        "--mass-kg",
        "--offboard-port",
        "--offboard-local-port",
        "--gcs-port",
        "--gcs-local-port",
        "--no-noise",
        "--signing-key",
        "--param",
        "--exit-with-parent",
        "--log-file",
        "--args-on-stdin",
    ):
        assert option in out.stdout


def test_listening_line_and_sigint_stop_cleanly():
    with start_vehicle("--instance", "4", "--no-noise", speed="2") as vehicle:
        assert vehicle.sysid == 5 and vehicle.speed == "2"
        conn = mavlink_client(vehicle.offboard_port)
        try:
            heartbeat = wait_message(conn, "HEARTBEAT", 3.0)
            assert heartbeat.get_srcSystem() == 5
        finally:
            conn.close()
        vehicle.process.send_signal(signal.SIGINT)
        vehicle.process.wait(5.0)
    assert vehicle.returncode == 0
    assert "sim: stopped at vehicle t=" in vehicle.stderr_text and "messages=" in vehicle.stderr_text


def test_the_vehicle_runs_on_one_thread(monkeypatch):
    """numpy's OpenBLAS would start a worker thread per core that spins after every call: the
    vehicle asks for none, unless its user says otherwise."""
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    with start_vehicle("--seed", "1") as vehicle:
        assert "numpy" in (Path(f"/proc/{vehicle.process.pid}/maps").read_text())  # it has loaded numpy
        assert len(list(Path(f"/proc/{vehicle.process.pid}/task").iterdir())) == 1


def test_boot_parameters_are_what_the_vehicle_reports_over_mavlink():
    with start_vehicle(
        "--param", "MPC_THR_HOVER=0.3", "--param", "HTE_HT_NOISE=0.01", "--param", "COM_OBL_RC_ACT=4"
    ) as v:
        conn = mavlink_client(v.offboard_port)
        try:
            say_hello(conn, v.offboard_local_port)
            assert wait_message(conn, "HEARTBEAT", 3.0) is not None  # now the client knows where to send
            values = {}
            for name in ("MPC_THR_HOVER", "HTE_HT_NOISE", "COM_OBL_RC_ACT", "HTE_ACC_GATE"):
                conn.mav.param_request_read_send(v.sysid, 1, name.encode(), -1)
                reply = wait_message(conn, "PARAM_VALUE", 3.0, lambda m, name=name: m.param_id == name)
                assert reply is not None, name
                values[name] = reply
        finally:
            conn.close()
    assert values["MPC_THR_HOVER"].param_value == pytest.approx(0.3)
    assert values["HTE_HT_NOISE"].param_value == pytest.approx(0.01)
    assert struct.unpack("<i", struct.pack("<f", values["COM_OBL_RC_ACT"].param_value))[0] == 4  # INT32, bytewise
    assert values["HTE_ACC_GATE"].param_value == pytest.approx(3.0)  # untouched: PX4's default


@pytest.mark.parametrize(
    ("assignment", "reason"),
    [
        ("MPC_USE_HTE=1", "unknown parameter MPC_USE_HTE"),  # gone from PX4 (2026-02)
        ("MPC_THR_HOVER=0.9", "outside PX4's range 0.1 .. 0.8 for MPC_THR_HOVER"),
        ("MPC_THR_HOVER=fast", "not a number: 'fast'"),
        ("MPC_THR_HOVER=inf", "not a finite number: 'inf'"),
        ("CA_METHOD=0.5", "CA_METHOD is an integer parameter"),
        ("MPC_THR_HOVER", "expected NAME=VALUE"),
    ],
)
def test_a_bad_boot_parameter_is_one_line_and_exit_2(assignment, reason):
    out = subprocess.run(
        [sys.executable, "-m", "sim", "--param", assignment], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr == f"sim: --param {assignment}: {reason}\n"


def _waiting_vehicle(stderr) -> subprocess.Popen:
    """``python -m sim --args-on-stdin``, as ``annpd`` preloads it."""
    return subprocess.Popen(
        [sys.executable, "-m", "sim", "--args-on-stdin"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=stderr,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )


def test_a_waiting_vehicle_that_gets_no_command_line_exits_0_quietly():
    vehicle = _waiting_vehicle(subprocess.PIPE)
    out, err = vehicle.communicate(b"", timeout=60)
    assert (vehicle.returncode, out, err) == (0, b"", b"")


def test_a_waiting_vehicle_runs_the_command_line_it_reads_and_logs_what_it_said_before(tmp_path):
    """The command line comes as one JSON line; --log-file then receives both what the vehicle had
    written to its regular-file stderr while it loaded and everything after."""
    log_file = tmp_path / "vehicle.log"
    offboard_port, offboard_local_port, gcs_port, gcs_local_port = free_udp_ports(4)
    args = ["--speed", "max", "--offboard-port", str(offboard_port), "--offboard-local-port", str(offboard_local_port)]
    args += ["--gcs-port", str(gcs_port), "--gcs-local-port", str(gcs_local_port), "--seed", "3"]
    args += ["--log-file", str(log_file)]
    with tempfile.TemporaryFile() as stderr:
        stderr.write(b"written before the command line\n")  # stands for a start-up warning
        stderr.flush()
        vehicle = _waiting_vehicle(stderr)
        try:
            vehicle.stdin.write(json.dumps(args).encode() + b"\n")
            vehicle.stdin.close()
            line = vehicle.stdout.readline().decode().rstrip("\n")
            match = LISTENING_RE.match(line)
            assert match is not None, line
            assert (int(match[1]), int(match[2])) == (offboard_local_port, offboard_port)
            vehicle.send_signal(signal.SIGINT)
            assert vehicle.wait(10.0) == 0
        finally:
            vehicle.kill()
            vehicle.wait()
    logged = log_file.read_text().splitlines()
    assert logged[0] == "written before the command line"
    assert logged[-1].startswith("sim: stopped at vehicle t=")


@pytest.mark.parametrize(
    ("line", "reason"),
    [
        (b"--speed max\n", "expected one line with a JSON array of strings"),
        (b'{"speed": "max"}\n', "expected one line with a JSON array of strings"),
        (b'["--mass-kg", "-1"]\n', "--mass-kg"),
    ],
)
def test_a_bad_command_line_on_stdin_is_a_usage_error(tmp_path, line, reason):
    log_file = tmp_path / "vehicle.log"
    if b"--mass-kg" in line:  # its error goes to the log it names
        line = json.dumps([*json.loads(line), "--log-file", str(log_file)]).encode() + b"\n"
    vehicle = _waiting_vehicle(subprocess.PIPE)
    out, err = vehicle.communicate(line, timeout=60)
    said = log_file.read_text() if log_file.exists() else err.decode()
    assert vehicle.returncode == 2 and out == b""
    assert reason in said.strip().splitlines()[-1]
