"""A mission's failures and its response to one: unannounced events, ``[failure]``, the new plan.

An unannounced event is handed to the built-in vehicle with its start arguments (``--failure``,
its mission time as the time after arming) and refused with ``--connect``; ``[failure]``'s
keys are checked with the rest; the divert and land-here plans start where the vehicle is when
the failure is detected, climb (or hold), reach the site at the response's speed and land.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from support_cli import annpd

from annpd_cli.mission import MissionError, load_mission
from annpd_cli.mission.plan import response_plan

MISSION = """\
name = "failures"
[vehicle]
esc_telemetry = false
[geofence]
radius_m = 60.0
max_altitude_m = 10.0
{failure}
[[phase]]
type = "takeoff"
altitude_m = 3.0
[[phase]]
type = "dash"
to = [20.0, 0.0, 3.0]
speed_mps = 5.0
[[phase]]
type = "land"
at = [20.0, 5.0]
{events}
"""
UNANNOUNCED = (
    '[[event]]\ntype = "motor_failure"\nmotor = 2\nphase = 2\nafter_s = 1.5\nannounced = false\nkind = "prop"\n'
)
SCRIPTED = '[[event]]\ntype = "motor_failure"\nmotor = 4\nat_s = 5.0\n'


def _mission(tmp_path: Path, failure: str = "", events: str = "") -> Path:
    path = tmp_path / "failures.toml"
    path.write_text(MISSION.format(failure=failure, events=events))
    return path


def test_an_unannounced_failure_goes_to_the_built_in_vehicle_with_its_start_arguments(tmp_path):
    mission = load_mission(_mission(tmp_path, events=UNANNOUNCED + SCRIPTED))
    args = mission.vehicle_args()
    takeoff_s = 2.0  # 3 m at MPC_TKO_SPEED's 1.5 m/s
    assert args[args.index("--failure") + 1] == f"motor=2,kind=prop,after_arm_s={takeoff_s + 1.5!r}"
    assert args.count("--failure") == 1 and "--no-esc-telemetry" in args  # the scripted one is annpd's to send
    assert [event.motor for event in mission.unannounced_events()] == [2]
    announced = [event for event in mission.plan((0.0, 0.0, 0.0)).events if event.announced]
    assert [(event.motor, event.t_s) for event in announced] == [(4, 5.0)]


@pytest.mark.parametrize(
    "failure, events, field, words",
    [
        ("", UNANNOUNCED.replace("motor_failure", "motor_restore"), "event[1].announced", "only a motor_failure"),
        ("", SCRIPTED + 'kind = "esc"\n', "event[1].kind", "only an unannounced failure"),
        ('[failure]\nresponse = "land"\nspeed_mps = 3.0\n', "", "failure.speed_mps", 'response = "divert"'),
        ('[failure]\nresponse = "divert"\naltitude_m = 12.0\n', "", "failure.altitude_m", "ceiling, 10 m"),
        ('[failure]\nresponse = "circle"\n', "", "failure.response", "is not one of"),
    ],
)
def test_a_bad_failure_key_is_that_fields_error(tmp_path, failure, events, field, words):
    with pytest.raises(MissionError) as caught:
        load_mission(_mission(tmp_path, failure, events))
    assert caught.value.field == field and words in caught.value.message


def test_fly_with_connect_refuses_an_unannounced_failure_in_one_line(tmp_path):
    path = _mission(tmp_path, events=UNANNOUNCED)
    done = annpd("fly", path, "--connect", "udpin://127.0.0.1:14999", "--yes", netns=False, timeout_s=60)
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert f"{path}:" in line and "event[1].announced" in line and "PX4 cannot schedule one" in line


def _respond(mission, plan, t_s, here, site, **given):
    """``response_plan`` of ``plan`` at ``t_s`` from ``here`` at 2 m/s, the mission's limits."""
    return response_plan(
        plan, t_s, here, site, speed_mps=2.0, smooth_limits=mission.smooth_limits, limits=mission.limits, **given
    )


def test_the_divert_starts_where_the_vehicle_is_and_lands_at_the_site(tmp_path):
    mission = load_mission(_mission(tmp_path, events=SCRIPTED))
    plan = mission.plan((0.0, 0.0, 0.0))
    t_s, here = 3.0, (4.0, -1.0, -2.0)  # in the dash, a metre low and off the line
    new = _respond(mission, plan, t_s, here, (20.0, 5.0), altitude_m=4.0, hover_s=3.0, descent_mps=0.7)
    assert [phase.type for phase in new.phases] == ["takeoff", "dash", "divert", "hover", "land"]
    assert new.phases[1].t_end_s == t_s and new.phases[2].t_start_s == t_s
    assert new.reference(2.5).position_ned_m == plan.reference(2.5).position_ned_m  # what was flown stays
    assert new.reference(t_s).position_ned_m == here
    climb_s, leg_s = 2.0 / 2.0, math.dist((4.0, -1.0), (20.0, 5.0)) / 2.0  # up 2 m and across, at 2 m/s
    assert new.reference(t_s + climb_s).position_ned_m == pytest.approx((4.0, -1.0, -4.0))
    assert new.phases[2].t_end_s == pytest.approx(t_s + climb_s + leg_s)
    assert new.reference(new.phases[3].t_end_s).position_ned_m == pytest.approx((20.0, 5.0, -4.0))
    assert new.duration_s == pytest.approx(new.phases[4].t_start_s + 4.0 / 0.7)
    assert new.landing_site_ned_m == (20.0, 5.0, 0.0)
    assert [(event.motor, event.t_s) for event in new.events] == [(4, 5.0)]  # the scripted events to come


def test_landing_where_it_is_holds_then_descends_there(tmp_path):
    mission = load_mission(_mission(tmp_path))
    plan = mission.plan((0.0, 0.0, 0.0))
    here = (8.0, 0.5, -3.1)
    new = _respond(mission, plan, 4.0, here, None, altitude_m=3.0, hover_s=2.0, descent_mps=0.5)
    assert [phase.type for phase in new.phases] == ["takeoff", "dash", "hover", "land"]
    assert new.reference(5.9).position_ned_m == here
    assert new.landing_site_ned_m == (8.0, 0.5, 0.0) and new.duration_s == pytest.approx(6.0 + 3.1 / 0.5)
