"""A rotor failure costs ANN-PD under a metre of altitude: each of the six rotors stopped at three
instants of the paper mission, one at take-off (t = 1 s, the heavy vehicle 0.3 m up and 0.8 m below
its climbing reference), one in the dash (t = 7 s, about 15 m/s at the tilt limit) and one while
mapping (the paper's 21 s), on the nominal vehicle and one 25 % heavier, flown over real MAVLink by
``annpd fly --speed max`` processes (``annpd_cli.flight.job``, as ``annpd compare``).

Each flight must complete, touch down without a crash within 1 m of the secure site and lose at
most 1.0 m of altitude below the reference in the 5 s after the failure (summary.json
``failure.altitude_drop_m``). The full grid (every rotor at every second, both masses, every
controller) is ``missions/studies/rotor_failure_grid.toml`` for ``annpd sweep``; its figures are
in docs/vehicle.md, "One rotor failed", with the cells where the bound does not hold (the braking
after the dash and the climb out of a mapping corner, on the heavy vehicle mostly).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from support_files import write_mission

from annpd_cli.flight.job import FlightJob, run_flight_jobs
from annpd_cli.study.spec import load_study

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "missions" / "paper.toml"
GRID = REPO / "missions" / "studies" / "rotor_failure_grid.toml"
NOMINAL_KG, HEAVY_KG = 2.206, 2.7575
TAKEOFF_S, DASH_S, MAPPING_S = 1.0, 7.0, 21.0
ALTITUDE_DROP_MAX_M = 1.0
LANDING_ERROR_MAX_M = 1.0


def _mission(tmp_path: Path, motor: int, at_s: float, mass_kg: float) -> Path:
    """paper.toml with its one motor failure moved to ``motor`` at ``at_s`` and the given mass."""
    text = PAPER.read_text(encoding="utf-8")
    text, masses = re.subn(r"(?m)^mass_kg = 2\.206\b", f"mass_kg = {mass_kg!r}", text)
    text, motors = re.subn(r"(?m)^motor = 1$", f"motor = {motor}", text)
    text, times = re.subn(r"(?m)^at_s = 21\.0$", f"at_s = {at_s!r}", text)
    assert (masses, motors, times) == (1, 1, 1), "paper.toml's [vehicle] mass or [[event]] changed"
    return write_mission(tmp_path, text, f"paper-m{motor}-t{at_s:g}-{mass_kg:g}kg.toml")


def test_annpd_loses_under_a_metre_for_any_rotor_at_takeoff_in_the_dash_and_while_mapping(tmp_path):
    cases = [
        (motor, at_s, mass_kg)
        for mass_kg in (NOMINAL_KG, HEAVY_KG)
        for at_s in (TAKEOFF_S, DASH_S, MAPPING_S)
        for motor in range(1, 7)
    ]
    jobs = [
        FlightJob(_mission(tmp_path, *case), "annpd", 1, tmp_path / "runs" / f"{index:02d}")
        for index, case in enumerate(cases)
    ]
    results = run_flight_jobs(jobs, workers=max(1, min(4, os.cpu_count() or 1)))
    failures = []
    for (motor, at_s, mass_kg), result in zip(cases, results, strict=True):
        where = f"rotor {motor} at {at_s:g} s, {mass_kg:g} kg"
        summary = result.summary
        if summary is None or result.error is not None:
            failures.append(f"{where}: did not complete ({result.error})")
            continue
        failure = summary["failure"]
        assert failure is not None and failure["motor"] == motor and failure["t_s"] == pytest.approx(at_s, abs=0.05)
        drop_m, landing_m = failure["altitude_drop_m"], summary["landing"]["error_m"]
        if not (summary["completed"] and summary["landed"]) or summary["crashed"]:
            failures.append(f"{where}: completed {summary['completed']}, landed {summary['landed']}, crashed")
        if not drop_m <= ALTITUDE_DROP_MAX_M:
            failures.append(f"{where}: altitude drop {drop_m:.3f} m > {ALTITUDE_DROP_MAX_M} m")
        if not landing_m <= LANDING_ERROR_MAX_M:
            failures.append(f"{where}: landed {landing_m:.3f} m from the site")
    assert not failures, "\n".join(failures)


def test_the_grid_study_fails_every_rotor_at_every_second_on_both_vehicles():
    """The study file ``annpd sweep`` flies for the full grid loads and spans every rotor, second and mass."""
    study = load_study(GRID)
    assert study.mission_path.resolve() == PAPER
    assert study.controllers == ("annpd", "pid", "fcu")
    assert study.grid_keys == ("event.1.motor", "event.1.at_s", "vehicle.mass_kg")
    motors, times, masses = (sorted({cell.values[i] for cell in study.cells}) for i in range(3))
    assert motors == [1, 2, 3, 4, 5, 6]
    assert times == [float(t) for t in range(1, 34)]  # take-off at 1 s to the landing at 33 s
    assert masses == [NOMINAL_KG, HEAVY_KG]
    assert len(study.cells) == 6 * 33 * 2 and study.flights == 3 * len(study.cells)
