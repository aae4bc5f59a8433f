"""``annpd fly --connect`` and a mission's ``[autopilot] params`` on a real vehicle: the differences
are shown, set only with ``--set-params``, and put back when the flight ends, whether it lands, is
interrupted (Ctrl-C) or loses its link (then, when the link is gone for good, the line says which
values to set again by hand).

The "real" vehicle is this test's own ``python -m sim`` on free ports, at real time. What the
vehicle holds is read from it over its ground-station link after annpd has exited, and what it held
during the flight from the flight's own ``telemetry.tlog`` (the vehicle's PARAM_VALUE answers):
both independent of annpd's messages.
"""

from __future__ import annotations

import re
import signal
import subprocess
from pathlib import Path

from support_cli import ANNPD, REPO
from support_files import write_mission
from support_vehicle import mavlink_client, mavutil, say_hello, start_vehicle, wait_message

# PX4's defaults, which the built-in vehicle boots with (MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_DN).
PX4_XY_VEL_MAX = 12.0
PX4_Z_VEL_MAX_DN = 1.5
MISSION_TOML = """# A short hover that needs two autopilot parameters other than PX4's defaults.
name = "needs_params"

[autopilot]
params = { MPC_XY_VEL_MAX = 20.0, MPC_Z_VEL_MAX_DN = 2.0 }

[geofence]
radius_m = 20.0
max_altitude_m = 10.0

[[phase]]
type = "takeoff"
altitude_m = 2.0

[[phase]]
type = "hover"
duration_s = HOVER_S

[[phase]]
type = "land"
"""
EXIT_INTERRUPTED = 130
EXIT_LINK_LOST = 3
HEARTBEAT_TIMEOUT_S = 1.5  # annpd_cli.link.Link's


def _mission(directory: Path, hover_s: float = 2.0) -> Path:
    return write_mission(directory, MISSION_TOML.replace("HOVER_S", f"{hover_s:.1f}"), "needs_params.toml")


def _fly_command(vehicle, mission: Path, log_dir: Path, *extra: str) -> list[str]:
    url = f"udpin://127.0.0.1:{vehicle.offboard_port}"
    return [*ANNPD, "fly", str(mission), "--connect", url, "--yes", "--log-dir", str(log_dir), *extra]


def _vehicle_params(vehicle, names: list[str]) -> dict[str, float]:
    """What the vehicle holds now, asked over its ground-station link."""
    conn = mavlink_client(vehicle.gcs_port)
    try:
        say_hello(conn, vehicle.gcs_local_port)
        values = {}
        for name in names:
            for _ in range(5):
                conn.mav.param_request_read_send(vehicle.sysid, 1, name.encode(), -1)
                msg = wait_message(conn, "PARAM_VALUE", timeout_s=1.0, condition=lambda m, n=name: m.param_id == n)
                if msg is not None:
                    values[name] = msg.param_value
                    break
        return values
    finally:
        conn.close()


def _tlog_param_values(log_dir: Path, name: str) -> list[float]:
    """Every value the vehicle reported for ``name`` during the flight, in order (its telemetry.tlog)."""
    (tlog,) = log_dir.glob("*/telemetry.tlog")
    reader = mavutil.mavlink_connection(str(tlog), dialect="common")
    values = []
    try:
        while (msg := reader.recv_match(type="PARAM_VALUE")) is not None:
            if msg.param_id == name:
                values.append(round(msg.param_value, 3))
    finally:
        reader.close()
    return values


def test_differences_are_shown_and_set_only_with_set_params_then_restored(tmp_path):
    mission = _mission(tmp_path)
    names = ["MPC_XY_VEL_MAX", "MPC_Z_VEL_MAX_DN"]
    with start_vehicle("--seed", "1", speed="1") as vehicle:
        kept = subprocess.run(
            _fly_command(vehicle, mission, tmp_path / "kept"), cwd=REPO, capture_output=True, text=True, timeout=120
        )
        assert kept.returncode == 0, kept.stderr
        assert (
            f"{mission}:5: autopilot.params.MPC_XY_VEL_MAX: the mission needs 20, the vehicle has 12: " in kept.stderr
        )
        assert kept.stderr.count("the flight goes on with the vehicle's value (--set-params sets it)") == 2
        assert _tlog_param_values(tmp_path / "kept", "MPC_XY_VEL_MAX") == [PX4_XY_VEL_MAX]  # read, never set
        assert _vehicle_params(vehicle, names) == {
            "MPC_XY_VEL_MAX": PX4_XY_VEL_MAX,
            "MPC_Z_VEL_MAX_DN": PX4_Z_VEL_MAX_DN,
        }

        done = subprocess.run(
            _fly_command(vehicle, mission, tmp_path / "set", "--set-params"),
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert done.returncode == 0, done.stderr
        assert done.stderr.count("set for this flight, restored after it") == 2
        # Set before the flight, put back after it, last first.
        assert _tlog_param_values(tmp_path / "set", "MPC_XY_VEL_MAX") == [PX4_XY_VEL_MAX, 20.0, PX4_XY_VEL_MAX]
        assert _tlog_param_values(tmp_path / "set", "MPC_Z_VEL_MAX_DN") == [PX4_Z_VEL_MAX_DN, 2.0, PX4_Z_VEL_MAX_DN]
        assert "restored the vehicle's parameters: MPC_Z_VEL_MAX_DN = 1.5, MPC_XY_VEL_MAX = 12" in done.stderr
        assert _vehicle_params(vehicle, names) == {
            "MPC_XY_VEL_MAX": PX4_XY_VEL_MAX,
            "MPC_Z_VEL_MAX_DN": PX4_Z_VEL_MAX_DN,
        }


def _start_flight(vehicle, mission: Path, log_dir: Path) -> tuple[subprocess.Popen, list[str]]:
    """annpd fly --set-params in the background, returned once it says the hover began (the
    takeoff is over in mission time, which is vehicle time: airborne), with the progress lines
    (stderr) read so far."""
    process = subprocess.Popen(
        _fly_command(vehicle, mission, log_dir, "--set-params"),
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stderr is not None
    said = []
    for line in process.stderr:
        said.append(line)
        if "phase 2/3 hover" in line:
            return process, said
    process.wait(10)
    raise AssertionError(f"annpd fly did not reach the hover: {''.join(said)}")


def test_ctrl_c_restores_the_parameters(tmp_path):
    mission = _mission(tmp_path, hover_s=20.0)
    with start_vehicle("--seed", "1", speed="1") as vehicle:
        process, _ = _start_flight(vehicle, mission, tmp_path / "logs")
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
        assert process.returncode == EXIT_INTERRUPTED, stderr
        assert "interrupted: the vehicle is in AUTO.LAND (its heartbeat says so)" in stderr
        assert "restored the vehicle's parameters: MPC_Z_VEL_MAX_DN = 1.5, MPC_XY_VEL_MAX = 12" in stderr
        assert _vehicle_params(vehicle, ["MPC_XY_VEL_MAX"]) == {"MPC_XY_VEL_MAX": PX4_XY_VEL_MAX}


def test_a_link_lost_for_good_names_the_values_to_set_again(tmp_path):
    mission = _mission(tmp_path, hover_s=20.0)
    with start_vehicle("--seed", "1", speed="1") as vehicle:
        process, said = _start_flight(vehicle, mission, tmp_path / "logs")
        vehicle.process.send_signal(signal.SIGSTOP)  # silent until annpd has given up
        try:
            _, stderr = process.communicate(timeout=60)
        finally:
            vehicle.process.send_signal(signal.SIGCONT)
        assert process.returncode == EXIT_LINK_LOST, stderr
        line = re.search(
            r"^warning: could not restore the vehicle's parameters \(heartbeat lost: nothing from the vehicle for "
            r"(\d+\.\d) s\): set MPC_Z_VEL_MAX_DN = 1\.5, MPC_XY_VEL_MAX = 12 again by hand$",
            stderr,
            re.MULTILINE,
        )
        assert line is not None, stderr
        # The silence annpd saw: its heartbeat timeout, or more on a loaded machine (it looks every
        # 50 ms, when it gets to run).
        assert float(line[1]) >= HEARTBEAT_TIMEOUT_S, stderr
        assert "restored the" not in stderr and "set for this flight" in "".join(said)
        # What the line says: the vehicle still holds the flight's values.
        assert _vehicle_params(vehicle, ["MPC_XY_VEL_MAX"]) == {"MPC_XY_VEL_MAX": 20.0}
