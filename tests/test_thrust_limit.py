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
the altitude within 0.4 m of the reference from 6 s after it, and land descending at most the land
phase's descent_mps + DESCENT_TOLERANCE_MPS.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from support_files import read_csv_rows, write_mission

from annpd_cli.control.controllers import DESCENT_TOLERANCE_MPS
from annpd_cli.flight.job import FlightJob, run_flight_jobs

REPO = Path(__file__).resolve().parents[1]
MISSION = REPO / "missions" / "thrust_limit.toml"
OLD_GAINS = {
    "annpd": 'controller = "annpd"\nz_error_governor = false\n[ann_z]\nat_limit = "continue"\n',
    "pid": 'controller = "pid"\nz_error_governor = false\nz_at_limit = "continue"\n',
}
PINNED_THRUST = 0.999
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


def _cycle_figures(rows: list[dict[str, str]]) -> tuple[float, int, float, float]:
    """(longest time the thrust sat at its maximum from 2 s after the failure, s; how many times it
    did for 0.2 s or more; the largest altitude error from 6 s after the failure to the land
    phase, m; the fastest descent in the second before touchdown, m/s)."""
    rows = [row for row in rows if row["t_s"]]
    t = [float(row["t_s"]) for row in rows]
    failure_s = next(t_s for t_s, row in zip(t, rows, strict=True) if row["event"].startswith("motor_failure"))
    land_s = next(t_s for t_s, row in zip(t, rows, strict=True) if row["phase_type"] == "land")
    runs, start = [], None
    for t_s, row in zip(t, rows, strict=True):
        pinned = t_s >= failure_s + 2.0 and row["sp_thrust"] != "" and float(row["sp_thrust"]) >= PINNED_THRUST
        if pinned and start is None:
            start = t_s
        elif not pinned and start is not None:
            runs.append(t_s - start)
            start = None
    hold_m = max(
        abs(float(row["ref_z_m"]) - float(row["est_z_m"]))
        for t_s, row in zip(t, rows, strict=True)
        if failure_s + 6.0 <= t_s < land_s
    )
    touchdown_s = next(t_s for t_s, row in zip(t, rows, strict=True) if row["event"] == "touchdown")
    descent_mps = max(
        float(row["est_vz_mps"]) for t_s, row in zip(t, rows, strict=True) if touchdown_s - 1.0 <= t_s <= touchdown_s
    )
    return max(runs, default=0.0), sum(run >= 0.2 for run in runs), hold_m, descent_mps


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
    old_pinned_s, old_episodes, old_hold_m, _ = _cycle_figures(read_csv_rows(old.log_dir / "flight.csv"))
    new_pinned_s, _, new_hold_m, new_descent_mps = _cycle_figures(read_csv_rows(new.log_dir / "flight.csv"))
    assert old_pinned_s > 1.0 and old_episodes >= 3 and old_hold_m > 0.5, (old_pinned_s, old_episodes, old_hold_m)
    assert new_pinned_s <= 0.5, new_pinned_s
    assert new_hold_m <= 0.4, new_hold_m
    assert new_descent_mps <= DESCENT_MPS + DESCENT_TOLERANCE_MPS, new_descent_mps
