"""The landing monitor (annpd_cli/flight/landing.py) on its own: samples in, flags and tokens out.

No link and no vehicle: a mission planned from home, estimates and the vehicle's word given by
hand, at the mission's rate.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from support_files import write_short_mission

from annpd_cli.flight.landing import (
    GROUND_CONTACT_HEIGHT_M,
    MIN_RATE_DESCENT_MPS,
    STALLED_TIME_S,
    LandingMonitor,
)
from annpd_cli.mission import load_mission
from annpd_cli.state import Estimate, Reference

RATE_HZ = 50.0
FALLBACK_AFTER_S = 5.0
OVERRUN_S = 10.0
DESCENT_MPS = 0.5


@pytest.fixture
def mission(tmp_path: Path):
    """Take off to 2 m, hover, land where it took off (at the default descent rate)."""
    return load_mission(write_short_mission(tmp_path))


def _monitor(mission) -> LandingMonitor:
    monitor = LandingMonitor(mission.geofence, DESCENT_MPS, 1.0 / RATE_HZ, FALLBACK_AFTER_S, OVERRUN_S)
    monitor.begin(mission.plan((0.0, 0.0, 0.0)), 0.0)
    return monitor


def _at(z_m: float, vz_mps: float = 0.0, north_m: float = 0.0) -> Estimate:
    return Estimate(0.0, (north_m, 0.0, z_m), (0.0, 0.0, vz_mps))


def test_ground_contact_needs_the_land_phase_and_both_reference_and_estimate_down(mission):
    monitor = _monitor(mission)
    plan = monitor.plan
    land_start_s = plan.phases[-1].t_start_s
    tokens: list[str] = []
    on_ground = Reference((0.0, 0.0, 0.0))
    # Before the land phase nothing counts, however low (the takeoff starts on the ground).
    monitor.watch_ground(0.0, on_ground, _at(0.0), tokens)
    assert not monitor.ground_contact and tokens == []
    # In the land phase with the reference still up: no contact.
    monitor.watch_ground(land_start_s, Reference((0.0, 0.0, -1.0)), _at(-0.05), tokens)
    assert not monitor.ground_contact
    # Reference at the ground, the estimate just above it: contact, once.
    t_s = plan.duration_s
    monitor.watch_ground(t_s, on_ground, _at(-(GROUND_CONTACT_HEIGHT_M - 0.01)), tokens)
    monitor.watch_ground(t_s + 0.02, on_ground, _at(0.0), tokens)
    assert monitor.ground_contact and monitor.ground_contact_t_s == t_s and tokens == ["ground_contact"]


def test_a_vehicle_stalled_above_the_ground_estimate_counts_as_ground_contact(mission):
    monitor = _monitor(mission)
    below_ground = Reference((0.0, 0.0, 0.3))  # the land reference goes on below the ground
    tokens: list[str] = []
    t_s = monitor.plan.duration_s + 1.0
    stalled_samples = round(STALLED_TIME_S * RATE_HZ)
    for k in range(stalled_samples):
        assert not monitor.ground_contact, f"contact after {k} stalled samples, before {STALLED_TIME_S} s"
        # 0.3 m "high" by a drifting GPS bias, and not moving.
        monitor.watch_ground(t_s + k / RATE_HZ, below_ground, _at(-0.3, vz_mps=0.02), tokens)
    assert monitor.ground_contact and tokens == ["ground_contact"]
    # A vehicle still descending is not stalled.
    moving = _monitor(mission)
    for k in range(2 * stalled_samples):
        moving.watch_ground(t_s + k / RATE_HZ, below_ground, _at(-0.3, vz_mps=0.3), [])
    assert not moving.ground_contact


def test_touchdown_is_the_vehicles_word_in_the_land_phase_or_a_disarm_after_ground_contact(mission):
    monitor = _monitor(mission)
    land_start_s = monitor.plan.phases[-1].t_start_s
    tokens: list[str] = []
    monitor.watch_vehicle(land_start_s - 0.1, _at(-1.0), True, True, tokens)  # ON_GROUND before landing
    assert not monitor.touched_down and not monitor.on_the_ground(land_start_s - 0.1, True, True)
    monitor.watch_vehicle(land_start_s, _at(-1.0), False, False, tokens)  # disarmed, but no ground contact
    assert not monitor.touched_down
    monitor.watch_vehicle(land_start_s + 0.1, _at(0.0), True, True, tokens)
    monitor.watch_vehicle(land_start_s + 0.2, _at(0.0), True, True, tokens)
    assert monitor.touched_down and tokens == ["touchdown"]

    disarmed = _monitor(mission)
    disarmed.watch_ground(disarmed.plan.duration_s, Reference((0.0, 0.0, 0.0)), _at(0.0), [])
    assert disarmed.on_the_ground(disarmed.plan.duration_s, False, False)
    assert not disarmed.on_the_ground(disarmed.plan.duration_s, False, True)


def test_no_touchdown_in_time_calls_for_the_fallback_once_then_overruns(mission):
    monitor = _monitor(mission)
    end_s = monitor.plan.duration_s
    tokens: list[str] = []
    monitor.watch_vehicle(end_s + FALLBACK_AFTER_S, _at(-0.5), False, True, tokens)
    assert not monitor.landing_fallback
    monitor.watch_vehicle(end_s + FALLBACK_AFTER_S + 0.02, _at(-0.5), False, True, tokens)
    monitor.watch_vehicle(end_s + FALLBACK_AFTER_S + 0.04, _at(-0.5), False, True, tokens)
    assert monitor.landing_fallback and tokens == ["landing_fallback:AUTO.LAND"]
    assert not monitor.overran
    monitor.watch_vehicle(end_s + FALLBACK_AFTER_S + OVERRUN_S + 0.02, _at(-0.5), False, True, tokens)
    assert monitor.overran and tokens == ["landing_fallback:AUTO.LAND"]


def test_leaving_the_geofence_is_flagged_once(mission):
    monitor = _monitor(mission)
    tokens: list[str] = []
    monitor.watch_vehicle(1.0, _at(-2.0, north_m=19.9), False, True, tokens)
    assert not monitor.geofence_breached
    monitor.watch_vehicle(1.02, _at(-2.0, north_m=20.1), False, True, tokens)
    monitor.watch_vehicle(1.04, _at(-2.0, north_m=20.2), False, True, tokens)
    assert monitor.geofence_breached and tokens == ["geofence"]


def test_who_flies_before_and_after_ground_contact_and_the_fallback(mission):
    idle = LandingMonitor(mission.geofence, DESCENT_MPS, 1.0 / RATE_HZ, FALLBACK_AFTER_S, OVERRUN_S)
    assert not idle.controller_flies("OFFBOARD", "attitude")  # the mission has not begun
    monitor = _monitor(mission)
    assert monitor.controller_flies("OFFBOARD", "attitude") and monitor.controller_flies("OFFBOARD", "position")
    monitor.watch_ground(monitor.plan.duration_s, Reference((0.0, 0.0, 0.0)), _at(0.0), [])
    # After ground contact the attitude controllers spool down; PID_FCU flies on to touchdown.
    assert not monitor.controller_flies("OFFBOARD", "attitude") and monitor.controller_flies("OFFBOARD", "position")
    late = _monitor(mission)
    late.watch_vehicle(late.plan.duration_s + FALLBACK_AFTER_S + 0.1, _at(-0.5), False, True, [])
    assert late.controller_flies("OFFBOARD", "position")  # commanded, not switched yet
    assert not late.controller_flies("AUTO.LAND", "position")  # handed over


def test_pid_fcu_descends_by_climb_rate_over_the_site_near_the_ground(mission):
    monitor = _monitor(mission)
    land_start_s = monitor.plan.phases[-1].t_start_s
    over_site = Reference((0.0, 0.0, -0.8))
    tokens: list[str] = []
    assert not monitor.descend_by_rate(land_start_s - 0.1, over_site, _at(-0.8), tokens)
    assert not monitor.descend_by_rate(land_start_s, Reference((1.0, 0.0, -2.0)), _at(-0.8, north_m=1.0), tokens)
    assert monitor.descend_by_rate(land_start_s + 1.0, over_site, _at(-0.8), tokens)
    assert monitor.descend_by_rate(land_start_s + 1.1, over_site, _at(-3.0), tokens)  # latched
    assert tokens == ["rate_descent"]
    position, velocity = monitor.rate_descent_target()
    assert position[:2] == (0.0, 0.0) and position[2] != position[2]  # z not set (NaN)
    assert velocity[2] == max(DESCENT_MPS, MIN_RATE_DESCENT_MPS) and velocity[0] != velocity[0]
