"""A crippled vehicle near full thrust: the height loop's limit cycle with the old vertical control,
none with the saturation-aware one, on the built-in vehicle.

The flight is missions/thrust_limit.toml without its dash (the Y6 at 3.2 kg advertising
MPC_THR_HOVER 0.5: after rotor 1 stops, 4 s into a small mapping, its hover thrust is about 0.65
and the allocator, not told of the failure, gives little more at any command), flown by
``annpd fly --speed max`` processes with the default gains and with the gains that keep the old
behaviour: no vertical error governor, the vertical network or integrator going on at the thrust
limit (``at_limit = "continue"``). docs/controller.md, "At the thrust limit", says what each does.

What the cycle is, from flight.csv: the collective thrust sitting at its maximum for over a second
at a time, again and again, and the altitude swinging about the hold. The saturation-aware control
must keep the thrust off its maximum for more than 0.5 s at a time from 2 s after the failure, hold
the altitude within 0.45 m of the reference from 6 s after it (measured: 0.31 m ANN-PD, 0.39 m
PID_pos; the old behaviour 0.68 and 0.63 m), and land descending at most the land
phase's descent_mps + DESCENT_TOLERANCE_MPS.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from support_files import read_csv_rows, write_mission
from support_thrust_limit import thrust_limit_figures

from annpd_cli.control.controllers import DESCENT_TOLERANCE_MPS
from annpd_cli.flight.job import FlightJob, run_flight_jobs

REPO = Path(__file__).resolve().parents[1]
MISSION = REPO / "missions" / "thrust_limit.toml"
OLD_GAINS = {
    "annpd": 'controller = "annpd"\nz_error_governor = false\n[ann_z]\nat_limit = "continue"\n',
    "pid": 'controller = "pid"\nz_error_governor = false\nz_at_limit = "continue"\n',
}
DESCENT_MPS = 0.7


def _short_mission(tmp_path: Path) -> Path:
    """thrust_limit.toml without the dash: the mapping starts over home, the site 6 m west of it."""
    text = MISSION.read_text(encoding="utf-8")
    text, dashes = re.subn(r"(?s)\[\[phase\]\] +# 3: the dash.*?\n\n", "", text)
    text, origins = re.subn(r"origin = \[60\.0, 0\.0, 4\.0\]", "origin = [0.0, 0.0, 4.0]", text)
    text, sites = re.subn(r"at = \[66\.0, 0\.0\]", "at = [6.0, 0.0]", text)
    text, events = re.subn(r"(?m)^phase = 4$", "phase = 3", text)
    assert (dashes, origins, sites, events) == (1, 1, 1, 1), "thrust_limit.toml's phases changed"
    assert f"descent_mps = {DESCENT_MPS}" in text
    return write_mission(tmp_path, text, "thrust_limit_short.toml")


@pytest.mark.parametrize("controller", ["annpd", "pid"])
def test_the_old_vertical_control_limit_cycles_and_the_saturation_aware_one_does_not(tmp_path, controller):
    mission = _short_mission(tmp_path)
    old_gains = write_mission(tmp_path, OLD_GAINS[controller], "old-gains.toml")
    jobs = [
        FlightJob(mission, controller, 1, tmp_path / "old", gains_path=old_gains),
        FlightJob(mission, controller, 1, tmp_path / "new"),
    ]
    old, new = run_flight_jobs(jobs, workers=2)
    for result in (old, new):
        assert result.error is None and result.summary is not None and result.log_dir is not None
        assert result.summary["completed"] and result.summary["landed"] and not result.summary["crashed"]
    before = thrust_limit_figures(read_csv_rows(old.log_dir / "flight.csv"), hold_from_s=6.0)
    after = thrust_limit_figures(read_csv_rows(new.log_dir / "flight.csv"), hold_from_s=6.0)
    assert before.longest_pinned_s > 1.0 and before.pinned_episodes >= 3 and before.hold_error_m > 0.5, before
    assert after.longest_pinned_s <= 0.5, after
    assert after.hold_error_m <= 0.45, after
    assert after.touchdown_descent_mps <= DESCENT_MPS + DESCENT_TOLERANCE_MPS, after
