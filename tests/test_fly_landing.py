"""The landing rule (annpd_cli/flight/landing.py): PID_FCU's climb-rate descent, the AUTO.LAND fallback.

The flights are real ``fly`` processes on the built-in vehicle in lockstep (a few seconds each).
"""

from __future__ import annotations

import math

import pytest
from support_files import flight_csv_rows, write_short_mission
from support_fly import fly_with_options, summary_of

from annpd_cli.flight.landing import (
    MIN_RATE_DESCENT_MPS,
    RATE_DESCENT_HEIGHT_M,
    rate_descent_due,
    rate_descent_setpoint,
)
from annpd_cli.state import Estimate, Reference

SITE = (10.0, -4.0, 0.0)


def test_the_climb_rate_descent_starts_over_the_site_below_its_height():
    ground_z = 0.05
    over_low = Reference((10.0, -4.0, -0.5))
    assert rate_descent_due(over_low, Estimate(0.0, (10.3, -4.2, ground_z - 0.9), (0, 0, 0)), SITE, ground_z)
    # Higher than RATE_DESCENT_HEIGHT_M above the ground: not yet.
    high = Estimate(0.0, (10.0, -4.0, ground_z - RATE_DESCENT_HEIGHT_M - 0.1), (0, 0, 0))
    assert not rate_descent_due(over_low, high, SITE, ground_z)
    # The reference still on its way to the site: not yet, however low the vehicle is.
    on_the_way = Reference((9.0, -4.0, -0.5))
    assert not rate_descent_due(on_the_way, Estimate(0.0, (9.0, -4.0, 0.0), (0, 0, 0)), SITE, ground_z)


def test_the_climb_rate_descent_holds_the_site_and_descends_at_least_at_crawl_speed():
    position, velocity = rate_descent_setpoint(SITE, 0.7)
    assert position[:2] == SITE[:2] and math.isnan(position[2])
    assert math.isnan(velocity[0]) and math.isnan(velocity[1]) and velocity[2] == 0.7
    assert rate_descent_setpoint(SITE, 0.1)[1][2] == MIN_RATE_DESCENT_MPS == 0.3


def test_pid_fcu_lands_by_climb_rate_without_the_fallback(tmp_path):
    summary = summary_of(fly_with_options(write_short_mission(tmp_path), "fcu", tmp_path / "logs"))
    assert summary["completed"] and summary["landing"]["fallback"] is None
    rows = flight_csv_rows(tmp_path / "logs")
    descent = [r for r in rows if r["sp_vz_mps"] not in ("", "nan") and r["sp_z_m"] in ("", "nan")]
    assert descent, "no climb-rate setpoint was sent"
    assert all(float(r["sp_vz_mps"]) == pytest.approx(0.7) for r in descent)  # the land phase's descent_mps
    assert any("rate_descent" in r["event"] for r in rows)


@pytest.mark.parametrize("controller", ["annpd", "fcu"])
def test_no_touchdown_in_time_falls_back_to_auto_land_and_still_completes(tmp_path, controller):
    # Fallback due at the very end of the plan: the land reference has just reached the ground.
    done = fly_with_options(write_short_mission(tmp_path), controller, tmp_path / "logs", landing_fallback_after_s=0.0)
    summary = summary_of(done)
    assert "AUTO.LAND commanded (the landing fallback)" in done.stderr
    assert summary["completed"] and summary["landed"] and not summary["crashed"]
    assert summary["landing"]["fallback"] == "AUTO.LAND"
    assert summary["landing"]["error_m"] < 0.5
    rows = flight_csv_rows(tmp_path / "logs")
    assert any(r["mode"] == "AUTO.LAND" for r in rows)
    assert any("landing_fallback:AUTO.LAND" in r["event"] for r in rows)
    assert rows[-1]["armed"] == "0"
