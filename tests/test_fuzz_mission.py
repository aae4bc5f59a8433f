"""Mission files and their trajectory CSVs under fuzzing (harness: tests/support_fuzz.py).

Mutated copies of the shipped missions (and of one that uses every phase and event form) load, or
fail with a MissionError naming the mission or its CSV, the line and the field; a mission that loads
also plans and describes itself. Nothing is written beside the file and no case takes long. A seeded
sample goes through ``annpd mission check`` and ``annpd mission show``. About 10 s in all.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from hypothesis import given
from support_cli import REPO
from support_fuzz import (
    CSV_CELLS,
    accepted_or_own_error,
    fresh_folder,
    fuzz_settings,
    mutated_lines,
    no_file_written,
    run_program,
)

from annpd_cli.mission import MissionError, describe, load_mission
from annpd_cli.mission.schema import EVENT_KEYS, MISSION_KEYS, PHASE_KEYS, Key

MISSIONS_DIR = REPO / "missions"
CSV_NAME = "figure8.csv"  # the trajectory CSV the skeletons name, copied beside each case

# Every phase type and both forms of event, so that each of their keys is there to mutate.
EVERY_FORM = """\
name = "every-form"

[settings]
reference = "smooth"
max_accel_mps2 = 3.0
max_jerk_mps3 = 4.0

[vehicle]
seed = 7
mass_kg = 2.2
wind = { speed_mps = 3.0, from_deg = 90.0, turbulence = "moderate" }

[geofence]
radius_m = 200.0
max_altitude_m = 30.0

[[phase]]
type = "takeoff"
altitude_m = 4.0
speed_mps = 1.0

[[phase]]
type = "trajectory"
file = "figure8.csv"
absolute = false

[[phase]]
type = "dash"
to = [20.0, 5.0, 6.0]
speed_mps = 5.0

[[phase]]
type = "waypoints"
speed_mps = 2.0
points = [
  [22.0, 5.0, 6.0],
  [22.0, 8.0, 5.0],
]

[[phase]]
type = "mapping"
origin = [22.0, 8.0, 5.0]
length_m = 6.0
width_m = 4.0
lanes = 3
heading_deg = 90.0
speed_mps = 2.0
altitudes_m = [5.0, 5.5, 5.5, 5.0, 5.0]

[[phase]]
type = "hover"
duration_s = 3.0

[[phase]]
type = "land"
at = [24.0, 10.0]
speed_mps = 2.0
descent_mps = 0.5

[[event]]
type = "motor_failure"
motor = 3
at_s = 20.0

[[event]]
type = "motor_restore"
motor = 3
phase = 6
after_s = 1.0
"""
SKELETONS = [EVERY_FORM, *(path.read_text() for path in sorted(MISSIONS_DIR.glob("*.toml")))]
LINES = (
    "[[phase]]", "[[event]]", "[settings]", "[vehicle]", "[geofence]", "[vehicle.wind]", "[phase]", "[[phase.x]]",
    "[[settings]]", 'type = "mapping"', 'type = "trajectory"', 'type = "waypoints"', 'type = "takeoff"',
    'type = "motor_restore"', '"quoted\\"key" = 1', "'literal' = 2", "a.b.c = 3", "points = [[1.0, 2.0, 3.0],",
    '[[event]]\ntype = "motor_failure"\nmotor = 1\nat_s = 1.0',
)  # fmt: skip


def _all_key_names(keys: tuple[Key, ...]) -> set[str]:
    names = set()
    for key in keys:
        names.add(key.name)
        names |= _all_key_names(key.keys)
    return names


KEYS = sorted(
    _all_key_names(MISSION_KEYS)
    | {name for keys in PHASE_KEYS.values() for name in _all_key_names(keys)}
    | _all_key_names(EVENT_KEYS)
    | {"type"}
)
CSV_SKELETONS = [
    (MISSIONS_DIR / CSV_NAME).read_text(),
    "t_s,north_m,east_m,altitude_m\n0,0,0,0\n0.5,0.5,0,0.1\n1.0,1.0,0.5,0.2\n# end\n2.0,1.0,1.0,0.0\n",
]
CSV_LINES = ("t_s,north_m,east_m,altitude_m", "# comment", "", "0,0,0,0", "0.001,0,0,0", "1e9,0,0,0", ",,,", "\r")


def test_the_skeletons_are_valid_missions(tmp_path):
    shutil.copy(MISSIONS_DIR / CSV_NAME, tmp_path / CSV_NAME)
    for number, skeleton in enumerate(SKELETONS):
        (tmp_path / f"{number}.toml").write_text(skeleton)
        load_mission(tmp_path / f"{number}.toml")
    for skeleton in CSV_SKELETONS:
        (tmp_path / CSV_NAME).write_text(skeleton)
        load_mission(tmp_path / "0.toml")


def _check_mission(folder: Path, document: bytes) -> None:
    """The property, for one mission file in ``folder`` (which holds the CSV it may name)."""
    path = folder / "case.toml"
    path.write_bytes(document)

    def load_plan_describe():
        mission = load_mission(path)
        mission.plan((0.0, 0.0, 0.0))
        describe(mission)
        return mission

    with no_file_written(folder):
        accepted_or_own_error(load_plan_describe, MissionError, [path, folder / CSV_NAME])


@fuzz_settings(400)
@given(mutated_lines(SKELETONS, lines=LINES, keys=KEYS))
def test_mutated_missions_load_or_fail_naming_file_line_and_field(document):
    with fresh_folder() as folder:
        shutil.copy(MISSIONS_DIR / CSV_NAME, folder / CSV_NAME)
        _check_mission(folder, document)


@fuzz_settings(150)
@given(mutated_lines(CSV_SKELETONS, values=CSV_CELLS, lines=CSV_LINES, keys=()))
def test_mutated_trajectory_csvs_load_or_fail_naming_the_csv_line(document):
    with fresh_folder() as folder:
        (folder / CSV_NAME).write_bytes(document)
        _check_mission(folder, EVERY_FORM.encode())


@fuzz_settings(6)
@given(mutated_lines(SKELETONS, lines=LINES, keys=KEYS))
def test_mutated_missions_through_mission_check_and_show(document):
    with fresh_folder() as folder:
        shutil.copy(MISSIONS_DIR / CSV_NAME, folder / CSV_NAME)
        path = folder / "case.toml"
        path.write_bytes(document)
        with no_file_written(folder):
            for command in ("check", "show"):
                run_program(
                    [sys.executable, "-m", "annpd_cli", "mission", command, path],
                    statuses=(0, 2),
                    names=[str(folder)],
                    cwd=REPO,
                )
