"""Loading mission files: the shipped ones load, and every class of error names file:line:field.

Each bad mission below marks the line the error must point at with ``# <-`` (in CSVs: ``<-``).
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import pytest
from rich.console import Console
from support_fuzz import time_limit

from annpd_cli.mission import Geofence, MissionError, describe, load_mission

MISSIONS_DIR = Path(__file__).resolve().parent.parent / "missions"
SHIPPED = sorted(MISSIONS_DIR.glob("*.toml"))

HEAD = """\
[geofence]
radius_m = 300.0
max_altitude_m = 40.0

[[phase]]
type = "takeoff"
altitude_m = 3.0
"""
LAND = """
[[phase]]
type = "land"
"""


def _marked_line(text: str) -> int | None:
    marked = [number for number, line in enumerate(text.splitlines(), start=1) if "<-" in line]
    assert len(marked) <= 1, "mark one line at most"
    return marked[0] if marked else None


def _load_error(tmp_path: Path, text: str, csv: str | None = None) -> MissionError:
    mission_path = tmp_path / "m.toml"
    mission_path.write_text(text)
    if csv is not None:
        (tmp_path / "t.csv").write_text(csv.replace("<-", ""))
    with pytest.raises(MissionError) as caught:
        load_mission(mission_path)
    return caught.value


def test_shipped_missions_exist():
    names = {path.stem for path in SHIPPED}
    assert {"paper", "hover", "dash", "mapping", "hover_failure", "figure8"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda path: path.stem)
def test_every_shipped_mission_loads_and_plans(path):
    mission = load_mission(path)
    plan = mission.plan((0.0, 0.0, 0.0))
    assert mission.name == path.stem
    assert plan.phases[0].type == "takeoff" and plan.phases[-1].type == "land"
    assert plan.duration_s > 0.0
    assert mission.geofence.contains(plan.landing_site_ned_m)


def test_paper_mission_settings_and_vehicle_args():
    mission = load_mission(MISSIONS_DIR / "paper.toml")
    assert (mission.name, mission.rate_hz, mission.reference_kind, mission.yaw_deg) == ("paper", 50.0, "paper", 0.0)
    assert mission.vehicle_args() == [
        "--seed",
        "1",
        "--wind-mps",
        "5.0",
        "--wind-from-deg",
        "270.0",
        "--turbulence",
        "light",
        "--mass-kg",
        "2.206",
    ]
    assert mission.vehicle_args(seed_override=7)[:2] == ["--seed", "7"]
    # No mass in the file: the vehicle keeps its own.
    assert "--mass-kg" not in load_mission(MISSIONS_DIR / "hover.toml").vehicle_args()
    # The authors' PX4 settings, which let the 20 m/s dash validate.
    assert mission.autopilot_params == (("MPC_XY_VEL_MAX", 20.0), ("MPC_TILTMAX_AIR", 50.0))
    assert mission.limits.horizontal_speed_mps == 20.0


def test_parameters_in_both_tables_reach_the_vehicle_and_the_flight(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text(
        "[autopilot]\nparams = { MPC_XY_VEL_MAX = 15, CA_FAILURE_MODE = 1, COM_OBL_RC_ACT = 4 }\n"
        "[vehicle]\nparams = { MPC_THR_HOVER = 0.3, SIH_WHATEVER = -2 }\n"
        + HEAD
        + '[[phase]]\ntype = "dash"\nto = [100.0, 0.0, 3.0]\nspeed_mps = 15.0\n'
        + LAND
        + '[[event]]\ntype = "motor_failure"\nmotor = 8\nat_s = 1.0\n'  # an octorotor's: checked at connect
    )
    mission = load_mission(path)
    assert mission.autopilot_params == (("MPC_XY_VEL_MAX", 15.0), ("CA_FAILURE_MODE", 1.0), ("COM_OBL_RC_ACT", 4.0))
    assert mission.limits.horizontal_speed_mps == 15.0 and mission.limits.climb_speed_mps == 3.0
    # Names the built-in vehicle may not have still load: the vehicle checks them at boot.
    assert mission.vehicle_args()[-4:] == ["--param", "MPC_THR_HOVER=0.3", "--param", "SIH_WHATEVER=-2.0"]


def test_geofence_contains():
    fence = Geofence(radius_m=10.0, max_altitude_m=5.0)
    assert fence.contains((6.0, 8.0, -5.0))  # on the boundary
    assert not fence.contains((6.0, 8.1, -1.0))
    assert not fence.contains((0.0, 0.0, -5.1))
    assert Geofence().contains((1e6, 1e6, -1e6))


CASES = {
    "toml syntax": (HEAD + "speed_mps = = 2.0  # <-\n" + LAND, "toml", "Invalid value"),
    "unknown top-level key": ('colour = "red"  # <-\n' + HEAD + LAND, "colour", "unknown key"),
    "unknown phase key with hint": (
        HEAD + '[[phase]]\ntype = "dash"\nto = [10.0, 0.0, 3.0]\nspeed = 2.0  # <-\n' + LAND,
        "phase[2].speed",
        "did you mean 'speed_mps'",
    ),
    "wrong type": (
        HEAD + '[[phase]]\ntype = "dash"\nto = [10.0, 0.0, 3.0]\nspeed_mps = "fast"  # <-\n' + LAND,
        "phase[2].speed_mps",
        "expected a number",
    ),
    "bool is not a number": (
        HEAD + '[[phase]]\ntype = "hover"\nduration_s = true  # <-\n' + LAND,
        "phase[2].duration_s",
        "expected a number",
    ),
    "rate out of range": ("[settings]\nrate_hz = 1  # <-\n" + HEAD + LAND, "settings.rate_hz", "must be > 2 Hz"),
    "unknown reference kind": (
        '[settings]\nreference = "fast"  # <-\n' + HEAD + LAND,
        "settings.reference",
        "not one of: paper, smooth",
    ),
    "smooth limit with paper reference": (
        "[settings]\nmax_accel_mps2 = 5.0  # <-\n" + HEAD + LAND,
        "settings.max_accel_mps2",
        'only used with reference = "smooth"',
    ),
    "bad name": ('name = "my mission"  # <-\n' + HEAD + LAND, "name", "names the log folder"),
    "unknown wind key": (
        "[vehicle]\nwind = { speed = 5.0 }  # <-\n" + HEAD + LAND,
        "vehicle.wind.speed",
        "did you mean 'speed_mps'",
    ),
    "bad turbulence": (
        '[vehicle]\nwind = { speed_mps = 5.0, turbulence = "gusty" }  # <-\n' + HEAD + LAND,
        "vehicle.wind.turbulence",
        "not one of: none, light, moderate, severe",
    ),
    "mass out of range": ("[vehicle]\nmass_kg = 0.0  # <-\n" + HEAD + LAND, "vehicle.mass_kg", "must be > 0 kg"),
    "missing required key points at its table": (
        HEAD + '[[phase]]  # <-\ntype = "dash"\nspeed_mps = 2.0\n' + LAND,
        "phase[2].to",
        "missing",
    ),
    "a leg needs its speed": (
        HEAD + '[[phase]]  # <-\ntype = "dash"\nto = [10.0, 0.0, 3.0]\n' + LAND,
        "phase[2].speed_mps",
        "missing (required)",
    ),
    "point of the wrong size": (
        HEAD + '[[phase]]\ntype = "waypoints"\nspeed_mps = 2.0\npoints = [\n'
        "  [1.0, 0.0, 3.0],\n  [2.0, 0.0],  # <-\n]\n" + LAND,
        "phase[2].points[2]",
        "expected [north_m, east_m, altitude_m]",
    ),
    "underground point": (
        HEAD + '[[phase]]\ntype = "dash"\nto = [10.0, 0.0, 0.0]  # <-\nspeed_mps = 2.0\n' + LAND,
        "phase[2].to[3]",
        "altitude must be > 0 m",
    ),
    "horizontal speed beyond the vehicle": (
        HEAD + '[[phase]]\ntype = "dash"\nto = [100.0, 0.0, 3.0]\nspeed_mps = 25.0  # <-\n' + LAND,
        "phase[2].speed_mps",
        "must be <= 20 m/s",
    ),
    "climb faster than the vehicle": (
        HEAD + '[[phase]]\ntype = "waypoints"\npoints = [[1.0, 0.0, 20.0]]\nspeed_mps = 10.0  # <-\n' + LAND,
        "phase[2].speed_mps",
        "climbs at 9.98 m/s; the vehicle climbs at most 3 m/s",
    ),
    "descent faster than the vehicle": (
        HEAD.replace("altitude_m = 3.0", "altitude_m = 30.0")
        + '[[phase]]\ntype = "dash"\nto = [1.0, 0.0, 3.0]\nspeed_mps = 5.0  # <-\n'
        + LAND,
        "phase[2].speed_mps",
        "descends at 5.00 m/s; the vehicle descends at most 1.5 m/s",
    ),
    "landing descent too fast": (
        HEAD + '\n[[phase]]\ntype = "land"\ndescent_mps = 2.0  # <-\n',
        "phase[2].descent_mps",
        "descends at 2.00 m/s; the vehicle descends at most 1.5 m/s (MPC_Z_VEL_MAX_DN, PX4's default",
    ),
    "landing descent beyond any PX4": (
        HEAD + '\n[[phase]]\ntype = "land"\ndescent_mps = 4.5  # <-\n',
        "phase[2].descent_mps",
        "must be <= 4 m/s",
    ),
    "a dash beyond PX4's default speed limit": (
        HEAD + '[[phase]]\ntype = "dash"\nto = [100.0, 0.0, 3.0]\nspeed_mps = 15.0  # <-\n' + LAND,
        "phase[2].speed_mps",
        "flies at most 12 m/s (MPC_XY_VEL_MAX, PX4's default; a mission may declare more in [autopilot] params)",
    ),
    "a dash beyond the speed limit the mission declares": (
        "[autopilot]\nparams = { MPC_XY_VEL_MAX = 5.0 }\n"
        + HEAD
        + '[[phase]]\ntype = "dash"\nto = [100.0, 0.0, 3.0]\nspeed_mps = 6.0  # <-\n'
        + LAND,
        "phase[2].speed_mps",
        "flies at most 5 m/s (MPC_XY_VEL_MAX in [autopilot] params)",
    ),
    "a climb beyond the climb limit the mission declares": (
        "[autopilot]\nparams = { MPC_Z_VEL_MAX_UP = 1.0 }\n"
        + HEAD.replace("altitude_m = 3.0", "altitude_m = 3.0\nspeed_mps = 1.5  # <-")
        + LAND,
        "phase[1].speed_mps",
        "climbs at most 1 m/s (MPC_Z_VEL_MAX_UP in [autopilot] params)",
    ),
    "not a PX4 parameter name": (
        "[autopilot]\nparams = { mpc_xy_vel_max = 20.0 }  # <-\n" + HEAD + LAND,
        "autopilot.params.mpc_xy_vel_max",
        "is not a PX4 parameter name",
    ),
    "a parameter name longer than MAVLink's 16 bytes": (
        "[vehicle]\nparams = { MPC_XY_VEL_MAX_TOO_LONG = 1.0 }  # <-\n" + HEAD + LAND,
        "vehicle.params.MPC_XY_VEL_MAX_TOO_LONG",
        "at most 16 in all",
    ),
    "a parameter that is not a number": (
        '[autopilot]\nparams = { COM_RCL_EXCEPT = "4" }  # <-\n' + HEAD + LAND,
        "autopilot.params.COM_RCL_EXCEPT",
        "expected a number, got str '4'",
    ),
    "a parameter that is a boolean": (
        "[vehicle]\nparams = { SYS_FAILURE_EN = true }  # <-\n" + HEAD + LAND,
        "vehicle.params.SYS_FAILURE_EN",
        "expected a number, got bool True",
    ),
    "a parameter annpd reads, outside PX4's range": (
        "[autopilot]\nparams = { MPC_XY_VEL_MAX = 25.0 }  # <-\n" + HEAD + LAND,
        "autopilot.params.MPC_XY_VEL_MAX",
        "outside PX4's range 0 .. 20 for MPC_XY_VEL_MAX, got 25",
    ),
    "a fraction for an integer parameter annpd reads": (
        "[autopilot]\nparams = { CA_ROTOR_COUNT = 6.5 }  # <-\n" + HEAD + LAND,
        "autopilot.params.CA_ROTOR_COUNT",
        "CA_ROTOR_COUNT is an integer parameter, got 6.5",
    ),
    "params that are not a table": (
        "[autopilot]\nparams = 20.0  # <-\n" + HEAD + LAND,
        "autopilot.params",
        "expected a table of NAME = number, got float 20.0",
    ),
    "an unknown autopilot key": (
        "[autopilot]\nparam = { MPC_XY_VEL_MAX = 20.0 }  # <-\n" + HEAD + LAND,
        "autopilot.param",
        "did you mean 'params'",
    ),
    "a motor beyond an octorotor's": (
        HEAD + LAND + '[[event]]\ntype = "motor_failure"\nmotor = 9  # <-\nat_s = 1.0\n',
        "event[1].motor",
        "must be between 1 and 8, got 9",
    ),
    "outside the geofence radius": (
        HEAD + '[[phase]]\ntype = "dash"\nto = [400.0, 0.0, 3.0]  # <-\nspeed_mps = 20.0\n' + LAND,
        "phase[2].to",
        "outside the geofence (radius 300 m, ceiling 40 m)",
    ),
    "above the geofence ceiling": (
        HEAD + '[[phase]]\ntype = "waypoints"\nspeed_mps = 2.0\npoints = [\n'
        "  [1.0, 0.0, 3.0],\n  [2.0, 0.0, 45.0],  # <-\n]\n" + LAND,
        "phase[2].points[2]",
        "waypoint 2, [2, 0, 45], is outside the geofence",
    ),
    "takeoff above the ceiling": (
        HEAD.replace("altitude_m = 3.0", "altitude_m = 50.0  # <-") + LAND,
        "phase[1].altitude_m",
        "the takeoff's top, [0, 0, 50], is outside",
    ),
    "mapping corner outside the fence": (
        HEAD + '[[phase]]  # <-\ntype = "mapping"\nlength_m = 400.0\nwidth_m = 3.0\nspeed_mps = 2.0\n' + LAND,
        "phase[2]",
        "corner 1 of the pattern",
    ),
    "mapping altitudes of the wrong count": (
        HEAD + '[[phase]]\ntype = "mapping"\nlength_m = 5.0\nwidth_m = 3.0\nlanes = 2\nspeed_mps = 2.0\n'
        "altitudes_m = [3.0, 3.0]  # <-\n" + LAND,
        "phase[2].altitudes_m",
        "expected an array of 3 numbers",
    ),
    "mapping with one lane": (
        HEAD + '[[phase]]\ntype = "mapping"\nlength_m = 5.0\nwidth_m = 3.0\nlanes = 1  # <-\nspeed_mps = 2.0\n' + LAND,
        "phase[2].lanes",
        "must be between 2 and 100, got 1",
    ),
    "first phase not a takeoff": (
        '[[phase]]\ntype = "hover"  # <-\nduration_s = 1.0\n' + LAND,
        "phase[1].type",
        "the first phase must be takeoff",
    ),
    "last phase not a land": (
        HEAD + '[[phase]]\ntype = "hover"  # <-\nduration_s = 1.0\n',
        "phase[2].type",
        "the last phase must be land",
    ),
    "land in the middle": (
        HEAD + '[[phase]]\ntype = "land"  # <-\n' + LAND,
        "phase[2].type",
        "land is only allowed as the last phase",
    ),
    "no phases": ("[settings]\nrate_hz = 50\n", "phase", "at least a takeoff and a land phase"),
    "unknown phase type": (
        HEAD + '[[phase]]\ntype = "loop"  # <-\n' + LAND,
        "phase[2].type",
        "'loop' is not one of: takeoff",
    ),
    "event motor out of range": (
        HEAD + LAND + '[[event]]\ntype = "motor_failure"\nmotor = 0  # <-\nat_s = 1.0\n',
        "event[1].motor",
        "must be between 1 and 8",
    ),
    "event on a phase that does not exist": (
        HEAD + LAND + '[[event]]\ntype = "motor_failure"\nmotor = 1\nphase = 3  # <-\n',
        "event[1].phase",
        "must be between 1 and 2",
    ),
    "event after the landing": (
        HEAD + LAND + '[[event]]\ntype = "motor_failure"\nmotor = 1\nat_s = 100.0  # <-\n',
        "event[1].at_s",
        "after the landing",
    ),
    "event after its phase": (
        HEAD
        + '[[phase]]\ntype = "hover"\nduration_s = 5.0\n'
        + LAND
        + '[[event]]\ntype = "motor_failure"\nmotor = 1\nphase = 2\nafter_s = 6.0  # <-\n',
        "event[1].after_s",
        "after the end of phase 2 (hover, 5.00 s long)",
    ),
    "event with both times": (
        HEAD + LAND + '[[event]]\ntype = "motor_failure"\nmotor = 1\nat_s = 1.0  # <-\nphase = 1\n',
        "event[1].at_s",
        "not both",
    ),
    "event with no time": (
        HEAD + LAND + '[[event]]  # <-\ntype = "motor_failure"\nmotor = 1\n',
        "event[1]",
        "not neither",
    ),
    "restore before failure": (
        HEAD + LAND + '[[event]]\ntype = "motor_restore"\nmotor = 2  # <-\nat_s = 1.0\n',
        "event[1].motor",
        "restored at 1.00 s but has not failed",
    ),
    "motor failing twice": (
        HEAD + LAND + '[[event]]\ntype = "motor_failure"\nmotor = 2\nat_s = 1.0\n'
        '[[event]]\ntype = "motor_failure"\nmotor = 2  # <-\nat_s = 1.5\n',
        "event[2].motor",
        "already failed",
    ),
    "missing trajectory file": (
        HEAD + '[[phase]]\ntype = "trajectory"\nfile = "none.csv"  # <-\n' + LAND,
        "phase[2].file",
        "no such file",
    ),
    # Bounds: every count and size a file can set (schema.MAX_*).
    "too many lanes": (
        HEAD + '[[phase]]\ntype = "mapping"\nlength_m = 5.0\nwidth_m = 3.0\nlanes = 100000000  # <-\n'
        "speed_mps = 2.0\n" + LAND,
        "phase[2].lanes",
        "must be between 2 and 100, got 100000000",
    ),
    "hover longer than a mission": (
        HEAD + '[[phase]]\ntype = "hover"\nduration_s = 1e300  # <-\n' + LAND,
        "phase[2].duration_s",
        "must be <= 3600 s",
    ),
    "legs so slow that the mission lasts over an hour": (
        HEAD + '[[phase]]  # <-\ntype = "dash"\nto = [100.0, 0.0, 3.0]\nspeed_mps = 0.01\n' + LAND,
        "phase[2]",
        "the mission would last 10002 s by the end of this phase; at most 3600 s",
    ),
    "beyond PX4's largest geofence without a geofence": (
        '[[phase]]\ntype = "takeoff"\naltitude_m = 3.0\n[[phase]]\ntype = "dash"\n'
        "to = [1e308, 1e308, 3.0]  # <-\nspeed_mps = 20.0\n" + LAND,
        "phase[2].to",
        "outside the geofence (radius 10000 m, ceiling 10000 m; PX4's largest where [geofence] sets none)",
    ),
    "a geofence beyond PX4's largest": (
        "[geofence]\nradius_m = 20000.0  # <-\n" + HEAD.removeprefix("[geofence]\nradius_m = 300.0\n") + LAND,
        "geofence.radius_m",
        "must be <= 10000 m",
    ),
    "an integer beyond any float": (
        HEAD + '[[phase]]\ntype = "hover"\nduration_s = ' + "9" * 400 + "  # <-\n" + LAND,
        "phase[2].duration_s",
        "expected a finite number, got an integer of about 400 digits",
    ),
    "an integer of more digits than Python converts": (
        HEAD + '[[phase]]\ntype = "hover"\nduration_s = ' + "9" * 5000 + "  # <-\n" + LAND,
        "toml",
        "an integer of thousands of digits",
    ),
    "too many waypoints": (
        HEAD
        + '[[phase]]\ntype = "waypoints"\nspeed_mps = 2.0\npoints = [  # <-\n'
        + "[1.0, 0.0, 3.0], [2.0, 0.0, 3.0],\n" * 501
        + "]\n"
        + LAND,
        "phase[2].points",
        "more than 1000 points (1002)",
    ),
    "too many phases": (
        HEAD + '[[phase]]\ntype = "hover"\nduration_s = 1.0\n' * 99 + "[[phase]]  # <-\n" + 'type = "land"\n',
        "phase[101]",
        "more than 100 [[phase]] tables",
    ),
    "too many events": (
        HEAD
        + LAND
        + '[[event]]\ntype = "motor_failure"\nmotor = 1\nat_s = 1.0\n' * 100
        + '[[event]]  # <-\ntype = "motor_failure"\nmotor = 1\nat_s = 1.0\n',
        "event[101]",
        "more than 100 [[event]] tables",
    ),
    "a name longer than a log folder takes": (
        'name = "' + "a" * 65 + '"  # <-\n' + HEAD + LAND,
        "name",
        "longer than 64 characters",
    ),
    "a trajectory file name with a NUL": (
        HEAD + '[[phase]]\ntype = "trajectory"\nfile = "t\\u0000.csv"  # <-\n' + LAND,
        "phase[2].file",
        "cannot hold a NUL character",
    ),
}


@pytest.mark.parametrize("text, field, message", CASES.values(), ids=CASES.keys())
def test_mission_errors_name_file_line_and_field(tmp_path, text, field, message):
    error = _load_error(tmp_path, text)
    assert (error.path, error.line, error.field) == (str(tmp_path / "m.toml"), _marked_line(text), field)
    assert message in error.message
    assert str(error) == (
        f"{error.path}:{error.line}: {field}: {error.message}"
        if error.line is not None
        else f"{error.path}: {field}: {error.message}"
    )


TRAJECTORY_PHASE = HEAD + '[[phase]]\ntype = "trajectory"\nfile = "t.csv"\n' + LAND
CSV_CASES = {
    "not a number": ("t_s,north_m,east_m,altitude_m\n0,0,0,0\n0.5,abc,0,0 <-\n", "north_m", "not a number"),
    "wrong column count": ("0,0,0,0\n0.5,1,0 <-\n", "row", "expected 4 values"),
    "time not increasing": ("# comment\n0,0,0,0\n1,0.5,0,0\n1,1,0,0 <-\n", "t_s", "does not come after"),
    "first time not zero": ("\n0.5,0,0,0 <-\n1,0,0,0\n", "t_s", "must be at t_s = 0"),
    "too fast between rows": ("0,0,0,0\n0.1,0,2.5,0 <-\n", "row", "moves 25.00 m/s horizontally"),
    "climbing too fast": ("0,0,0,0\n1,0,0,3.5 <-\n", "row", "moves 3.50 m/s up"),
    "not starting where the phase starts": ("0,1,0,0 <-\n1,1,0,0\n", "row", "starts 1.00 m from where phase 2 starts"),
    "outside the geofence": ("0,0,0,0\n30,0,350,0 <-\n", "row", "outside the geofence"),
    "underground": ("0,0,0,0\n3,0,0,-3 <-\n", "altitude_m", "at or below ground level"),
    "single row": ("0,0,0,0\n", "row", "at least 2 rows"),
    # The smooth spline divides by the square of the step: 1e-200 s divided by zero (found by fuzzing).
    "rows closer than a control step": ("0,0,0,0\n1e-200,0,0,0 <-\n1,0,0,0\n", "t_s", "at least 0.002 s apart"),
}


@pytest.mark.parametrize("csv, field, message", CSV_CASES.values(), ids=CSV_CASES.keys())
def test_trajectory_csv_errors_name_the_csv_line(tmp_path, csv, field, message):
    error = _load_error(tmp_path, TRAJECTORY_PHASE, csv)
    assert (error.path, error.line, error.field) == (str(tmp_path / "t.csv"), _marked_line(csv), field)
    assert message in error.message


def test_missing_and_undecodable_mission_files(tmp_path):
    with pytest.raises(MissionError) as caught:
        load_mission(tmp_path / "absent.toml")
    assert str(caught.value) == f"{tmp_path / 'absent.toml'}: file: no such file"
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe")
    with pytest.raises(MissionError, match="not UTF-8"):
        load_mission(tmp_path / "binary.toml")


def test_phase_written_as_a_plain_table(tmp_path):
    error = _load_error(tmp_path, '[phase]  # <-\ntype = "takeoff"\n')
    assert (error.line, error.field) == (1, "phase")
    assert "expected [[phase]] tables" in error.message


FIRST_SCHEMA_EXAMPLE = """\
name = "paper"
[settings]
rate_hz = 50
reference = "paper"
yaw_deg = 0.0
[vehicle]
seed = 1
mass_kg = 2.206
wind = { speed_mps = 5.0, from_deg = 270.0, turbulence = "light" }
[autopilot]
params = { MPC_XY_VEL_MAX = 20.0 }
[geofence]
radius_m = 300.0
max_altitude_m = 40.0
[[phase]]
type = "takeoff"
altitude_m = 3.0
[[phase]]
type = "dash"
to = [100.0, 0.0, 3.0]
speed_mps = 20.0
[[phase]]
type = "mapping"
origin = [100.0, 0.0, 3.0]
length_m = 5.0
width_m = 3.0
lanes = 2
heading_deg = 0.0
speed_mps = 2.0
[[phase]]
type = "waypoints"
points = [[105.0, 3.0, 4.0], [109.0, 0.0, 3.0]]
speed_mps = 2.0
[[phase]]
type = "trajectory"
file = "figure8.csv"
absolute = false
[[phase]]
type = "hover"
duration_s = 5.0
[[phase]]
type = "land"
at = [109.0, 0.0]
descent_mps = 0.5
[[event]]
type = "motor_failure"
motor = 1
at_s = 21.0
"""


def test_the_first_schema_example_still_loads(tmp_path):
    """The first schema's example mission, verbatim (comments aside): what users' own missions were written to."""
    (tmp_path / "figure8.csv").write_text((MISSIONS_DIR / "figure8.csv").read_text())
    (tmp_path / "example.toml").write_text(FIRST_SCHEMA_EXAMPLE)
    plan = load_mission(tmp_path / "example.toml").plan((0.0, 0.0, 0.0))
    assert [phase.type for phase in plan.phases] == [
        "takeoff",
        "dash",
        "mapping",
        "waypoints",
        "trajectory",
        "hover",
        "land",
    ]
    assert plan.landing_site_ned_m == (109.0, 0.0, 0.0)
    assert [(event.motor, event.t_s) for event in plan.events] == [(1, 21.0)]


def test_describe_lists_phases_totals_and_events():
    console = Console(width=120, record=True, file=io.StringIO())
    console.print(describe(load_mission(MISSIONS_DIR / "paper.toml")))
    text = console.export_text()
    for expected in (
        "takeoff",
        "dash",
        "mapping",
        "land",
        "total",
        "34.27",
        "136.0",
        "20.0",
        "wind 5 m/s from 270°",
        "t = 21.00 s: motor 1 fails (phase 4)",
    ):
        assert expected in text


def test_a_stem_that_cannot_name_the_log_folder_asks_for_a_name(tmp_path):
    path = tmp_path / "my mission.toml"
    path.write_text('[[phase]]\ntype = "takeoff"\naltitude_m = 3.0\n[[phase]]\ntype = "land"\n')
    with pytest.raises(MissionError) as caught:
        load_mission(path)
    assert (caught.value.line, caught.value.field) == (None, "name")
    assert "set name" in caught.value.message


def test_trajectory_csv_lines_are_what_newlines_separate(tmp_path):
    """A U+2028 inside a comment once made a row of its tail and shifted every later line number."""
    (tmp_path / "m.toml").write_text(TRAJECTORY_PHASE)
    (tmp_path / "t.csv").write_text("# comment\u2028still comment\n0,0,0,0\n0.5,abc,0,0\n")
    error = _load_error(tmp_path, TRAJECTORY_PHASE)
    assert (error.line, error.field) == (3, "north_m")
    (tmp_path / "t.csv").write_bytes(b"0,0,0,0\n0.5,0,\xff0,0\n")
    error = _load_error(tmp_path, TRAJECTORY_PHASE)
    assert (error.path, error.line, error.field) == (str(tmp_path / "t.csv"), 2, "row")
    assert "not UTF-8" in error.message


def test_trajectory_rows_and_the_missions_points_are_bounded(tmp_path):
    rows = "".join(f"{0.1 * number:.1f},0,0,0\n" for number in range(36_001))
    (tmp_path / "t.csv").write_text(rows)
    error = _load_error(tmp_path, TRAJECTORY_PHASE)
    assert (error.path, error.line, error.field) == (str(tmp_path / "t.csv"), 36_001, "row")
    assert error.message == "more than 36000 rows"
    (tmp_path / "t.csv").write_text(rows.rsplit("\n", 2)[0] + "\n")  # 36 000 rows
    waypoints = '[[phase]]\ntype = "waypoints"\nspeed_mps = 2.0\npoints = [[0.0, 0.0, 3.0]]  # <-\n'
    text = TRAJECTORY_PHASE.replace(LAND, "\n" + waypoints + LAND)
    error = _load_error(tmp_path, text)
    assert (error.line, error.field) == (_marked_line(text), "phase[3].points")
    assert "brings the mission to 36001 waypoints, mapping corners and trajectory rows; at most 36000" in error.message


def test_files_too_large_or_endless_are_refused_at_once(tmp_path):
    """/dev/zero as a trajectory once read until the memory ran out; a FIFO without a writer blocked."""
    big = tmp_path / "big.toml"
    big.write_text(HEAD + LAND + "#" * (1 << 20))
    with pytest.raises(MissionError) as caught:
        load_mission(big)
    assert str(caught.value) == f"{big}: file: larger than 1 MiB; a mission is a few KiB of TOML"
    with pytest.raises(MissionError, match="larger than 1 MiB"):
        load_mission("/dev/zero")
    endless = HEAD + '[[phase]]\ntype = "trajectory"\nfile = "/dev/zero"  # <-\n' + LAND
    error = _load_error(tmp_path, endless)
    assert (error.line, error.field, error.message) == (
        _marked_line(endless),
        "phase[2].file",
        "/dev/zero is larger than 4 MiB",
    )
    os.mkfifo(tmp_path / "t.csv")
    with time_limit(10.0):
        error = _load_error(tmp_path, TRAJECTORY_PHASE)
    assert (error.path, error.field, error.message) == (
        str(tmp_path / "t.csv"),
        "row",
        "a trajectory needs at least 2 rows",
    )
