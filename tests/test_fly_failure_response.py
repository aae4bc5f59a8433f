"""Closed-loop flights on the built-in vehicle: a rotor lost, found by what the vehicle says and how
it flies, and the mission's response to it; a fault-free flight that finds nothing; a mode change
nobody in the flight asked for, which is a takeover: logged to the disarm, exit 1.

The failures here are scripted (annpd commands them, so it knows when they came and the latency is
measured from there) but detected as any other: the autopilot stops the motor's output, which its
SERVO_OUTPUT_RAW shows, and the collective command no longer lifts what it should.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink
from support_cli import annpd, annpd_background
from support_vehicle import GcsWatcher, start_vehicle

from annpd_cli.flightlog import read_flight_csv, read_meta

# Take off, dash 25 m at 10 m/s, a two-lane mapping pattern, hold and land at the secure site off
# to the side of the pattern; 3 m/s wind with light turbulence.
MISSION = """\
name = "{name}"
[vehicle]
seed = 4
wind = {{ speed_mps = 3.0, from_deg = 240.0, turbulence = "light" }}
[geofence]
radius_m = 60.0
max_altitude_m = 10.0
{failure}
[[phase]]
type = "takeoff"
altitude_m = 3.0
speed_mps = 1.5
[[phase]]
type = "hover"
duration_s = 1.0
[[phase]]
type = "dash"
to = [25.0, 0.0, 3.0]
speed_mps = 10.0
[[phase]]
type = "mapping"
origin = [25.0, 0.0, 3.0]
length_m = 3.0
width_m = 3.0
lanes = 2
heading_deg = 270.0
speed_mps = 2.0
[[phase]]
type = "hover"
duration_s = 3.0
[[phase]]
type = "land"
at = [20.0, 6.0]
{events}
"""
DIVERT = '[failure]\nresponse = "divert"\n'
ROTOR_2_IN_MAPPING = '[[event]]\ntype = "motor_failure"\nmotor = 2\nphase = 4\nafter_s = 1.0\n'


def _fly(
    tmp_path: Path,
    name: str,
    controller: str,
    failure: str = "",
    events: str = "",
    vehicle: str = "",
    returncode: int = 0,
) -> tuple[dict, str, Path]:
    """Fly MISSION with ``failure`` ([failure] table), ``events`` and more ``vehicle`` lines; the
    summary, fly's stderr and the log folder, once it exited ``returncode``."""
    mission = tmp_path / f"{name}.toml"
    text = MISSION.format(name=name, failure=failure, events=events)
    mission.write_text(text.replace("[vehicle]\n", "[vehicle]\n" + vehicle))
    done = annpd("fly", mission, "--controller", controller, "--speed", "max", "--log-dir", tmp_path / name)
    assert done.returncode == returncode, done.stderr[-3000:]
    (log_dir,) = (tmp_path / name).iterdir()
    return json.loads((log_dir / "summary.json").read_text()), done.stderr, log_dir


def test_annpd_finds_a_lost_rotor_and_diverts_to_the_secure_site(tmp_path):
    summary, stderr, log_dir = _fly(tmp_path, "divert", "annpd", DIVERT, ROTOR_2_IN_MAPPING)
    detection = summary["detection"]
    assert detection["failure"] == {"motor": 2, "t_s": summary["failure"]["t_s"], "from": "mission event"}
    by = {d["by"]: d for d in detection["detectors"]}
    assert set(by) == {"motor_output", "esc_telemetry", "model_free"}, detection  # FD_ACT_EN 0: no PX4 verdict
    assert detection == {**min(detection["detectors"], key=lambda d: d["t_s"]), **detection}  # the first
    assert by["motor_output"]["motor"] == by["esc_telemetry"]["motor"] == 2
    assert 0.3 <= by["motor_output"]["latency_s"] <= 0.5  # three of PX4's 10 Hz outputs, after the next one
    assert 0.0 < by["esc_telemetry"]["latency_s"] <= 1.0
    assert 0.0 < by["model_free"]["latency_s"] <= 2.0
    assert summary["response"] == {"action": "divert", "t_s": detection["t_s"]}
    assert "failure of motor 2 detected at t = " in stderr and "diverting to the secure site" in stderr
    phases = [phase["type"] for phase in summary["phases"]]
    assert phases == ["takeoff", "hover", "dash", "mapping", "divert", "hover", "land"]
    assert summary["completed"] and not summary["crashed"]
    assert summary["landing"]["target"] == [20.0, 6.0] and summary["landing"]["error_m"] < 1.0, summary["landing"]
    meta = read_meta(log_dir)
    assert meta["response"]["action"] == "divert" and len(meta["response"]["mission_phases"]) == 6
    rows = read_flight_csv(log_dir / "flight.csv")
    in_divert = rows["phase_type"] == "divert"
    assert in_divert.any() and 0.0 < rows["t_s"][in_divert][0] - detection["t_s"] < 0.021  # from the next sample


def test_pid_fcu_lands_where_it_is_when_the_mission_says_so(tmp_path):
    land = '[failure]\nresponse = "land"\nhover_s = 2.0\n'
    summary, _, log_dir = _fly(tmp_path, "land", "fcu", land, ROTOR_2_IN_MAPPING)
    # PX4's thrust, not ours: the outputs PX4 stopped lift nothing, so no deficit shows in them
    # (the motor outputs and the ESCs say it); see docs/results.md, "Failure detection".
    assert {d["by"] for d in summary["detection"]["detectors"]} == {"motor_output", "esc_telemetry"}
    assert summary["response"]["action"] == "land" and summary["completed"], summary
    rows = read_flight_csv(log_dir / "flight.csv")
    at = int(next(i for i, t in enumerate(rows["t_s"]) if t == summary["detection"]["t_s"]))
    where = (rows["est_x_m"][at], rows["est_y_m"][at])
    assert summary["landing"]["target"] == pytest.approx(list(where))
    assert summary["landing"]["error_m"] < 1.0 and math.dist(where, (20.0, 6.0)) > 3.0


@pytest.mark.parametrize("controller", ["annpd", "fcu"])
def test_a_fault_free_flight_in_wind_finds_nothing(tmp_path, controller):
    summary, stderr, _ = _fly(tmp_path, "clean", controller, DIVERT)
    assert summary["detection"] is None and summary["response"] is None, summary["detection"]
    assert summary["completed"] and "detected" not in stderr


TAKEOVER_MISSION = """\
name = "takeover"
[geofence]
radius_m = 20.0
max_altitude_m = 10.0
[[phase]]
type = "takeoff"
altitude_m = 3.0
speed_mps = 1.5
[[phase]]
type = "hover"
duration_s = 30.0
[[phase]]
type = "land"
"""


def test_a_mode_change_nobody_in_the_flight_asked_for_is_a_takeover_logged_to_the_disarm(tmp_path):
    mission = tmp_path / "takeover.toml"
    mission.write_text(TAKEOVER_MISSION)
    with start_vehicle(speed="max") as vehicle:
        gcs = GcsWatcher(vehicle.gcs_port)
        gcs.warm_up(vehicle.gcs_local_port)
        fly = annpd_background(
            "fly", mission, "--connect", f"udpin://127.0.0.1:{vehicle.offboard_port}", "--yes", "--log-dir", tmp_path,
            netns=False,
        )  # fmt: skip
        try:
            gcs.wait(lambda: gcs.armed and (gcs.alt_m or 0.0) > 2.8, 60.0, "the vehicle to climb to its hover")
            land = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 4, 6)  # AUTO.LAND
            gcs.conn.mav.command_long_send(vehicle.sysid, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, *land, 0, 0, 0, 0)
            _, stderr = fly.communicate(timeout=120)
        finally:
            gcs.close()
            if fly.poll() is None:
                fly.kill()
    assert fly.returncode == 1, stderr[-3000:]
    errors = [line for line in stderr.splitlines() if line.startswith("annpd:")]
    assert errors, stderr[-3000:]
    error = errors[-1]
    assert "PX4 took over at t = " in error and "in AUTO.LAND (no failsafe reported" in error, error
    assert "it disarmed at t = " in error
    (log_dir,) = tmp_path.glob("*-takeover-*")
    summary = json.loads((log_dir / "summary.json").read_text())
    assert summary["takeover"]["mode"] == "AUTO.LAND" and not summary["completed"] and not summary["crashed"]
    rows = read_flight_csv(log_dir / "flight.csv")
    assert rows["mode"][-1] == "AUTO.LAND" and not rows["armed"][-1] and rows["landed_state"][-1] == "ON_GROUND"
    after = rows["t_s"] > summary["takeover"]["t_s"]
    assert after.sum() > 100 and all(t == "" or math.isnan(t) for t in rows["sp_thrust"][after])


# -- failures the built-in vehicle makes happen unannounced (python -m sim --failure) -------------------


def _unannounced(kind: str) -> str:
    """Rotor 3 fails as ``kind`` 1 s into the mapping, the vehicle's doing."""
    return ROTOR_2_IN_MAPPING.replace("motor = 2", "motor = 3") + f'announced = false\nkind = "{kind}"\n'


@pytest.mark.parametrize("kind", ["stop", "prop", "esc"])
def test_an_unannounced_failure_is_found_in_the_esc_telemetry_and_annpd_diverts(tmp_path, kind):
    summary, stderr, _ = _fly(tmp_path, kind, "annpd", DIVERT, _unannounced(kind))
    detection = summary["detection"]
    assert summary["failure"] is None  # annpd commanded nothing
    assert detection["failure"]["from"] == "vehicle log" and detection["failure"]["kind"] == kind
    by = {d["by"]: d for d in detection["detectors"]}
    assert by["esc_telemetry"]["motor"] == 3 and 0.0 < by["esc_telemetry"]["latency_s"] <= 1.0, by
    assert "motor_output" not in by  # the autopilot still commands the motor it does not know is dead
    assert 0.0 < by["model_free"]["latency_s"] <= 2.0
    assert summary["response"]["action"] == "divert" and summary["completed"] and not summary["crashed"]
    assert summary["landing"]["error_m"] < 1.0, summary["landing"]
    assert f"failure of motor 3 detected at t = {by['esc_telemetry']['t_s']:.2f} s by the ESC telemetry" in stderr


def test_without_esc_telemetry_the_model_free_detector_alone_finds_it_and_may_only_warn(tmp_path):
    failure = DIVERT + 'model_free = "warn"\n'
    summary, stderr, _ = _fly(tmp_path, "blind", "annpd", failure, _unannounced("stop"), "esc_telemetry = false\n")
    assert [d["by"] for d in summary["detection"]["detectors"]] == ["model_free"]
    assert 0.0 < summary["detection"]["latency_s"] <= 2.0
    assert summary["response"]["action"] == "warn" and "only on a detection it trusts" in stderr
    assert [phase["type"] for phase in summary["phases"]][-2:] == ["hover", "land"] and summary["completed"]


def test_px4s_own_verdict_comes_within_its_hysteresis_and_a_half(tmp_path):
    summary, _, _ = _fly(tmp_path, "fd", "annpd", DIVERT, _unannounced("stop"), "params = { FD_ACT_EN = 1 }\n")
    by = {d["by"]: d for d in summary["detection"]["detectors"]}
    assert {"px4_event", "px4_text", "px4_health"} <= set(by), by
    assert all(0.0 < by[name]["latency_s"] <= 1.0 + 0.5 for name in ("px4_event", "px4_text")), by  # FD_ACT_MOT_TOUT
    assert summary["completed"] and summary["landing"]["error_m"] < 1.0  # COM_ACT_FAIL_ACT 0: a warning only


def test_px4s_failsafe_wins_annpd_logs_to_the_disarm_and_exits_1(tmp_path):
    vehicle = "params = { FD_ACT_EN = 1, COM_ACT_FAIL_ACT = 2 }\n"
    summary, stderr, log_dir = _fly(tmp_path, "failsafe", "annpd", DIVERT, _unannounced("stop"), vehicle, returncode=1)
    error = [line for line in stderr.splitlines() if line.startswith("annpd:")][-1]
    assert "PX4 took over at t = " in error and "in AUTO.LOITER (PX4's failsafe: 'Failsafe activated" in error, error
    assert "after the motor failure" in error and "it disarmed at t = " in error
    assert summary["takeover"]["mode"] == "AUTO.LOITER" and not summary["completed"] and not summary["crashed"]
    rows = read_flight_csv(log_dir / "flight.csv")
    modes = list(dict.fromkeys(rows["mode"][rows["t_s"] >= 0.0]))
    assert modes == ["OFFBOARD", "AUTO.LOITER", "AUTO.LAND"], modes  # COM_FAIL_ACT_T's hold, then PX4's landing
    assert not rows["armed"][-1] and rows["landed_state"][-1] == "ON_GROUND"
