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
