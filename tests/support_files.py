"""Files the tests write and read: missions, and the CSV tables annpd writes (flight.csv, results.csv)."""

from __future__ import annotations

import csv
from pathlib import Path

SHORT_MISSION_TOML = """# Take off to 2 m, hover 2 s, land: about 9 s of vehicle time.
name = "short"

[geofence]
radius_m = 20.0
max_altitude_m = 10.0

[[phase]]
type = "takeoff"
altitude_m = 2.0

[[phase]]
type = "hover"
duration_s = 2.0

[[phase]]
type = "land"
"""


#: The paper's phases shrunk to a short flight for lockstep tests: take off to 3 m, hover 1 s, a 25 m
#: dash at 10 m/s, a 3 m x 3 m mapping of 2 lanes at 2 m/s, hover 3 s; a mission adds its land phase.
SHORT_SCENARIO_PHASES = """\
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
"""


def write_mission(directory: Path, text: str, name: str = "mission.toml", files: dict[str, str] | None = None) -> Path:
    """Write ``text`` to ``directory``/``name``, and each of ``files`` ({file name: text}, e.g. a
    trajectory CSV the mission names) beside it; returns the mission's path."""
    for file_name, file_text in (files or {}).items():
        (directory / file_name).write_text(file_text, encoding="utf-8")
    path = directory / name
    path.write_text(text, encoding="utf-8")
    return path


def write_short_mission(directory: Path) -> Path:
    """:data:`SHORT_MISSION_TOML` as ``directory``/short.toml."""
    return write_mission(directory, SHORT_MISSION_TOML, "short.toml")


def read_csv_rows(path: Path) -> list[dict[str, str]]:
    """The rows of a CSV file with a header line, as {column: text}."""
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def flight_csv_rows(log_root: Path) -> list[dict[str, str]]:
    """The rows of the one flight.csv under ``log_root`` (a ``--log-dir`` that holds one flight)."""
    (path,) = log_root.glob("*/flight.csv")
    return read_csv_rows(path)
