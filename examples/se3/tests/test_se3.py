"""The SE(3) position loop on its own: the paper's equations at the points where they are easy to
check by hand, the vehicle's limits, and that annpd accepts its declaration and gains.

Runs installed (``pip install -e examples/se3``) or from a checkout of annpd (annpd's own test
suite collects it from its path).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import pytest

try:
    import annpd_se3
except ImportError:  # from a checkout, not installed
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import annpd_se3

from annpd_cli.control import GainsError, dump_gains, load_gains
from annpd_cli.control.attitude import attitude_to_acceleration, euler_to_quaternion
from annpd_cli.flight.limits import VehicleLimits
from annpd_cli.plugin import Context, Estimate, HoverThrust, Reference
from annpd_cli.plugin.declaration import declare

G = 9.80665
HOVER = 0.4
TILT_MAX_RAD = math.radians(45.0)


def _controller(gains: annpd_se3.Se3Gains | None = None) -> annpd_se3.Se3Controller:
    context = Context(
        vehicle=VehicleLimits.from_params({}),
        rate_hz=50.0,
        seed=1,
        hover_thrust=HoverThrust(HOVER),
        tilt_max_rad=TILT_MAX_RAD,
        thrust_min=0.12,
        thrust_max=1.0,
    )
    controller = annpd_se3.Se3Controller(context, gains or annpd_se3.Se3Gains())
    controller.reset()
    return controller


def _tilt_rad(q: tuple[float, float, float, float]) -> float:
    _, x, y, _ = q
    return math.acos(1.0 - 2.0 * (x * x + y * y))


def test_on_the_reference_at_rest_it_hovers_level_at_the_hover_thrust_with_the_reference_yaw():
    setpoint = _controller().update(
        0.0, Reference((1.0, 2.0, -3.0), yaw_rad=0.5), Estimate(0.0, (1.0, 2.0, -3.0), (0, 0, 0))
    )
    assert setpoint.kind == "attitude" and setpoint.thrust == pytest.approx(HOVER)
    assert setpoint.attitude_q_wxyz == pytest.approx(euler_to_quaternion(0.0, 0.0, 0.5))


def test_the_acceleration_it_asks_for_is_the_papers_when_within_the_limits():
    """A = −k_x·e_x − k_v·e_v − g·e3 + ẍ_d: at the attitude it commands, its thrust gives A."""
    controller = _controller()
    reference = Reference((0.5, 0.0, -3.0), (0.2, 0.0, 0.0), (0.3, 0.0, 0.1))
    estimate = Estimate(0.0, (0.0, 0.0, -3.0), (0.0, 0.1, 0.0))
    g = annpd_se3.Se3Gains()
    expected = (g.kx_xy_per_s2 * 0.5 + g.kv_xy_per_s * 0.2 + 0.3, -g.kv_xy_per_s * 0.1, 0.1)
    first = controller.update(0.0, reference, estimate)
    # The thrust is projected on the body z axis the vehicle has: level, less than |A|. Flown at
    # the attitude it asked for, the same A takes the whole of it.
    tilted = dataclasses.replace(estimate, attitude_q_wxyz=first.attitude_q_wxyz)
    second = controller.update(0.02, reference, tilted)
    assert second.thrust > first.thrust
    assert attitude_to_acceleration(second.attitude_q_wxyz, second.thrust, HOVER) == pytest.approx(expected, abs=1e-9)
    assert controller.log_values()[:3] == pytest.approx(expected)


def test_the_thrust_is_the_demand_on_the_body_axis_the_vehicle_has():
    """Level demand, vehicle rolled 30°: f/m = g·cos 30°, and the angle between b3_d and b3 logged."""
    controller = _controller()
    rolled = Estimate(0.0, (0.0, 0.0, -3.0), (0.0, 0.0, 0.0), euler_to_quaternion(math.radians(30.0), 0.0, 0.0))
    setpoint = controller.update(0.0, Reference((0.0, 0.0, -3.0)), rolled)
    assert setpoint.thrust == pytest.approx(HOVER * math.cos(math.radians(30.0)))
    assert _tilt_rad(setpoint.attitude_q_wxyz) == pytest.approx(0.0, abs=1e-12)
    assert controller.log_values()[3] == pytest.approx(math.radians(30.0))


def test_the_tilt_stays_within_the_vehicles_limit_and_it_never_pushes_down():
    controller = _controller()
    far = controller.update(0.0, Reference((100.0, 0.0, -3.0)), Estimate(0.0, (0.0, 0.0, -3.0), (0, 0, 0)))
    assert _tilt_rad(far.attitude_q_wxyz) == pytest.approx(TILT_MAX_RAD)
    below = controller.update(0.0, Reference((0.0, 0.0, 50.0)), Estimate(0.0, (0.0, 0.0, -3.0), (0, 0, 0)))
    assert below.thrust == pytest.approx(0.12) and _tilt_rad(below.attitude_q_wxyz) == pytest.approx(0.0, abs=1e-9)


def test_without_feed_forward_the_references_velocity_and_acceleration_are_ignored():
    moving = Reference((0.0, 0.0, -3.0), (2.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    at_rest = Estimate(0.0, (0.0, 0.0, -3.0), (0.0, 0.0, 0.0))
    with_ff = _controller().update(0.0, moving, at_rest)
    without = _controller(annpd_se3.Se3Gains(feed_forward=False)).update(0.0, moving, at_rest)
    assert _tilt_rad(with_ff.attitude_q_wxyz) > 0.1 and without.thrust == pytest.approx(HOVER)


def test_annpd_accepts_the_declaration_and_reads_and_writes_its_gains(tmp_path):
    info = declare(annpd_se3.Se3Controller, "test", "se3")
    assert (info.name, info.output, info.gains, info.log_columns[0]) == (
        "se3",
        "attitude",
        annpd_se3.Se3Gains,
        "se3_fx_mps2",
    )
    assert set(info.search_space) == {"kx_xy_per_s2", "kv_xy_per_s", "kx_z_per_s2", "kv_z_per_s"}
    gains = annpd_se3.Se3Gains(kx_xy_per_s2=3.0, feed_forward=False)
    path = tmp_path / "se3.toml"
    path.write_text(dump_gains(gains, "se3"))
    assert load_gains(path, info) == gains
    path.write_text('controller = "se3"\nkx_z_per_s2 = 0\n')
    with pytest.raises(GainsError) as caught:
        load_gains(path, info)
    assert str(caught.value) == f"{path}: gains: the position gains kx_xy_per_s2 and kx_z_per_s2 must be > 0"
