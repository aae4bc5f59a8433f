"""The client's behaviour pinned bit for bit: one short lockstep flight per controller, a rotor
lost while mapping, in wind and turbulence, and the digests of its flight.csv and summary.json.

tests/test_sim_vehicle.py pins the vehicle alone; these pin what annpd does with it: the
checklist, the control step, the landing rule, the event timing and the log. A change that should
not alter a flight (a restructuring, a speed-up, a new interface) leaves them as they are; one that
should says in its commit which digests it changed and why. The same seed in lockstep gives the
same bits compiled or not (docs/contracts.md §7) with the pinned numpy (requirements/test.txt).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
from support_cli import annpd
from support_files import write_mission

# Take off, dash 25 m at 10 m/s, a two-lane mapping pattern, rotor 2 (the lower rotor of the front
# right arm) lost 1 s into it, hold, land at the pattern's end: 17.6 s of mission, about 0.5 s of
# wall time per flight.
MISSION = """\
name = "digest"

[settings]
rate_hz = 50

[vehicle]
seed = 3
wind = { speed_mps = 3.0, from_deg = 240.0, turbulence = "light" }

[geofence]
radius_m = 60.0
max_altitude_m = 10.0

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
at = [28.0, 0.0]

[[event]]
type = "motor_failure"
motor = 2
phase = 4
after_s = 1.0
"""

#: controller -> (SHA-256 of flight.csv, SHA-256 of summary.json without its log folder).
DIGESTS = {
    "annpd": (
        "043ef82b8c0c73094a13367e8000572b6a479d1906a5fbba25a0a27d74e14ec8",
        "c4efa3d2adb12cc3a1c16f06fb2eb433f6889e1e89ff4fbd355b4dd2b7b292de",
    ),
    "pid": (
        "40b95573aad65f24816cbd600fa4622df55ac982df267c5e40cb935930d39ef5",
        "607c3bd3ec9d94c638a1aef8763d38e395731dcb4cce4fb18adc1f21ed2222ec",
    ),
    "fcu": (
        "8d0f768068ce558a71336847e549d284cf15ab1f5665f60f4af8e6ec638bc9c2",
        "45af2807ad62dcc4dfeaf28946972f0c2ce30dde9a9e471689727503e42183cc",
    ),
}


def _summary_digest(summary: dict) -> str:
    kept = {key: value for key, value in summary.items() if key != "log_dir"}
    return hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()


@pytest.mark.parametrize("controller", sorted(DIGESTS))
def test_a_lockstep_flight_reproduces_its_pinned_digests(tmp_path: Path, controller: str) -> None:
    mission = write_mission(tmp_path, MISSION, "digest.toml")
    done = annpd(
        "fly", mission, "--controller", controller, "--speed", "max", "--quiet", "--log-dir", tmp_path / "logs"
    )
    assert done.returncode == 0, done.stderr[-2000:]
    (log_dir,) = (tmp_path / "logs").iterdir()
    summary = json.loads((log_dir / "summary.json").read_text())
    assert summary["completed"] and summary["landed"] and summary["failure"]["motor"] == 2
    digests = (hashlib.sha256((log_dir / "flight.csv").read_bytes()).hexdigest(), _summary_digest(summary))
    assert digests == DIGESTS[controller], f"{controller}: {digests}"
