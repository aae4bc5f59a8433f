"""Planning: durations and lengths by hand, continuity of the references, the paper's failure
timing, the jerk-limited profile, trajectories, events and the landing."""

from __future__ import annotations

import math
from itertools import pairwise
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support_files import write_mission

from annpd_cli.mission import LANDING_OVERSHOOT_M, load_mission
from annpd_cli.mission.profile import jerk_limited_profile

MISSIONS_DIR = Path(__file__).resolve().parent.parent / "missions"
HOME = (0.0, 0.0, 0.0)


def _mission(tmp_path: Path, text: str, csv: str | None = None):
    return load_mission(write_mission(tmp_path, text, "m.toml", {"t.csv": csv} if csv is not None else None))


def _close(a, b, tolerance=1e-9):
    return all(abs(x - y) <= tolerance for x, y in zip(a, b, strict=True))


# -- the paper mission ------------------------------------------------------------------------------

# The authors' zig-zag (docs/scenario.md, "The scenario") with x north, y east, shifted to the dash's end.
AUTHORS_CORNERS = [(0, -5, 4), (3, -5, 4), (3, 0, 2), (6, 0, 2), (6, -5, 4), (9, -5, 4), (9, 0, 3)]


def test_paper_mission_durations_and_lengths_by_hand():
    plan = load_mission(MISSIONS_DIR / "paper.toml").plan(HOME)
    mapping_m = 2 * math.sqrt(5**2 + 1**2) + 2 * math.sqrt(5**2 + 2**2) + 3 * 3.0  # 29.968 m
    t_mapping_end = 10.0 + mapping_m / 2.0
    expected = [  # type, start, end, length, peak speed
        ("takeoff", 0.0, 3.0, 3.0, 1.0),  # 3 m at 1 m/s
        ("hover", 3.0, 5.0, 0.0, 0.0),
        ("dash", 5.0, 10.0, 100.0, 20.0),  # 100 m at 20 m/s
        ("mapping", 10.0, t_mapping_end, mapping_m, 2.0),
        ("hover", t_mapping_end, t_mapping_end + 5.0, 0.0, 0.0),  # over the secure site
        ("land", t_mapping_end + 5.0, t_mapping_end + 5.0 + 3.0 / 0.7, 3.0, 0.7),  # already there; 3 m down
    ]
    actual = [(p.type, p.t_start_s, p.t_end_s, p.length_m, p.peak_speed_mps) for p in plan.phases]
    assert [a[0] for a in actual] == [e[0] for e in expected]
    for got, want in zip(actual, expected, strict=True):
        assert got[1:] == pytest.approx(want[1:], abs=1e-9)
    assert plan.duration_s == pytest.approx(t_mapping_end + 5.0 + 3.0 / 0.7, abs=1e-9)
    assert plan.landing_site_ned_m == (109.0, 0.0, 0.0)


def test_paper_failure_falls_in_the_mapping_phase():
    plan = load_mission(MISSIONS_DIR / "paper.toml").plan(HOME)
    [event] = plan.events
    assert (event.motor, event.restore, event.t_s) == (1, False, 21.0)
    assert plan.phases[plan.phase_at(event.t_s) - 1].type == "mapping"
    # 11 s of mapping = 22 m along the pattern: on the 6th leg, (106,-5,4) -> (109,-5,4).
    north, east, down = plan.reference(21.0).position_ned_m
    assert 106.0 < north < 109.0 and east == pytest.approx(-5.0) and down == pytest.approx(-4.0)


def test_paper_mapping_passes_the_authors_waypoints_at_constant_speed():
    plan = load_mission(MISSIONS_DIR / "paper.toml").plan(HOME)
    t_s, previous = 10.0, (100.0, 0.0, -3.0)
    for x, y, altitude in AUTHORS_CORNERS:
        corner = (100.0 + x, float(y), -float(altitude))
        t_s += math.dist(previous, corner) / 2.0
        assert _close(plan.reference(t_s).position_ned_m, corner, 1e-9)
        previous = corner
    reference = plan.reference(15.0)
    assert reference.velocity_ned_mps == (0.0, 0.0, 0.0)  # "paper": no feed-forward
    assert reference.acceleration_ned_mps2 == (0.0, 0.0, 0.0)


def test_reference_before_start_and_after_landing():
    plan = load_mission(MISSIONS_DIR / "paper.toml").plan(HOME)
    assert plan.reference(-5.0).position_ned_m == HOME
    assert plan.phase_at(-5.0) == 1
    assert plan.reference(plan.duration_s).position_ned_m[2] == pytest.approx(0.0, abs=1e-9)
    assert plan.reference(plan.duration_s + 60.0).position_ned_m == (109.0, 0.0, LANDING_OVERSHOOT_M)
    assert plan.phase_at(plan.duration_s + 60.0) == 6
    assert plan.phase_at(5.0) == 3  # at a boundary the later phase wins


def test_plan_from_an_offset_start_takes_off_vertically_from_there():
    mission = load_mission(MISSIONS_DIR / "hover.toml")
    start = (0.3, -0.2, 0.05)  # on the ground, 5 cm below home's estimate
    plan = mission.plan(start)
    assert plan.reference(0.0).position_ned_m == start
    assert _close(plan.reference(plan.phases[0].t_end_s).position_ned_m, (0.3, -0.2, -5.0))
    assert plan.phases[0].t_end_s == pytest.approx(5.05 / 1.5)  # the default 1.5 m/s climb
    assert plan.landing_site_ned_m == (0.3, -0.2, 0.0)  # no `at`: lands below where it hovered


# -- continuity ---------------------------------------------------------------------------------------


def _samples(plan, dt_s):
    count = int((plan.duration_s + 2.0) / dt_s)
    return [plan.reference(k * dt_s) for k in range(count)]


@pytest.mark.parametrize("name", ["paper", "hover", "dash", "mapping", "figure8", "hover_failure"])
def test_reference_position_is_continuous(name):
    plan = load_mission(MISSIONS_DIR / f"{name}.toml").plan(HOME)
    dt_s = 2e-3
    peak_mps = max(phase.peak_speed_mps for phase in plan.phases)
    references = _samples(plan, dt_s)
    steps = [math.dist(a.position_ned_m, b.position_ned_m) for a, b in pairwise(references)]
    assert max(steps) <= peak_mps * dt_s * (1 + 1e-6)


@pytest.mark.parametrize("name", ["mapping", "figure8"])
def test_smooth_reference_velocity_is_continuous_and_consistent(name):
    mission = load_mission(MISSIONS_DIR / f"{name}.toml")
    assert mission.reference_kind == "smooth"
    plan = mission.plan(HOME)
    dt_s = 2e-3
    references = _samples(plan, dt_s)
    # No jumps: a jump of the velocity feed-forward would show as a large step between samples.
    velocity_steps = [math.dist(a.velocity_ned_mps, b.velocity_ned_mps) for a, b in pairwise(references)]
    assert max(velocity_steps) < 0.05
    # The feed-forward is the derivative of the position (central differences).
    for before, here, after in list(zip(references, references[1:], references[2:], strict=False))[::50]:
        derivative = [(b - a) / (2 * dt_s) for a, b in zip(before.position_ned_m, after.position_ned_m, strict=True)]
        assert _close(derivative, here.velocity_ned_mps, 1e-2)


def test_smooth_legs_respect_the_acceleration_and_jerk_limits():
    mission = load_mission(MISSIONS_DIR / "mapping.toml")
    limits = mission.smooth_limits
    plan = mission.plan(HOME)
    dt_s = 1e-3
    references = _samples(plan, dt_s)
    accelerations = [math.hypot(*r.acceleration_ned_mps2) for r in references]
    assert max(accelerations) == pytest.approx(limits.accel_mps2, rel=1e-9)  # the 5 m legs reach it
    jerks = [math.dist(a.acceleration_ned_mps2, b.acceleration_ned_mps2) / dt_s for a, b in pairwise(references)]
    assert max(jerks) <= limits.jerk_mps3 * (1 + 1e-6)
    assert references[-1].velocity_ned_mps == (0.0, 0.0, 0.0)


# -- the jerk-limited profile ------------------------------------------------------------------------


def _end_state(parts):
    last = parts[-1]
    t = last.duration_s
    return (
        last.s_m + last.speed_mps * t + last.accel_mps2 * t * t / 2 + last.jerk_mps3 * t**3 / 6,
        last.speed_mps + last.accel_mps2 * t + last.jerk_mps3 * t * t / 2,
        last.accel_mps2 + last.jerk_mps3 * t,
    )


def test_profile_durations_by_hand():
    # 100 m at 20 m/s, 5 m/s², 8 m/s³: jerk time a/j = 0.625 s, constant acceleration 20/5 - 0.625
    # = 3.375 s; accelerating takes 4.625 s over 20*4.625/2 = 46.25 m, braking the same; the
    # remaining 7.5 m cruise at 20 m/s take 0.375 s. Total 2*4.625 + 0.375 = 9.625 s.
    parts = jerk_limited_profile(100.0, 20.0, 5.0, 8.0)
    assert [p.duration_s for p in parts] == pytest.approx([0.625, 3.375, 0.625, 0.375, 0.625, 3.375, 0.625])
    # 3 m at 1.5 m/s, 3 m/s², 4 m/s³: 1.5*4 < 3², so the acceleration peaks at sqrt(1.5*4) below
    # the limit, jerk time sqrt(1.5/4); cruise (3 - 1.5*2*sqrt(1.5/4))/1.5 s.
    jerk_time = math.sqrt(1.5 / 4.0)
    cruise = (3.0 - 1.5 * 2 * jerk_time) / 1.5
    parts = jerk_limited_profile(3.0, 1.5, 3.0, 4.0)
    assert [p.duration_s for p in parts] == pytest.approx([jerk_time, jerk_time, cruise, jerk_time, jerk_time])
    # The mapping mission's takeoff is that profile.
    plan = load_mission(MISSIONS_DIR / "mapping.toml").plan(HOME)
    assert plan.phases[0].t_end_s == pytest.approx(4 * jerk_time + cruise)


def test_short_profiles_lower_the_peak_speed():
    # 10 m at up to 20 m/s, 5 m/s², 8 m/s³: v² + (25/8) v - 50 = 0 gives the peak speed.
    peak = (-25 / 8 + math.sqrt((25 / 8) ** 2 + 200)) / 2
    parts = jerk_limited_profile(10.0, 20.0, 5.0, 8.0)
    assert max(p.speed_mps for p in parts) == pytest.approx(peak)
    assert len(parts) == 6  # no cruise
    # 0.1 m: the acceleration limit is never reached, 2 v^1.5 / sqrt(8) = 0.1.
    parts = jerk_limited_profile(0.1, 20.0, 5.0, 8.0)
    assert max(p.speed_mps for p in parts) == pytest.approx((0.1 * math.sqrt(8) / 2) ** (2 / 3))
    assert len(parts) == 4


@settings(max_examples=200, deadline=None)
@given(distance=st.floats(1e-3, 1e3), speed=st.floats(0.1, 20.0), accel=st.floats(0.5, 15.0), jerk=st.floats(0.5, 80.0))
def test_profile_ends_at_the_distance_at_rest_within_the_limits(distance, speed, accel, jerk):
    parts = jerk_limited_profile(distance, speed, accel, jerk)
    s, v, a = _end_state(parts)
    assert s == pytest.approx(distance, rel=1e-9)
    assert abs(v) <= 1e-9 * max(1.0, speed) and abs(a) <= 1e-9 * max(1.0, accel)
    for part in parts:
        assert part.duration_s > 0.0
        assert -1e-9 <= part.speed_mps <= speed * (1 + 1e-9)
        assert abs(part.accel_mps2) <= accel * (1 + 1e-9)
        assert abs(part.jerk_mps3) == jerk or part.jerk_mps3 == 0.0


# -- phases ---------------------------------------------------------------------------------------------

TAKEOFF = '[[phase]]\ntype = "takeoff"\naltitude_m = 3.0\nspeed_mps = 1.0\n'
LAND = '[[phase]]\ntype = "land"\n'


def test_mapping_lanes_step_to_the_right_of_the_heading(tmp_path):
    # The schema's example: a 5 m x 3 m rectangle, 2 lanes, heading north; then a waypoint.
    mission = _mission(
        tmp_path,
        TAKEOFF + '[[phase]]\ntype = "mapping"\norigin = [100.0, 0.0, 3.0]\n'
        "length_m = 5.0\nwidth_m = 3.0\nlanes = 2\nheading_deg = 0.0\nspeed_mps = 2.0\n" + LAND,
    )
    plan = mission.plan(HOME)
    mapping = plan.phases[1]
    transit_s = math.dist((0, 0), (100, 0)) / 2.0
    corners = [(105.0, 0.0, -3.0), (105.0, 3.0, -3.0), (100.0, 3.0, -3.0)]
    t_s = mapping.t_start_s + transit_s
    previous = (100.0, 0.0, -3.0)
    for corner in corners:
        t_s += math.dist(previous, corner) / 2.0
        assert _close(plan.reference(t_s).position_ned_m, corner)
        previous = corner
    assert mapping.length_m == pytest.approx(100.0 + 13.0)
    assert mapping.t_end_s == pytest.approx(t_s)


def test_land_flies_to_the_site_then_descends_below_ground(tmp_path):
    mission = _mission(
        tmp_path, TAKEOFF + '[[phase]]\ntype = "land"\nat = [30.0, 40.0]\nspeed_mps = 10.0\ndescent_mps = 0.5\n'
    )
    plan = mission.plan(HOME)
    land = plan.phases[1]
    assert land.t_start_s == 3.0
    assert _close(plan.reference(3.0 + 5.0).position_ned_m, (30.0, 40.0, -3.0))  # 50 m at 10 m/s
    assert land.t_end_s == pytest.approx(3.0 + 5.0 + 6.0)  # 3 m at 0.5 m/s
    assert land.length_m == pytest.approx(53.0)
    assert land.peak_speed_mps == pytest.approx(10.0)
    overshoot_s = LANDING_OVERSHOOT_M / 0.5
    assert _close(plan.reference(land.t_end_s + overshoot_s / 2).position_ned_m, (30.0, 40.0, LANDING_OVERSHOOT_M / 2))
    assert plan.landing_site_ned_m == (30.0, 40.0, 0.0)


FIGURE_CSV = "t_s,north_m,east_m,altitude_m\n0,0,0,0\n1,1,0,0\n2,1,1,0.5\n3,0,1,0\n"


@pytest.mark.parametrize("kind", ["paper", "smooth"])
def test_trajectory_passes_its_rows_at_their_times(tmp_path, kind):
    mission = _mission(
        tmp_path,
        f'[settings]\nreference = "{kind}"\n' + TAKEOFF + '[[phase]]\ntype = "trajectory"\nfile = "t.csv"\n' + LAND,
        FIGURE_CSV,
    )
    plan = mission.plan((2.0, 1.0, 0.0))  # relative: offsets from above the start
    t0 = plan.phases[1].t_start_s
    for t_s, north, east, up in [(0, 0, 0, 0), (1, 1, 0, 0), (2, 1, 1, 0.5), (3, 0, 1, 0)]:
        assert _close(plan.reference(t0 + t_s).position_ned_m, (2.0 + north, 1.0 + east, -3.0 - up))
    assert plan.phases[1].t_end_s == pytest.approx(t0 + 3.0)
    if kind == "paper":
        assert plan.phases[1].length_m == pytest.approx(1.0 + 2 * math.sqrt(1.25))
        assert plan.phases[1].peak_speed_mps == pytest.approx(math.sqrt(1.25))
    else:
        assert plan.reference(t0).velocity_ned_mps == (0.0, 0.0, 0.0)
        assert _close(plan.reference(t0 + 1.0).velocity_ned_mps, (0.5, 0.5, -0.25))  # Catmull-Rom tangent


def test_absolute_trajectory_is_pinned_to_the_real_start(tmp_path):
    csv = "0,0,0,3\n2,2,0,3\n"
    mission = _mission(
        tmp_path, TAKEOFF + '[[phase]]\ntype = "trajectory"\nfile = "t.csv"\nabsolute = true\n' + LAND, csv
    )
    plan = mission.plan((0.04, 0.03, 0.0))  # 5 cm off home: the first row moves there
    t0 = plan.phases[1].t_start_s
    assert _close(plan.reference(t0).position_ned_m, (0.04, 0.03, -3.0))
    assert _close(plan.reference(t0 + 2.0).position_ned_m, (2.0, 0.0, -3.0))


def test_events_resolve_from_phases_and_sort(tmp_path):
    mission = _mission(
        tmp_path,
        TAKEOFF
        + '[[phase]]\ntype = "hover"\nduration_s = 10.0\n'
        + LAND
        + '[[event]]\ntype = "motor_restore"\nmotor = 3\nphase = 2\nafter_s = 6.0\n'
        + '[[event]]\ntype = "motor_failure"\nmotor = 3\nphase = 2\nafter_s = 2.5\n'
        + '[[event]]\ntype = "motor_failure"\nmotor = 5\nat_s = 1.0\n',
    )
    plan = mission.plan(HOME)
    assert [(e.motor, e.restore, e.t_s) for e in plan.events] == [(5, False, 1.0), (3, False, 5.5), (3, True, 9.0)]
    hover_failure = load_mission(MISSIONS_DIR / "hover_failure.toml").plan(HOME)
    assert [(e.motor, e.t_s) for e in hover_failure.events] == [(1, pytest.approx(5.0 / 1.5 + 5.0))]
    assert hover_failure.phases[hover_failure.phase_at(8.4) - 1].type == "hover"


# -- properties over random waypoint missions -----------------------------------------------------

_coordinate = st.floats(-40.0, 40.0, allow_nan=False)
_waypoint = st.tuples(_coordinate, _coordinate, st.floats(1.0, 15.0))


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(["paper", "smooth"]),
    points=st.lists(_waypoint, min_size=1, max_size=4),
    speed=st.floats(0.2, 1.5),
    start=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-0.5, 0.2)),
)
def test_random_waypoint_missions_plan_continuously_through_their_points(tmp_path_factory, kind, points, speed, start):
    # Speeds up to 1.5 m/s are within every limit (descent included), so every mission is valid.
    listed = ", ".join(f"[{n!r}, {e!r}, {a!r}]" for n, e, a in points)
    folder = tmp_path_factory.mktemp("random")
    mission = _mission(
        folder,
        f'[settings]\nreference = "{kind}"\n'
        + TAKEOFF
        + f'[[phase]]\ntype = "waypoints"\npoints = [{listed}]\nspeed_mps = {speed!r}\n'
        + LAND,
    )
    plan = mission.plan(start)  # from anywhere near home: never raises
    waypoints = plan.phases[1]
    # Paper: constant speed along the legs, so the phase lasts length / speed; smooth: slower.
    assert waypoints.peak_speed_mps <= speed * (1 + 1e-9)
    if kind == "paper":
        assert waypoints.duration_s == pytest.approx(waypoints.length_m / speed)
    else:
        assert waypoints.duration_s >= waypoints.length_m / speed * (1 - 1e-9)
    north, east, altitude = points[-1]
    assert _close(plan.reference(waypoints.t_end_s).position_ned_m, (north, east, -altitude), 1e-6)
    dt_s = (plan.duration_s + 1.0) / 3000
    peak_mps = max(phase.peak_speed_mps for phase in plan.phases)
    references = [plan.reference(k * dt_s) for k in range(3001)]
    assert (
        max(math.dist(a.position_ned_m, b.position_ned_m) for a, b in pairwise(references))
        <= peak_mps * dt_s * (1 + 1e-6) + 1e-12
    )
    assert plan.reference(plan.duration_s).position_ned_m[2] == pytest.approx(0.0, abs=1e-9)
