"""missions/README.md's key tables and the loader cannot drift apart.

The tables are generated from ``annpd_cli/mission/schema.py``, the table the loader reads every key
through: the first test fails while the README is not what ``python -m annpd_cli.mission.readme``
writes. The others read the README's own words, independently of the schema objects, and hold the
loader to them: a key marked **required** is missing -> that field's error; any other key left out
-> the mission still loads; a value just beyond a written bound -> that field's error.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from support_files import write_mission

from annpd_cli.mission import MissionError, load_mission
from annpd_cli.mission.readme import README_BEGIN, README_END, readme_tables

README = Path(__file__).resolve().parent.parent / "missions" / "README.md"

# One valid mission per table of the README, every key on a line of its own (section, key = value).
TOP = """\
name = "base"
[settings]
reference = "smooth"
rate_hz = 50.0
yaw_deg = 0.0
max_accel_mps2 = 3.0
max_jerk_mps3 = 4.0
[vehicle]
seed = 1
mass_kg = 2.2
params = { MPC_THR_HOVER = 0.3 }
esc_telemetry = true
[vehicle.wind]
speed_mps = 1.0
from_deg = 10.0
turbulence = "light"
[autopilot]
params = { MPC_XY_VEL_MAX = 12.0 }
[geofence]
radius_m = 100.0
max_altitude_m = 20.0
[failure]
response = "divert"
model_free = "warn"
altitude_m = 10.0
speed_mps = 2.0
hover_s = 3.0
"""
TAKEOFF = '[[phase]]\ntype = "takeoff"\naltitude_m = 5.0\nspeed_mps = 1.0\n'
LAND = '[[phase]]\ntype = "land"\nat = [0.0, 0.0]\nspeed_mps = 2.0\ndescent_mps = 0.5\n'
MIDDLE = {
    "hover": "duration_s = 2.0\n",
    "dash": "to = [10.0, 0.0, 5.0]\nspeed_mps = 5.0\n",
    "mapping": "origin = [0.0, 0.0, 5.0]\nlength_m = 5.0\nwidth_m = 4.0\nlanes = 2\nheading_deg = 0.0\n"
    "speed_mps = 2.0\naltitudes_m = [5.0, 5.0, 5.0]\n",
    "waypoints": "points = [[5.0, 0.0, 5.0]]\nspeed_mps = 2.0\n",
    "trajectory": 'file = "t.csv"\nabsolute = false\n',
}
EVENT = '[[event]]\ntype = "motor_failure"\nmotor = 1\nphase = 2\nafter_s = 1.0\nannounced = false\nkind = "prop"\n'
EVENT_AT = '[[event]]\ntype = "motor_failure"\nmotor = 2\nat_s = 1.0\n'
CSV = "t_s,north_m,east_m,altitude_m\n0,0,0,0\n1,0.5,0,0\n"


def test_readme_key_tables_are_generated_from_the_schema():
    text = README.read_text(encoding="utf-8")
    start, end = text.index(README_BEGIN), text.index(README_END) + len(README_END)
    assert text[start:end] == readme_tables(), "run: python -m annpd_cli.mission.readme missions/README.md"


def _readme_rows():
    """(section, key, type, default, bound) of every key row of the README's generated tables; the
    section is "top", a phase type or "event", as the headings above each table say."""
    text = README.read_text(encoding="utf-8")
    block = text[text.index(README_BEGIN) : text.index(README_END)]
    section, rows = "top", []
    for line in block.splitlines():
        heading = re.match(r"^`(\w+)`: ", line)
        if heading:
            section = heading[1]
        elif line.startswith("Events ("):
            section = "event"
        cells = [cell.strip() for cell in line.strip("|").split("|")] if line.startswith("| `") else None
        if cells:
            rows.append((section, cells[0].strip("`"), cells[1], cells[2], cells[3]))
    return rows


ROWS = _readme_rows()


def _mission(section: str) -> str:
    """The base mission holding the keys of ``section`` (of the README's tables)."""
    if section in MIDDLE:
        return TOP + TAKEOFF + f'[[phase]]\ntype = "{section}"\n' + MIDDLE[section] + LAND
    if section == "event":
        return TOP + TAKEOFF + '[[phase]]\ntype = "hover"\nduration_s = 2.0\n' + LAND + EVENT + EVENT_AT
    return TOP + TAKEOFF + LAND


def _line_of(text: str, section: str, key: str) -> int:
    """The index of ``key``'s line in the README row's table of ``text``."""
    lines = text.split("\n")
    table, name = "", key
    if section == "top" and " " in key:  # "[settings] rate_hz", "[vehicle] wind.speed_mps"
        table, name = key[1:].split("] ")
        if "." in name:
            table, name = f"{table}.{name.split('.')[0]}", name.split(".")[1]
    if section == "top":
        start = 0 if not table else lines.index(f"[{table}]") + 1
    else:  # the table of the section's phase type (or the first event)
        start = lines.index(f'type = "{section}"') if section != "event" else lines.index("[[event]]")
    for index in range(start, len(lines)):
        if lines[index].startswith(f"{name} = "):
            return index
    raise AssertionError(f"{key} not in the base mission of {section}")


def _field(text: str, index: int, section: str, key: str) -> str:
    """The dotted field of the key on line ``index`` of ``text``, as the loader names it."""
    if section == "top":
        if " " not in key:
            return key
        table, name = key[1:].split("] ")
        return f"{table}.{name}"
    header = "[[event]]" if section == "event" else "[[phase]]"
    number = text.split("\n")[:index].count(header)
    return f"{header[2:-2]}[{number}].{key}"


def _load(tmp_path: Path, text: str):
    return load_mission(write_mission(tmp_path, text, "m.toml", {"t.csv": CSV}))


# Optional keys whose absence the README's meanings make an error, with the rule they break.
TIED_KEYS = {
    ("top", "[settings] reference"): 'only used with reference = "smooth"',  # the smooth limits are written
    ("event", "at_s"): "not neither",  # give at_s, or phase and after_s
    ("event", "phase"): "not neither",
    ("event", "announced"): "only an unannounced failure",  # the kind is written
    ("top", "[failure] response"): 'only used with response = "divert"',  # its altitude and speed are written
}


@pytest.mark.parametrize("section, key, kind, default, bound", [r for r in ROWS if not r[1].startswith("[[")])
def test_a_key_left_out_is_missing_exactly_when_the_readme_says_required(tmp_path, section, key, kind, default, bound):
    text = _mission(section)
    _load(tmp_path, text)  # the base mission is valid
    lines = text.split("\n")
    index = _line_of(text, section, key)
    del lines[index]
    if default != "**required**" and (section, key) not in TIED_KEYS:
        _load(tmp_path, "\n".join(lines))
        return
    with pytest.raises(MissionError) as caught:
        _load(tmp_path, "\n".join(lines))
    if (section, key) in TIED_KEYS:
        assert TIED_KEYS[section, key] in caught.value.message
    else:
        assert (caught.value.field, caught.value.message) == (_field(text, index, section, key), "missing (required)")


def _beyond(kind: str, bound: str) -> list[tuple[str, str]]:
    """(TOML value, relation in the error) just beyond each limit a README bound cell writes."""
    values = []
    for relation, number in re.findall(r"([<>≤≥]) (-?[\d ]+(?:\.\d+)?)", bound.split(";")[0]):
        limit = float(number.replace(" ", ""))
        step = 1 if kind == "integer" else max(abs(limit) * 1e-6, 1e-6)
        outside = {">": limit, "≥": limit - step, "<": limit, "≤": limit + step}[relation]
        value = str(int(outside)) if kind == "integer" else repr(outside)
        if kind.startswith("array of numbers"):
            value = f"[{value}, 5.0, 5.0]"
        # An integer's error says "between" or ">=" (whether it has an upper bound).
        values.append((value, "must be" if kind == "integer" else {">": ">", "≥": ">=", "<": "<", "≤": "<="}[relation]))
    integers = re.match(r"^(-?\d[\d ]*) to (\d[\d ]*)$", bound.split(";")[0])
    if integers:
        low, high = (int(part.replace(" ", "")) for part in integers.groups())
        values += [(str(low - 1), "between"), (str(high + 1), "between")]  # "2 to 100", "0 to 4 294 967 295"
    return values


BOUNDED = [(*row, value, relation) for row in ROWS for value, relation in _beyond(row[2], row[4])]


@pytest.mark.parametrize("section, key, kind, default, bound, value, relation", BOUNDED)
def test_a_value_beyond_a_readme_bound_is_that_fields_error(
    tmp_path, section, key, kind, default, bound, value, relation
):
    text = _mission(section)
    lines = text.split("\n")
    index = _line_of(text, section, key)
    name = lines[index].split(" = ")[0]
    lines[index] = f"{name} = {value}"
    with pytest.raises(MissionError) as caught:
        _load(tmp_path, "\n".join(lines))
    field = _field(text, index, section, key)
    assert caught.value.field == (f"{field}[1]" if value.startswith("[") else field)
    assert relation in caught.value.message


def test_the_readme_rows_cover_every_phase_type_and_bound():
    sections = {section for section, *_ in ROWS}
    assert sections == {"top", "takeoff", "hover", "dash", "mapping", "waypoints", "trajectory", "land", "event"}
    assert len(BOUNDED) > 40  # the bound cells were parsed, not skipped
