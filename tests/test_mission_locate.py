"""The TOML line locator: every construct of the mission schema maps to the line it starts on."""

from __future__ import annotations

import tomllib

from annpd_cli.mission.locate import locate_lines

DOCUMENT = '''\
# a comment with = and [brackets]
name = "x # not a comment"   # trailing comment
[settings]
rate_hz = 50
[vehicle]
wind = { speed_mps = 5.0, from_deg = 270.0, turbulence = "light" }
mass.kg = 2.0
[[phase]]
type = "takeoff"

[[phase]]
points = [
  [1.0, 2.0, 3.0],  # first
  [4.0, 5.0, 6.0],
]
note = """line one
line two with [[phase]] inside"""
after = 'literal \\ no escape'
[phase.extra]
key = 1
[[event]]
"quoted key" = true
nested = [[1, 2], [3, 4]]
'''


def test_locator_maps_every_construct_to_its_line():
    tomllib.loads(DOCUMENT)  # the locator is only ever given valid TOML
    lines = locate_lines(DOCUMENT)
    expected = {
        "name": 2,
        "settings": 3,
        "settings.rate_hz": 4,
        "vehicle": 5,
        "vehicle.wind": 6,
        "vehicle.wind.turbulence": 6,
        "vehicle.mass": 7,
        "vehicle.mass.kg": 7,
        "phase[1]": 8,
        "phase[1].type": 9,
        "phase[2]": 11,
        "phase[2].points": 12,
        "phase[2].points[1]": 13,
        "phase[2].points[2][3]": 14,
        "phase[2].note": 16,
        "phase[2].after": 18,
        "phase[2].extra": 19,
        "phase[2].extra.key": 20,
        "event[1]": 21,
        "event[1].quoted key": 22,
        "event[1].nested[2][1]": 23,
    }
    assert {field: lines.get(field) for field in expected} == expected
    # A [[phase]] inside a multi-line string is text, not a third phase.
    assert "phase[3]" not in lines


def test_locator_handles_crlf_and_empty_documents():
    assert locate_lines("") == {}
    assert locate_lines("a = 1\r\n[t]\r\nb = [\r\n 2,\r\n]\r\n") == {"a": 1, "t": 2, "t.b": 3, "t.b[1]": 4}
