"""The three position controllers behind one interface: ANN-PD, PID_pos and FCU (PID_FCU).

Each is PX4 ``PositionControl`` style: pure, deterministic, no I/O; ``reset()`` then one
``update(t_s, reference, estimate) -> Setpoint`` per state sample, with t_s the vehicle's clock.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol

from annpd_cli.control.ann import SlidingModeANN
from annpd_cli.control.attitude import AccelerationToAttitude, euler_to_quaternion
from annpd_cli.control.gains import (
    GRAVITY_MPS2,
    AnnParams,
    AnnPdGains,
    AttitudeParams,
    AxisGains,
    FcuGains,
    PdAxisGains,
    PidPosGains,
)
from annpd_cli.control.hover_thrust import HoverThrustEstimator
from annpd_cli.control.pid import PidAxis
from annpd_cli.state import Estimate, Quaternion, Reference, Vector3

if TYPE_CHECKING:
    import numpy as np


@dataclass(frozen=True, slots=True)
class Setpoint:
    """One control step's output, local NED / body FRD.

    ``kind`` "attitude" (ANN-PD, PID_pos: send SET_ATTITUDE_TARGET with ``attitude_q_wxyz``,
    body FRD → NED as MAVLink's q, and ``thrust``, normalised collective 0..1) or "position"
    (FCU: send SET_POSITION_TARGET_LOCAL_NED with ``position_ned_m`` (m) and, when not None,
    ``velocity_ned_mps`` (m/s) as feed-forward). ``yaw_rad`` is the commanded yaw in both kinds.
    A "position" setpoint with ``position_ned_m`` None and zero velocity means "stop where you
    are" (a fault before any valid reference). ``u_pd``, ``u_ann``, ``alpha`` are per-axis
    (x, y, z NED) internals for the log: m/s², m/s², m/s³; None where the controller has none.
    ``fault`` is None normally; otherwise it names the bad input and the output is the last safe
    one (level at hover thrust, or stop, if there was none yet). ``hover_thrust`` and
    ``hover_thrust_var`` are the attitude controllers' hover-thrust estimate used this step
    (normalised; normalised²; ``hover_thrust.py``), None for FCU.
    """

    kind: str
    attitude_q_wxyz: Quaternion | None = None
    thrust: float | None = None
    position_ned_m: Vector3 | None = None
    velocity_ned_mps: Vector3 | None = None
    yaw_rad: float = 0.0
    u_pd: Vector3 | None = None
    u_ann: Vector3 | None = None
    alpha: Vector3 | None = None
    fault: str | None = None
    hover_thrust: float | None = None
    hover_thrust_var: float | None = None


class PositionController(Protocol):
    """What every controller is to the flight loop: ``reset()`` once before the mission starts,
    then ``update`` once per state sample, with the vehicle's time ``t_s`` (s), the reference and
    the estimate (local NED), returning the setpoint to send."""

    def reset(self) -> None: ...

    def update(self, t_s: float, reference: Reference, estimate: Estimate) -> Setpoint: ...


def _non_finite_input(t_s: float, reference: Reference, estimate: Estimate | None) -> str | None:
    """Name of the first non-finite input field, or None. ``estimate`` None = not used."""
    if not math.isfinite(t_s):
        return "t_s"
    isf = math.isfinite
    r = reference
    for name, vec in (
        ("reference.position_ned_m", r.position_ned_m),
        ("reference.velocity_ned_mps", r.velocity_ned_mps),
        ("reference.acceleration_ned_mps2", r.acceleration_ned_mps2),
    ):
        if not (isf(vec[0]) and isf(vec[1]) and isf(vec[2])):
            return name
    if not isf(r.yaw_rad):
        return "reference.yaw_rad"
    if estimate is not None:
        for name, vec in (
            ("estimate.position_ned_m", estimate.position_ned_m),
            ("estimate.velocity_ned_mps", estimate.velocity_ned_mps),
        ):
            if not (isf(vec[0]) and isf(vec[1]) and isf(vec[2])):
                return name
    return None


class _AccelerationController(ABC):
    """Shared loop of the attitude-setpoint controllers: per-axis u (m/s²) → attitude + thrust.

    Per axis (x, y, z NED): e = p_ref − p̂, ė = v_ref − v̂ (derivative on the estimator's
    velocity; with the paper's v_ref = 0 it is −v̂, as the authors flew), u from the subclass,
    then a_d = a_ref + u (the reference's acceleration feed-forward, zero for the paper's
    references) → ``AccelerationToAttitude``. Yaw is passed through from the reference, as the
    authors' ``safeY6`` does (the autopilot's attitude loop tracks it). The mapping's hover thrust
    is learnt in flight (``HoverThrustEstimator``, after PX4's): it starts at the vehicle's
    advertised MPC_THR_HOVER and is updated every step, before the mapping runs, from the vertical
    acceleration since the last step against the thrust commanded then (not when that thrust was
    at a limit).

    At the thrust limit (docs/controller.md, "At the thrust limit"): with a vertical error governor
    (``z_governor``) the vertical error the subclass acts on is bounded so that its proportional
    demand fits the thrust margin, and while the reference descends so that the descent it asks
    stays within ``DESCENT_TOLERANCE_MPS`` of the reference's; that bound, the mapping's cuts and a
    thrust within ``NEAR_MAXIMUM_THRUST`` of the maximum are the limits (``_limits``) against which
    the subclass's learning or integrator takes no step further (``gains.AT_LIMIT_MODES``).

    dt_s is the vehicle-clock time since the last valid step (0 on the first step after
    ``reset``, so nothing is integrated or learnt from it). Faults return the last safe setpoint
    with ``fault`` set: a non-finite input, or a non-finite result from absurd finite inputs,
    leaves dt's origin where it was (the next good sample integrates over the gap); time going
    backwards (a vehicle clock reset) holds one sample and restarts dt from the new time, so the
    controller does not stay stuck on the old clock.
    """

    __slots__ = (
        "_governor_side",
        "_hover",
        "_hover_thrust",
        "_last_setpoint",
        "_last_t_s",
        "_mapper",
        "_near_maximum",
        "_z_governor",
    )

    def __init__(self, hover_thrust: float, attitude: AttitudeParams, z_governor: PdAxisGains | None) -> None:
        """``hover_thrust``: the vehicle's MPC_THR_HOVER; ``attitude``: the mapping's limits and mode;
        ``z_governor``: the vertical gains (kp, kd) whose demand the error governor bounds
        (``_governed_vertical_error_m``; None: no governor, the paper's error)."""
        self._hover_thrust = hover_thrust
        self._mapper = AccelerationToAttitude(hover_thrust, attitude)
        self._hover = HoverThrustEstimator(hover_thrust)
        self._last_t_s: float | None = None
        self._last_setpoint: Setpoint | None = None
        self._z_governor = z_governor
        self._governor_side = 0
        self._near_maximum = False

    def reset(self) -> None:
        """Forget time, integrals and learning (the hover thrust too): the next update starts from scratch."""
        self._last_t_s = None
        self._last_setpoint = None
        self._governor_side = 0
        self._near_maximum = False
        self._hover.reset()
        self._mapper.set_hover_thrust(self._hover_thrust)

    def update(self, t_s: float, reference: Reference, estimate: Estimate) -> Setpoint:
        """One control step at vehicle time ``t_s`` (s); see the class docstring."""
        setpoint = self._step(t_s, reference, estimate)
        # A thrust at a limit says little about the hover thrust: the autopilot's allocator then
        # often gives less (PX4's own estimator takes the allocated thrust, which we cannot see).
        thrust = setpoint.thrust
        mapper = self._mapper
        at_limit = thrust is None or not mapper.thrust_min < thrust < mapper.thrust_max
        self._hover.set_commanded_thrust(None if at_limit else thrust, estimate.attitude_q_wxyz)
        self._near_maximum = thrust is not None and thrust >= mapper.thrust_max - NEAR_MAXIMUM_THRUST
        return setpoint

    def _step(self, t_s: float, reference: Reference, estimate: Estimate) -> Setpoint:
        bad = _non_finite_input(t_s, reference, estimate)
        if bad is not None:
            return self._hold(f"non-finite {bad}", reference.yaw_rad)
        dt_s = 0.0 if self._last_t_s is None else t_s - self._last_t_s
        if not (dt_s >= 0.0 and math.isfinite(dt_s)):
            self._last_t_s = t_s
            return self._hold("time went backwards", reference.yaw_rad)
        pr, vr, ar = (
            reference.position_ned_m,
            reference.velocity_ned_mps,
            reference.acceleration_ned_mps2,
        )
        p, v = estimate.position_ned_m, estimate.velocity_ned_mps
        hover = self._hover
        hover.update(estimate)
        mapper = self._mapper
        # The estimate stays within MPC_THR_HOVER ± HTE_THR_RANGE; the mapping needs it above its
        # minimum thrust too (a hover thrust that low would mean a thrust-to-weight ratio of 8).
        mapper.set_hover_thrust(min(max(hover.hover_thrust, 1.01 * mapper.thrust_min), mapper.thrust_max))
        ex, ey, ez = pr[0] - p[0], pr[1] - p[1], pr[2] - p[2]
        edx, edy, edz = vr[0] - v[0], vr[1] - v[1], vr[2] - v[2]
        if self._z_governor is not None:
            ez = self._governed_vertical_error_m(ez, vr[2], self._z_governor)
        result = self._axes(ex, ey, ez, edx, edy, edz, dt_s)
        if result is None:
            return self._hold("input out of range", reference.yaw_rad)
        ux, uy, uz, u_pd, u_ann, alpha = result
        yaw = reference.yaw_rad
        q, thrust = mapper.compute(ar[0] + ux, ar[1] + uy, ar[2] + uz, yaw)
        isf = math.isfinite
        if not (isf(thrust) and isf(q[0]) and isf(q[1]) and isf(q[2]) and isf(q[3])):
            return self._hold("non-finite attitude", yaw)
        sp = Setpoint(
            kind="attitude",
            attitude_q_wxyz=q,
            thrust=thrust,
            yaw_rad=yaw,
            u_pd=u_pd,
            u_ann=u_ann,
            alpha=alpha,
            hover_thrust=hover.hover_thrust,
            hover_thrust_var=hover.variance,
        )
        self._last_t_s = t_s
        self._last_setpoint = sp
        return sp

    def _governed_vertical_error_m(self, ez_m: float, v_ref_down_mps: float, gains: PdAxisGains) -> float:
        """The vertical error (m, NED: > 0 when the vehicle is above its reference) bounded both
        ways: upward by ``_vertical_error_bound_m``; downward by that too and, while the reference
        descends, by what keeps the descent the PD asks in steady flight, v_ref + (kp/kd)·e, within
        ``DESCENT_TOLERANCE_MPS`` of the reference's. Records the side bounded for ``_limits``.
        A gain of 0 leaves nothing to bound."""
        if not gains.kp_per_s2 > 0.0:
            self._governor_side = 0
            return ez_m
        up_m = _vertical_error_bound_m(self._mapper, gains.kp_per_s2)
        down_m = up_m
        if v_ref_down_mps > 0.0:
            down_m = min(down_m, DESCENT_TOLERANCE_MPS * gains.kd_per_s / gains.kp_per_s2)
        self._governor_side = 1 if ez_m > down_m else (-1 if ez_m < -up_m else 0)
        return min(max(ez_m, -up_m), down_m)

    def _limits(self) -> tuple[int, int, int]:
        """Per NED axis, the side on which the output is at a limit (as ``AccelerationToAttitude.cut_ned``):
        the mapping's cut of the previous sample (this one's is not known before the axes have run),
        on z an upward cut too when that sample's thrust was within ``NEAR_MAXIMUM_THRUST`` of the
        maximum; on z, this sample's vertical error bound first."""
        cx, cy, cz = self._mapper.cut_ned
        if cz == 0 and self._near_maximum:
            cz = -1
        return cx, cy, self._governor_side or cz

    @abstractmethod
    def _axes(
        self, ex: float, ey: float, ez: float, edx: float, edy: float, edz: float, dt_s: float
    ) -> tuple[float, float, float, Vector3, Vector3 | None, Vector3 | None] | None:
        """Per-axis control: (u_x, u_y, u_z, u_pd, u_ann, alpha), or None if a value is not
        finite (checked before any state changes)."""

    def _hold(self, reason: str, yaw_rad: float) -> Setpoint:
        """The last safe setpoint with ``fault`` set; level at hover thrust if there is none."""
        if self._last_setpoint is not None:
            return replace(self._last_setpoint, fault=reason)
        yaw = yaw_rad if math.isfinite(yaw_rad) else 0.0
        return Setpoint(
            kind="attitude",
            attitude_q_wxyz=euler_to_quaternion(0.0, 0.0, yaw),
            thrust=self._hover_thrust,
            yaw_rad=yaw,
            fault=reason,
        )


NEAR_MAXIMUM_THRUST = 0.02
"""A thrust within this (normalised) of the maximum counts as an upward cut for the vertical
learning and integrator (``_limits``): the allocator of a crippled vehicle gives less than the
command there, and the mapping's own bounds (vertical_first's g/cos(tilt_max)) can hold the thrust
just below the maximum without the mapping cutting the vertical demand."""
DESCENT_TOLERANCE_MPS = 0.25
"""While the reference descends (the land phase), the vertical error governor keeps the descent
the PD asks within this of the reference's (``_governed_vertical_error_m``): a vehicle above its
descending reference catches up no faster than v_ref + 0.25 m/s, which a crippled vehicle with
little upward margin can still brake before touchdown (docs/controller.md, "At the thrust limit")."""
GOVERNOR_MARGIN_FRACTION = 0.8
"""The share of the thrust margin the vertical proportional demand may take (``_vertical_error_bound_m``);
the rest is left to the derivative term and the learnt or integrated part."""
GOVERNOR_MIN_ERROR_M = 0.2
"""The vertical error governor never bounds the error below this (m): a vehicle whose hover-thrust
estimate leaves no margin still gets position feedback."""


def _vertical_error_bound_m(mapper: AccelerationToAttitude, kp_per_s2: float) -> float:
    """The largest vertical position error (m) the controller acts on, either way: kp·e asks for at
    most ``GOVERNOR_MARGIN_FRACTION`` of the upward margin the mapping's hover thrust leaves,
    g·(thrust_max/hover − 1) in m/s², so that a vehicle far below (or above) its reference moves
    back at a speed its thrust can hold and brake (kp·bound/kd in steady flight) instead of asking
    for full thrust and overshooting. With the authors' kp = 8 s⁻²: the nominal Y6 (hover 0.25)
    gets 2.9 m, a crippled vehicle at hover 0.7 gets 0.42 m."""
    margin_mps2 = GRAVITY_MPS2 * (mapper.thrust_max / mapper.hover_thrust - 1.0)
    return max(GOVERNOR_MARGIN_FRACTION * margin_mps2 / kp_per_s2, GOVERNOR_MIN_ERROR_M)


def _pd_part(gains: AxisGains) -> PdAxisGains:
    """The proportional and derivative gains of a PID axis (what the vertical governor bounds)."""
    return PdAxisGains(gains.kp_per_s2, gains.kd_per_s)


def _all_finite(*values: float) -> bool:
    """True if every value is finite."""
    isf = math.isfinite
    return all(isf(x) for x in values)


class AnnPdController(_AccelerationController):
    """ANN-PD (the paper's controller): per axis u = u_PD − u_ANN (eq 18), u_PD = kp·e + kd·ė
    (eq 19), u_ANN from a ``SlidingModeANN`` trained online from scratch (eq 25, Algorithm 1).

    Three independent networks (x, y, z NED), as the authors' code (their yaw network is
    commented out). ``seed`` fixes the networks' initial weights (one child stream per axis).
    What a network does while the attitude mapping cuts its axis' output is ``AnnParams.at_limit``
    (``gains.AT_LIMIT_MODES``): the horizontal networks go on learning at the tilt limit, as the
    authors' code does (the weight bound caps that windup); the vertical one takes no step further
    into the thrust limit.
    """

    __slots__ = ("_ann", "_at_limit", "_pd")

    def __init__(self, hover_thrust: float, gains: AnnPdGains | None = None, seed: int | None = None) -> None:
        gains = gains or AnnPdGains()
        super().__init__(hover_thrust, gains.attitude, gains.z if gains.z_error_governor else None)
        pd_xy = AxisGains(gains.xy.kp_per_s2, gains.xy.kd_per_s, 0.0)
        pd_z = AxisGains(gains.z.kp_per_s2, gains.z.kd_per_s, 0.0)
        self._pd = (PidAxis(pd_xy), PidAxis(pd_xy), PidAxis(pd_z))
        import numpy as np  # here, not at the top: see ann.py

        seed_x, seed_y, seed_z = np.random.SeedSequence(seed).spawn(3)
        self._ann = (_make_ann(gains.ann_xy, seed_x), _make_ann(gains.ann_xy, seed_y), _make_ann(gains.ann_z, seed_z))
        self._at_limit = (gains.ann_xy.at_limit, gains.ann_xy.at_limit, gains.ann_z.at_limit)

    def reset(self) -> None:
        """Learn from scratch: α = α0 and the seeded initial weights on every axis."""
        super().reset()
        for ann in self._ann:
            ann.reset()

    def _axes(
        self, ex: float, ey: float, ez: float, edx: float, edy: float, edz: float, dt_s: float
    ) -> tuple[float, float, float, Vector3, Vector3 | None, Vector3 | None] | None:
        pdx, pdy, pdz = self._pd
        upx, upy, upz = pdx.pd(ex, edx), pdy.pd(ey, edy), pdz.pd(ez, edz)
        if not _all_finite(ex, ey, ez, edx, edy, edz, upx, upy, upz):
            return None
        nx, ny, nz = self._ann
        # A step of eq 25 moves u = u_PD − u_ANN by α·sign(u_PD)·dt; dt = 0 evaluates a network
        # without a learning step.
        cx, cy, cz = self._limits()
        mx, my, mz = self._at_limit
        uax = nx.update(ex, edx, upx, _step_dt(mx, cx, upx, dt_s))
        uay = ny.update(ey, edy, upy, _step_dt(my, cy, upy, dt_s))
        uaz = nz.update(ez, edz, upz, _step_dt(mz, cz, upz, dt_s))
        return (
            upx - uax,
            upy - uay,
            upz - uaz,
            (upx, upy, upz),
            (uax, uay, uaz),
            (nx.alpha, ny.alpha, nz.alpha),
        )


def _step_dt(at_limit: str, cut: int, push: float, dt_s: float) -> float:
    """The time step an axis' learning or integrator takes (0: none), given ``at_limit``
    (``gains.AT_LIMIT_MODES``), the side its output was cut on (``AccelerationToAttitude.cut_ned``)
    and ``push``, whose sign is the way the step would move the output."""
    if cut == 0 or at_limit == "continue":
        return dt_s
    if at_limit == "pause" or (push > 0.0 if cut > 0 else push < 0.0):
        return 0.0
    return dt_s


def _make_ann(params: AnnParams, seed: np.random.SeedSequence) -> SlidingModeANN:
    """A network with the given parameters."""
    return SlidingModeANN(
        params.n_hidden,
        params.alpha0_mps3,
        params.gamma_per_s2,
        seed,
        alpha_max=params.alpha_max_mps3,
        weight_max=params.weight_max_mps2,
        boundary_layer=params.boundary_layer_mps2,
        alpha_leak=params.alpha_leak_per_s,
        hidden=params.hidden,
    )


class PidPosController(_AccelerationController):
    """PID_pos (the paper's first baseline): per axis u = kp·e + ki·∫e dt + kd·ė with its own
    gains (by default the same kp, kd as ANN-PD's PD part, as in the paper), the same attitude
    mapping, and ``gains.integrator`` ("unclamped", the faithful default, "clamped" or "none").
    At the mapping's limits the integrators do what ``gains.xy_at_limit`` and ``gains.z_at_limit``
    say: the horizontal ones go on, as the authors'; the vertical one does not integrate further
    into the thrust limit. ``u_pd`` in the setpoint is the whole PID output."""

    __slots__ = ("_at_limit", "_pid")

    def __init__(self, hover_thrust: float, gains: PidPosGains | None = None) -> None:
        gains = gains or PidPosGains()
        super().__init__(hover_thrust, gains.attitude, _pd_part(gains.z) if gains.z_error_governor else None)
        limit = gains.integral_limit_mps2 if gains.integrator == "clamped" else math.inf
        self._pid = (
            PidAxis(gains.xy, gains.integrator, limit),
            PidAxis(gains.xy, gains.integrator, limit),
            PidAxis(gains.z, gains.integrator, limit),
        )
        self._at_limit = (gains.xy_at_limit, gains.xy_at_limit, gains.z_at_limit)

    def reset(self) -> None:
        """Forget time and the integrals."""
        super().reset()
        for pid in self._pid:
            pid.reset()

    def _axes(
        self, ex: float, ey: float, ez: float, edx: float, edy: float, edz: float, dt_s: float
    ) -> tuple[float, float, float, Vector3, Vector3 | None, Vector3 | None] | None:
        if not _all_finite(ex, ey, ez, edx, edy, edz):
            return None
        px, py, pz = self._pid
        # The integral's step ki·e·dt moves the output the way of e.
        cx, cy, cz = self._limits()
        mx, my, mz = self._at_limit
        ux = px.update(ex, edx, _step_dt(mx, cx, ex, dt_s))
        uy = py.update(ey, edy, _step_dt(my, cy, ey, dt_s))
        uz = pz.update(ez, edz, _step_dt(mz, cz, ez, dt_s))
        if not _all_finite(ux, uy, uz):
            return None
        return ux, uy, uz, (ux, uy, uz), None, None


class FcuController:
    """PID_FCU (the paper's second baseline): forwards the reference to the autopilot's own
    position controller, which closes the loop.

    The setpoint is the reference position and, when the reference carries a non-zero velocity
    feed-forward, that velocity; the paper's references have none, as the authors' safeY6 mode 0
    sent position only. The estimate is not used. A non-finite reference or time holds the last
    setpoint (or, before any, "stop": zero velocity, no position) with ``fault`` set.
    """

    __slots__ = ("_last_setpoint",)

    def __init__(self) -> None:
        self._last_setpoint: Setpoint | None = None

    def reset(self) -> None:
        """Forget the last setpoint."""
        self._last_setpoint = None

    def update(self, t_s: float, reference: Reference, estimate: Estimate) -> Setpoint:
        """One step: the position (+ velocity) setpoint for ``reference``."""
        bad = _non_finite_input(t_s, reference, None)
        if bad is not None:
            if self._last_setpoint is not None:
                return replace(self._last_setpoint, fault=f"non-finite {bad}")
            yaw = reference.yaw_rad if math.isfinite(reference.yaw_rad) else 0.0
            return Setpoint(
                kind="position",
                velocity_ned_mps=(0.0, 0.0, 0.0),
                yaw_rad=yaw,
                fault=f"non-finite {bad}",
            )
        v = reference.velocity_ned_mps
        sp = Setpoint(
            kind="position",
            position_ned_m=reference.position_ned_m,
            velocity_ned_mps=v if (v[0] or v[1] or v[2]) else None,
            yaw_rad=reference.yaw_rad,
        )
        self._last_setpoint = sp
        return sp


ControllerGains = AnnPdGains | PidPosGains | FcuGains
"""The gains of one built-in controller, whichever it is."""

_GAINS_OF: dict[str, type[AnnPdGains] | type[PidPosGains] | type[FcuGains]] = {
    "annpd": AnnPdGains,
    "pid": PidPosGains,
    "fcu": FcuGains,
}


def make_controller(
    name: str, hover_thrust: float, gains: ControllerGains | None = None, seed: int | None = None
) -> PositionController:
    """Build a controller by name: "annpd", "pid" (PID_pos) or "fcu" (PID_FCU).

    ``hover_thrust`` is the vehicle's MPC_THR_HOVER (0..1); ``gains`` are that controller's
    (``AnnPdGains``, ``PidPosGains`` or ``FcuGains``; None: its documented defaults, ``gains.py``).
    PID_FCU's gains are parameters of the autopilot, set on the vehicle before the flight, so
    nothing of them reaches the ``FcuController``. ``seed`` fixes ANN-PD's initial weights; "pid"
    and "fcu" have no random state, so for them the seed has no effect (accepted so that a flight
    loop can pass its seed whatever the controller).

    Raises:
        ValueError: an unknown name, gains of another controller, or a hover thrust outside (0, 1)
            for "fcu".
    """
    if name not in _GAINS_OF:
        raise ValueError(f"unknown controller {name!r}; expected one of {tuple(_GAINS_OF)}")
    if gains is not None and not isinstance(gains, _GAINS_OF[name]):
        raise ValueError(f"{type(gains).__name__} are not gains of {name!r}")
    if name == "annpd":
        return AnnPdController(hover_thrust, gains if isinstance(gains, AnnPdGains) else None, seed)
    if name == "pid":
        return PidPosController(hover_thrust, gains if isinstance(gains, PidPosGains) else None)
    if not 0.0 < hover_thrust < 1.0:  # "fcu"
        raise ValueError(f"hover_thrust must be in (0, 1), got {hover_thrust}")
    return FcuController()
