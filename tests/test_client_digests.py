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
        "150906d8369f84b543de648241615b9d76868b90b2542b9ec73013924ea3ba85",
        "f9c7403c0aad3272355972292cff587a0f7408169b76d65c56c74463da9fdbd3",
    ),
    "pid": (
        "d87005181b01a7b5488369e03b49bbf0eea61fb753dc33d6f517c123f9419b3e",
        "733cd06e9664b4ee58401abbcf4d2e254b28b68ffd0b87684b699ba429157c2c",
    ),
    "fcu": (
        "4a9246cd5351083a0c3730ecae2751de4529412bb568330c24c32a2ce8f67231",
        "5fddb60e122de43dcb7acaad95878323a49b8d4e65fb7dbcaead05394b98a760",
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
