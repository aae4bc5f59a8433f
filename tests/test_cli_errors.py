"""Bad input ends in one line naming what is wrong and a non-zero exit, never a traceback."""

from pathlib import Path

import pytest
from support_cli import annpd

from annpd_cli.cli import exit_status
from annpd_cli.commands.errors import BadInput, CommandFailed, LinkDown
from annpd_cli.flight.errors import FlightAborted, FlightInterrupted, VehicleMismatch
from annpd_cli.link import HeartbeatLost, LinkError, TransportError
from annpd_cli.study.engine import EngineError
from annpd_cli.study.ray_engine import ClusterUnreachable, RayAddressError
from annpd_cli.study.sweep import SweepInterrupted
from annpd_cli.study.tune import TuneError, TuneFolderError


def _one_line_error(done, status: int, *words: str) -> None:
    assert done.returncode == status, (done.returncode, done.stderr)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    for word in words:
        assert word in lines[0], lines[0]


@pytest.mark.parametrize(
    "args, status, words",
    [
        (["fly", "missions/paper.toml", "--controller", "lqr"], 2, ["--controller", "lqr"]),
        (["fly", "missions/paper.toml", "--connect", "bogus://x"], 2, ["--connect", "unknown scheme"]),
        (["fly", "missions/paper.toml", "--connect", "udpin://0.0.0.0:70000"], 2, ["70000"]),
        (["fly", "missions/paper.toml", "--speed", "fast"], 2, ["--speed"]),
        (["fly", "missions/no_such_mission.toml"], 2, ["no_such_mission.toml"]),
        (["fly", "missions/paper.toml", "--signing-key", "/nonexistent/key"], 2, ["/nonexistent/key"]),
        (["fly", "missions/paper.toml", "--require-signing"], 2, ["--signing-key"]),
        (["fly", "missions/paper.toml", "--instance", "12"], 2, ["--instance", "0-9"]),
        (["fail", "motor", "0"], 2, ["motor 0", "numbered from 1"]),
        (["fail", "motor", "x"], 2, ["motor"]),
        (["fail", "motor", "1", "--connect", "serial://nodev"], 2, ["--connect"]),
        (["fly", "missions/hover.toml", "--connect", "serial:///dev/ttyNOPE:57600"], 3, ["/dev/ttyNOPE"]),
        (["fly"], 2, ["mission_file"]),
        (["fly", "missions/paper.toml", "--no-such-option"], 2, ["--no-such-option"]),
        (["compare", "missions/paper.toml", "--seeds", "9-1"], 2, ["--seeds"]),
        (["compare", "missions/paper.toml", "--controllers", "annpd,mpc"], 2, ["--controllers"]),
        (["report", "/nonexistent/log"], 2, ["/nonexistent/log"]),
        (["sweep", "missions/studies/rotor_failure_grid.toml", "--ray", "nowhere"], 2, ["--ray nowhere", "HOST:PORT"]),
        (["mission", "check", "missions/paper.toml", "--strict"], 2, ["--strict", "--connect"]),
    ],
)
def test_bad_input_is_one_line_and_nonzero(args, status, words):
    _one_line_error(annpd(*args, netns=False, timeout_s=60), status, *words)


@pytest.mark.parametrize(
    ("error", "status"),
    [
        (BadInput("x"), 2),
        (CommandFailed("x"), 1),
        (LinkDown("x"), 3),
        (FlightAborted("x"), 1),
        (VehicleMismatch("x"), 2),  # a FlightAborted found before anything was armed
        (FlightInterrupted("x"), 130),
        (LinkError("x"), 1),
        (HeartbeatLost("x"), 3),
        (TransportError("x"), 3),
        (EngineError("x"), 1),  # no Ray
        (RayAddressError("x"), 2),
        (ClusterUnreachable("x"), 3),
        (TuneError("x"), 1),
        (TuneFolderError("x"), 2),
        (SweepInterrupted(1, 2, Path("results.csv")), 130),  # a KeyboardInterrupt
        (KeyboardInterrupt(), 130),
        (ValueError("x"), None),  # no error of annpd's: a bug, shown with its traceback
    ],
)
def test_an_error_takes_the_exit_status_of_its_most_specific_class(error, status):
    assert exit_status(error) == status


def test_connect_to_nobody_fails_fast_in_one_line(udp_ports):
    (port,) = udp_ports(1)
    done = annpd(
        "fly", "missions/hover.toml", "--connect", f"udpin://127.0.0.1:{port}", "--yes", netns=False, timeout_s=60
    )
    _one_line_error(done, 3, "heartbeat", str(port))


def test_port_in_use_is_one_line(udp_ports):
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder:
        holder.bind(("127.0.0.1", 0))
        port = holder.getsockname()[1]
        done = annpd("fly", "missions/hover.toml", "--connect", f"udpin://127.0.0.1:{port}", netns=False, timeout_s=60)
    _one_line_error(done, 3, "in use", str(port))


def test_annpd_sim_is_the_vehicle_program():
    done = annpd("sim", "--help", netns=False, timeout_s=60)
    assert done.returncode == 0, done.stderr
    assert "--speed" in done.stdout and "--instance" in done.stdout


def test_mission_check_says_ok_in_one_line_and_show_describes():
    done = annpd("mission", "check", "missions/paper.toml", netns=False, timeout_s=60)
    assert done.returncode == 0 and done.stdout.count("\n") == 1 and "ok" in done.stdout, done.stdout
    shown = annpd("mission", "show", "missions/paper.toml", netns=False, timeout_s=60)
    assert shown.returncode == 0 and "dash" in shown.stdout and "mapping" in shown.stdout


def test_a_bad_mission_names_file_line_and_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        '[[phase]]\ntype = "takeoff"\naltitude_m = 3.0\n\n[[phase]]\ntype = "dash"\nto = [50.0, 0.0, 3.0]\n'
        'speed_mps = 35.0\n\n[[phase]]\ntype = "land"\n'
    )
    done = annpd("mission", "check", bad, netns=False, timeout_s=60)
    _one_line_error(done, 2, f"{bad}:8:", "phase[2].speed_mps")
    flown = annpd("fly", bad, "--speed", "max", netns=False, timeout_s=60)
    _one_line_error(flown, 2, f"{bad}:8:", "phase[2].speed_mps")
