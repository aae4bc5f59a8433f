"""The three controllers behind one interface: wiring, closed loop, faults, determinism."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from annpd_cli.control import (
    AnnPdController,
    AnnPdGains,
    FcuController,
    PidPosController,
    PidPosGains,
    Setpoint,
    attitude_to_acceleration,
    make_controller,
)
from annpd_cli.control.controllers import DESCENT_TOLERANCE_MPS, NEAR_MAXIMUM_THRUST
from annpd_cli.state import Estimate, Reference

HOVER = 0.4
PD_ONLY = PidPosGains(integrator="none")


def test_make_controller_builds_each_kind():
    assert isinstance(make_controller("annpd", HOVER, seed=3), AnnPdController)
    assert isinstance(make_controller("pid", HOVER), PidPosController)
    assert isinstance(make_controller("fcu", HOVER), FcuController)
    with pytest.raises(ValueError):
        make_controller("lqr", HOVER)
    for name in ("annpd", "pid", "fcu"):
        with pytest.raises(ValueError):
            make_controller(name, 1.5)


def test_default_pd_parts_agree_and_signs_are_ned():
    """By default ANN-PD's PD part and PID_pos's kp, kd are the same numbers (the authors'); 1 m
    north of and 0.25 m below the reference, at rest, the controllers ask for south and up
    acceleration (a small height error: a larger one levels the vehicle first, AttitudeParams.vertical_first)."""
    ref = Reference((0.0, 0.0, -3.0))
    est = Estimate(0.0, (1.0, 0.0, -2.75), (0.0, 0.0, 0.0))
    g = AnnPdGains()
    a = make_controller("annpd", HOVER, seed=0).update(0.0, ref, est)
    p = make_controller("pid", HOVER).update(0.0, ref, est)
    assert a.u_pd == p.u_pd == pytest.approx((-6.2431, 0.0, -8.0054 / 4), abs=1e-4)  # docs/gains.md's kp
    assert a.kind == p.kind == "attitude" and a.fault is None
    assert p.u_ann is None and p.alpha is None
    assert a.alpha == (g.ann_xy.alpha0_mps3, g.ann_xy.alpha0_mps3, g.ann_z.alpha0_mps3)
    assert a.thrust > HOVER and a.attitude_q_wxyz[2] > 0  # more thrust, nose up (to go south)


def test_velocity_error_uses_reference_velocity_and_acceleration_feed_forward():
    ctrl = make_controller("pid", HOVER, PD_ONLY)
    sp = ctrl.update(0.0, Reference((0, 0, -3), (2.0, 0, 0), (1.0, 0, 0)), Estimate(0.0, (0, 0, -3), (1.5, 0, 0)))
    assert sp.u_pd[0] == pytest.approx(PidPosGains().xy.kd_per_s * 0.5)
    ax, _, _ = attitude_to_acceleration(sp.attitude_q_wxyz, sp.thrust, HOVER)
    assert ax == pytest.approx(1.0 + sp.u_pd[0])


def fly_hover(ctrl, rate_hz=50.0, duration_s=40.0):
    """Point mass under ideal attitude tracking: 30 % heavier than the controller believes
    (true hover thrust 1.3 × 0.4) plus a steady wind acceleration; returns the final error (m)."""
    true_hover = 1.3 * HOVER
    wind = (0.8, -0.5, 0.0)
    ref = Reference((0.0, 0.0, -3.0))
    p, v = [0.0, 0.0, -3.0], [0.0, 0.0, 0.0]
    dt = 1.0 / rate_hz
    ctrl.reset()
    for k in range(int(duration_s * rate_hz)):
        sp = ctrl.update(k * dt, ref, Estimate(k * dt, tuple(p), tuple(v)))
        a = attitude_to_acceleration(sp.attitude_q_wxyz, sp.thrust, true_hover)
        for i in range(3):
            acc = a[i] + wind[i]
            p[i] += v[i] * dt + 0.5 * acc * dt * dt
            v[i] += acc * dt
    return math.dist(p, ref.position_ned_m)


def test_closed_loop_ann_pd_learns_the_mass_error_and_wind():
    """Measured after 40 s at 50 Hz: PD alone 0.42 m off, ANN-PD 1e-5 m (PID_pos: 0.056 m)."""
    pd_error = fly_hover(make_controller("pid", HOVER, PD_ONLY))
    ann_error = fly_hover(make_controller("annpd", HOVER, seed=1))
    assert pd_error > 0.3
    assert ann_error < 0.01


def test_clamped_integrator_limits_the_integral_term():
    gains = PidPosGains(integrator="clamped", integral_limit_mps2=0.5)
    ctrl = make_controller("pid", HOVER, gains)
    ref, est = Reference((10.0, 0.0, -3.0)), Estimate(0.0, (0.0, 0.0, -3.0), (0.0, 0.0, 0.0))
    for k in range(200):
        sp = ctrl.update(0.1 * k, ref, replace(est, t_s=0.1 * k))
    assert sp.u_pd[0] == pytest.approx(PidPosGains().xy.kp_per_s2 * 10.0 + 0.5)
    faithful = make_controller("pid", HOVER)
    for k in range(200):
        sp = faithful.update(0.1 * k, ref, replace(est, t_s=0.1 * k))
    assert sp.u_pd[0] == pytest.approx(PidPosGains().xy.kp_per_s2 * 10.0 + PidPosGains().xy.ki_per_s3 * 10.0 * 19.9)


def test_fcu_forwards_position_and_nonzero_velocity():
    ctrl = make_controller("fcu", HOVER)
    est = Estimate(0.0, (5.0, 5.0, 5.0), (1.0, 1.0, 1.0))
    sp = ctrl.update(0.0, Reference((1.0, 2.0, -3.0), yaw_rad=0.5), est)
    assert sp == Setpoint(kind="position", position_ned_m=(1.0, 2.0, -3.0), yaw_rad=0.5)
    sp = ctrl.update(0.1, Reference((1.0, 2.0, -3.0), (0.0, 4.0, 0.0)), est)
    assert sp.velocity_ned_mps == (0.0, 4.0, 0.0) and sp.attitude_q_wxyz is None


def test_same_seed_same_flight_and_reset_replays():
    def run(ctrl):
        ref = Reference((1.0, -2.0, -3.0))
        return [
            ctrl.update(0.02 * k, ref, Estimate(0.02 * k, (0.1 * k, 0.0, -2.0), (0.3, -0.1, 0.0))) for k in range(100)
        ]

    a, b = make_controller("annpd", HOVER, seed=5), make_controller("annpd", HOVER, seed=5)
    first = run(a)
    assert first == run(b)
    a.reset()
    assert run(a) == first
    assert run(make_controller("annpd", HOVER, seed=6)) != first


def test_fault_holds_the_last_safe_output_then_recovers():
    nan = float("nan")
    for name in ("annpd", "pid", "fcu"):
        ctrl = make_controller(name, HOVER)
        ref, est = Reference((0.0, 0.0, -3.0)), Estimate(0.0, (0.5, 0.0, -2.5), (0.0, 0.0, 0.0))
        # Before any valid step: level at hover thrust, or "stop" for the FCU.
        first = ctrl.update(0.0, Reference((nan, 0.0, -3.0)), est)
        assert first.fault == "non-finite reference.position_ned_m"
        if name == "fcu":
            assert first.position_ned_m is None and first.velocity_ned_mps == (0.0, 0.0, 0.0)
        else:
            assert first.attitude_q_wxyz == (1.0, 0.0, 0.0, 0.0) and first.thrust == HOVER
        good = ctrl.update(0.0, ref, est)
        assert good.fault is None
        if name != "fcu":
            held = ctrl.update(0.02, ref, replace(est, velocity_ned_mps=(0.0, math.inf, 0.0)))
            assert held == replace(good, fault="non-finite estimate.velocity_ned_mps")
            assert ctrl.update(-0.01, ref, est).fault == "time went backwards"
            good = ctrl.update(-0.01 + 0.02, ref, est)  # dt restarts from the new clock
            assert good.fault is None
        held = ctrl.update(nan, ref, est)
        assert held == replace(good, fault="non-finite t_s")
        assert ctrl.update(0.04, ref, est).fault is None


any_float = st.floats(allow_nan=True, allow_infinity=True)
vectors = st.tuples(any_float, any_float, any_float)
samples = st.tuples(
    any_float,  # t_s offset
    vectors,
    vectors,
    vectors,
    any_float,  # reference p, v, a, yaw
    vectors,
    vectors,  # estimate p, v
)


def setpoint_is_finite(sp: Setpoint) -> bool:
    values = [sp.yaw_rad]
    for field in (
        sp.attitude_q_wxyz,
        sp.position_ned_m,
        sp.velocity_ned_mps,
        sp.u_pd,
        sp.u_ann,
        sp.alpha,
    ):
        values.extend(field or ())
    if sp.thrust is not None:
        values.append(sp.thrust)
    return all(math.isfinite(x) for x in values)


@settings(max_examples=150, deadline=None)
@given(name=st.sampled_from(["annpd", "pid", "fcu"]), steps=st.lists(samples, min_size=1, max_size=12))
def test_no_input_ever_produces_a_non_finite_setpoint(name, steps):
    """Any mix of NaN, ±inf and huge finite values: every setpoint is finite, thrust within
    limits, the quaternion unit, and ``fault`` is set whenever an input used was not finite."""
    ctrl = make_controller(name, HOVER, seed=0)
    for k, (dt, p_ref, v_ref, a_ref, yaw, p_est, v_est) in enumerate(steps):
        t_s = k * 0.02 + (dt if math.isfinite(dt) else 0.0) * 1e-3 if k % 3 else dt
        sp = ctrl.update(t_s, Reference(p_ref, v_ref, a_ref, yaw), Estimate(t_s, p_est, v_est))
        assert setpoint_is_finite(sp)
        used = [t_s, *p_ref, *v_ref, *a_ref, yaw] + ([] if name == "fcu" else [*p_est, *v_est])
        if not all(math.isfinite(x) for x in used):
            assert sp.fault is not None
        if sp.kind == "attitude":
            assert 0.12 <= sp.thrust <= 1.0
            assert sum(c * c for c in sp.attitude_q_wxyz) == pytest.approx(1.0, abs=1e-9)


def test_conditional_learning_pauses_only_the_saturated_networks():
    """50 m south of the reference the tilt limit cuts the output: the faithful networks learn on
    every axis, paused ones (at_limit="pause") stop on x and y, while z, whose thrust is not
    clipped, learns as before."""
    default = AnnPdGains()
    conditional = replace(
        default,
        ann_xy=replace(default.ann_xy, at_limit="pause"),
        ann_z=replace(default.ann_z, at_limit="pause"),
    )
    ref = Reference((0.0, 0.0, -3.0))
    est = Estimate(0.0, (-50.0, 0.0, -2.9), (0.0, 0.0, 0.0))
    outputs = []
    for gains in (default, conditional):
        ctrl = make_controller("annpd", HOVER, gains, seed=2)
        first = ctrl.update(0.0, ref, est)
        for k in range(1, 51):
            last = ctrl.update(k * 0.02, ref, est)
        outputs.append((first, last))
    (first, faithful), (first_c, paused) = outputs
    assert first.u_ann == first_c.u_ann
    assert faithful.u_ann[0] < first.u_ann[0] - 0.02  # learnt: −∫α dt over 1 s
    assert paused.u_ann[:2] == first.u_ann[:2] and paused.alpha[:2] == first.alpha[:2]
    assert paused.u_ann[2] == faithful.u_ann[2] != first.u_ann[2]


@pytest.mark.parametrize("controller", ["annpd", "pid"])
def test_a_vehicle_above_its_descending_reference_is_asked_for_descent_mps_plus_the_tolerance(controller):
    """1 m above a reference descending at 0.7 m/s and not moving: the vertical error the PD acts
    on is bounded so that the descent it asks in steady flight, v_ref + (kp/kd)·e, is 0.7 m/s +
    DESCENT_TOLERANCE_MPS; in a hold (v_ref = 0) the same vehicle is asked for the whole kp·e."""
    z = (AnnPdGains() if controller == "annpd" else PidPosGains()).z
    kp, kd = z.kp_per_s2, z.kd_per_s
    descending = Reference((0.0, 0.0, -3.0), (0.0, 0.0, 0.7))
    holding = Reference((0.0, 0.0, -3.0))
    above = Estimate(0.0, (0.0, 0.0, -4.0), (0.0, 0.0, 0.0))
    land = make_controller(controller, HOVER).update(0.0, descending, above)
    hold = make_controller(controller, HOVER).update(0.0, holding, above)
    bound_m = DESCENT_TOLERANCE_MPS * kd / kp
    assert land.u_pd[2] == pytest.approx(kp * bound_m + kd * 0.7)
    assert hold.u_pd[2] == pytest.approx(kp * 1.0)


def test_the_vertical_network_takes_no_step_up_while_the_thrust_is_near_its_maximum():
    """A vehicle advertising hover thrust 0.85 held 1 m below its reference: the thrust sits within
    NEAR_MAXIMUM_THRUST of the maximum, so the vertical network (``at_limit = "conditional"``)
    learns nothing upward; with the authors' "continue" it winds up."""
    default = AnnPdGains()
    faithful = replace(default, z_error_governor=False, ann_z=replace(default.ann_z, at_limit="continue"))
    ref = Reference((0.0, 0.0, -4.0))
    est = Estimate(0.0, (0.0, 0.0, -3.0), (0.0, 0.0, 0.0))
    u_ann_z = []
    for gains in (default, faithful):
        ctrl = make_controller("annpd", 0.85, gains, seed=2)
        first = ctrl.update(0.0, ref, est)
        for k in range(1, 51):
            last = ctrl.update(k * 0.02, ref, Estimate(k * 0.02, est.position_ned_m, est.velocity_ned_mps))
        assert last.thrust >= 1.0 - NEAR_MAXIMUM_THRUST
        u_ann_z.append((first.u_ann[2], last.u_ann[2]))
    (conditional_first, conditional_last), (faithful_first, faithful_last) = u_ann_z
    assert conditional_last <= conditional_first
    assert faithful_last > faithful_first + 0.01
