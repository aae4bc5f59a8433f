"""The client's hover-thrust estimator (annpd_cli/control/hover_thrust.py) on a simulated vertical plant.

The plant is a vehicle in vertical flight: a_up = g·T·r22/T_true − g with a 50 ms first-order
motor lag and a small velocity noise on the 50 Hz samples (seeded), flown by a PD on the height
that maps its acceleration to thrust with the *estimated* hover thrust, as the attitude controllers
do. The advertised hover thrust is 30 % off; the estimate must find the true one. Optionally the
autopilot delivers only a fraction of the commanded thrust (an allocator that still counts a dead
rotor, desaturating). ~1 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from annpd_cli.control import AnnPdController, PidPosController
from annpd_cli.control.gains import GRAVITY_MPS2
from annpd_cli.control.hover_thrust import HoverThrustEstimator, HoverThrustParams
from annpd_cli.state import Estimate, Reference

TRUE_HOVER = 0.25
RATE_HZ = 50.0
LEVEL = (1.0, 0.0, 0.0, 0.0)


def tilted(angle_rad: float) -> tuple[float, float, float, float]:
    """A roll of ``angle_rad`` (the thrust's vertical part is cos(angle))."""
    return (math.cos(angle_rad / 2), math.sin(angle_rad / 2), 0.0, 0.0)


def fly(
    estimator: HoverThrustEstimator,
    seconds: float,
    target_height_m: float = 3.0,
    true_hover: float = TRUE_HOVER,
    seed: int = 1,
    roll_rad: float = 0.0,
    delivered_fraction: float = 1.0,
) -> list[tuple[float, float, float]]:
    """Fly the plant (module docstring); returns (t_s, height_m, estimate) per sample. The
    autopilot delivers ``delivered_fraction`` of the commanded thrust."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / RATE_HZ
    substeps = 10
    h = dt / substeps
    z = v = 0.0  # height and climb rate (up)
    thrust_actual = 0.0
    attitude = tilted(roll_rad)
    r22 = math.cos(roll_rad)
    out = []
    for k in range(round(seconds * RATE_HZ)):
        t_s = k * dt
        noisy_v = v + rng.normal(0.0, 0.02)
        estimate = Estimate(t_s, (0.0, 0.0, -z), (0.0, 0.0, -noisy_v), attitude)
        estimator.update(estimate)
        hover = estimator.hover_thrust
        a_wanted = 8.0 * (target_height_m - z) + 4.0 * (0.0 - noisy_v)
        thrust = min(max(hover * (1.0 + a_wanted / GRAVITY_MPS2) / r22, 0.0), 1.0)
        estimator.set_commanded_thrust(thrust, attitude)
        for _ in range(substeps):
            thrust_actual += (delivered_fraction * thrust - thrust_actual) * h / 0.05
            acc = GRAVITY_MPS2 * thrust_actual * r22 / true_hover - GRAVITY_MPS2
            if z <= 0.0 and acc < 0.0:
                acc, v = 0.0, 0.0  # on the ground
            z += v * h + 0.5 * acc * h * h
            v += acc * h
        out.append((t_s, z, estimator.hover_thrust))
    return out


@pytest.mark.parametrize("advertised", [0.7 * TRUE_HOVER, 1.3 * TRUE_HOVER, 0.4])
def test_the_estimate_finds_the_true_hover_thrust_from_a_wrong_advertised_one(advertised):
    estimator = HoverThrustEstimator(advertised)
    trace = fly(estimator, 15.0)
    assert estimator.hover_thrust == pytest.approx(TRUE_HOVER, abs=0.003)
    assert estimator.variance < 1e-4 < HoverThrustParams().initial_sd ** 2
    # Converged within a few seconds of being in air.
    airborne_s = next(t for t, z, _ in trace if z > HoverThrustParams().in_air_height_m)
    converged_s = next(t for t, _, est in trace if abs(est - TRUE_HOVER) < 0.01)
    assert converged_s - airborne_s < 3.0


def test_the_vertical_projection_uses_the_measured_attitude():
    estimator = HoverThrustEstimator(0.3)
    fly(estimator, 15.0, roll_rad=math.radians(30.0))
    assert estimator.hover_thrust == pytest.approx(TRUE_HOVER, abs=0.003)


def test_nothing_is_learnt_on_the_ground_or_below_the_in_air_height():
    assert HoverThrustParams().in_air_height_m == pytest.approx(0.3)
    estimator = HoverThrustEstimator(0.2)
    trace = fly(estimator, 5.0, target_height_m=0.5)  # settles 0.3 m low: 0.2·(1 + 8·0.3/g) ≈ 0.25
    assert 0.2 < max(z for _, z, _ in trace) < 0.3  # it flew, only not high enough
    assert estimator.hover_thrust == 0.2 and estimator.variance == pytest.approx(0.01)


def test_the_estimate_stays_within_the_range_around_the_advertised_value():
    estimator = HoverThrustEstimator(0.3)  # true 0.6: beyond 0.3 + HTE_THR_RANGE 0.2
    fly(estimator, 10.0, true_hover=0.6)
    assert estimator.hover_thrust == pytest.approx(0.5)


def test_reset_starts_afresh_and_the_same_inputs_give_the_same_estimate():
    first = HoverThrustEstimator(0.2)
    trace_a = fly(first, 8.0, seed=3)
    first.reset()
    assert first.hover_thrust == 0.2 and first.variance == pytest.approx(0.01)
    trace_b = fly(first, 8.0, seed=3)
    assert trace_a == trace_b


def test_a_fault_without_thrust_skips_the_next_measurement():
    estimator = HoverThrustEstimator(0.2)
    fly(estimator, 6.0)
    learnt = estimator.hover_thrust
    estimator.set_commanded_thrust(None, LEVEL)
    estimator.update(Estimate(6.0, (0.0, 0.0, -3.0), (0.0, 0.0, -50.0)))  # absurd, but no thrust known
    assert estimator.hover_thrust == learnt


def test_behind_a_lossy_allocator_the_estimate_learns_the_commanded_hover_thrust():
    """The autopilot delivers 60 % of what is commanded: the estimate is the commanded thrust that
    holds the vehicle (0.25/0.6 = 0.417), which is what the mapping needs, so a PD without an
    integral still holds the height. (The thrust delivered, what actuator outputs would show, has
    its hover value at 0.25 whatever the allocator does: docs/gains.md, "What else was tried".)"""
    estimator = HoverThrustEstimator(0.3)  # range 0.1..0.5: 0.417 is inside
    trace = fly(estimator, 20.0, delivered_fraction=0.6)
    assert estimator.hover_thrust == pytest.approx(TRUE_HOVER / 0.6, abs=0.005)
    assert trace[-1][1] == pytest.approx(3.0, abs=0.05)


@pytest.mark.parametrize("controller_class", [AnnPdController, PidPosController])
def test_the_attitude_controllers_feed_the_estimate_to_their_mapping(controller_class):
    """Hovering with an advertised 0.175 (true 0.25): once the estimate has learnt, the mapping
    gives the true hover thrust for a zero acceleration demand, so the controller's own correction
    (PID's integral, ANN-PD's u_PD − u_ANN) is near zero instead of g·(0.25/0.175 − 1) = 4.2 m/s²."""
    controller = controller_class(0.175)  # its own default gains
    controller.reset()
    dt = 1.0 / RATE_HZ
    z = v = 0.0
    setpoint = None
    for k in range(round(12.0 * RATE_HZ)):
        reference = Reference((0.0, 0.0, -3.0))
        setpoint = controller.update(k * dt, reference, Estimate(k * dt, (0.0, 0.0, -z), (0.0, 0.0, -v)))
        acc = GRAVITY_MPS2 * setpoint.thrust / TRUE_HOVER - GRAVITY_MPS2
        z, v = z + v * dt + 0.5 * acc * dt * dt, v + acc * dt
        if z < 0.0:
            z, v = 0.0, max(v, 0.0)
    assert setpoint is not None and setpoint.hover_thrust == pytest.approx(TRUE_HOVER, abs=0.005)
    assert setpoint.hover_thrust_var is not None and setpoint.hover_thrust_var < 1e-4
    assert abs(z - 3.0) < 0.1
    u_z = setpoint.u_pd[2] - (setpoint.u_ann[2] if setpoint.u_ann is not None else 0.0)
    assert abs(u_z) < 0.5
