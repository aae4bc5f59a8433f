"""Every default gain and limit of the position controllers: one set per controller.

Each controller has its own gains (docs/gains.md, "Units and names"), so that tuning one never
changes another's: ``AnnPdGains`` (ANN-PD: its PD part, its networks and its attitude mapping),
``PidPosGains`` (PID_pos: its PID, integrator and attitude mapping) and ``FcuGains`` (PID_FCU: the
PX4 position-control parameters set on the vehicle, ``MPC_XY_P``, ...); each controller declares
its class (``annpd_cli.plugin.builtin``), and a gains file names its controller (``gains_file``).

The control signal ``u`` of each axis is a desired acceleration in m/s² in local NED
(docs/controller.md, "The attitude mapping"), so the gains are SI. Every name carries its unit, an
inverse unit written with ``per_``: ``kp_per_s2`` ((m/s²) per m), ``kd_per_s`` ((m/s²) per m/s),
``ki_per_s3`` ((m/s²) per m·s), the learning rate's rate ``gamma_per_s2`` (α̇ = 2γ|u_PD|) and leak
``alpha_leak_per_s``; the learning rate ``alpha*_mps3`` is in m/s³ and the weight bound in m/s²
(|u_ANN| never exceeds it).

The authors' unitless gains (andriyukr/controllers ``cfg/setPID.cfg``, ``cfg/setANN.cfg``) are
converted, not tuned (docs/gains.md, "Converting the authors' gains"): their u tilts the vehicle by
u/π rad (g/π = 3.12 m/s² per unit) and adds u/7 to the hover thrust (g/(7·0.35) = 4.0 m/s² per unit
on the Y6); their k_d acts on a doubled velocity estimate and is kept doubled; their learning law's
hard-coded 1 ms step at 100 Hz runs at λ = 0.1 of real time, so α = λ·α_code and γ = λ²·γ_code.
ANN-PD's PD part and PID_pos's kp, kd start from the same converted numbers, as in the paper, but
are separate values.

The one tuned default is the horizontal weight bound, 2.0 m/s² (``_ANN_XY_WEIGHT_MAX_MPS2``): the
steady disturbance of missions/paper.toml after the rotor loss (0.4-1.6 m/s², seeds 1-10) with a
margin, in place of the authors' ±10 units (31 m/s², far past the tilt limit), which let the
network wind up in the tilt-saturated dash. Its measurements with ``annpd compare`` (seeds 1-10,
held-out seeds 11-20, missions/dash.toml), and everything else that was tried, are in docs/gains.md,
"The one tuned value: the horizontal weight bound" and "What else was tried".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

GRAVITY_MPS2 = 9.80665
"""Standard gravity, as PX4's CONSTANTS_ONE_G."""

TILT_MAX_DEFAULT_RAD = math.radians(50.0)
"""Tilt limit: the authors' 50° (``safeY6.cpp`` and their SITL ``MPC_TILTMAX_AIR 50``)."""

THRUST_MIN_DEFAULT = 0.12
"""Lowest normalised collective thrust, PX4's ``MPC_THR_MIN`` default."""

THRUST_MAX_DEFAULT = 1.0
"""Highest normalised collective thrust, PX4's ``MPC_THR_MAX`` default."""

# The authors' unitless gains and their conversion (module docstring).
_AUTHORS_KP_XY = 2.0
_AUTHORS_KD_XY = 0.6
_AUTHORS_KP_Z = 2.0
_AUTHORS_KD_Z = 0.5
_AUTHORS_KI = 0.1
_AUTHORS_VELOCITY_FACTOR = 2.0  # their odometry velocity is doubled
_AUTHORS_ALPHA0 = 0.1
_AUTHORS_GAMMA = 1.0
_AUTHORS_ALPHA_MAX = 10.0
_AUTHORS_HOVER_THRUST = 0.35
_XY_MPS2_PER_U = GRAVITY_MPS2 / math.pi
_Z_MPS2_PER_U = GRAVITY_MPS2 / (7.0 * _AUTHORS_HOVER_THRUST)
_CODE_TIME_PER_REAL_TIME = 100.0 * 1e-3  # 100 Hz odometry × the hard-coded dt of 1 ms
_ANN_XY_WEIGHT_MAX_MPS2 = 2.0  # the scenario's steady disturbance with a margin (docs/gains.md)

AT_LIMIT_MODES = ("continue", "pause", "conditional")
"""What an axis' learning (ANN-PD's network) or integrator (PID_pos) does while its output is at a
limit: for x and y the attitude mapping's tilt limit; for z the collective thrust limit
(``AccelerationToAttitude.cut_ned``) and the vertical error governor's bound (``z_error_governor``):

- "continue": go on as if the output were delivered (the authors' code; eq 25 assumes it is);
- "pause": no step at all while the output is at the limit;
- "conditional": no step that would push the output further into the limit, as PX4's
  ``PositionControl`` stops its vertical velocity integrator at a thrust limit; a step back out of
  it is taken. A network's learning rate α does not grow during a skipped step either.

docs/controller.md, "At the thrust limit", says why the vertical channels default to "conditional"."""

ANN_WEIGHT_INIT_MAX = 1e-3
"""Initial weights are drawn from U[0, 1e-3) m/s², the authors' ``rand()`` range: learning starts
from (almost) nothing."""


@dataclass(frozen=True, slots=True)
class PdAxisGains:
    """PD gains of one axis (ANN-PD's PD part, eq 19): u_PD = kp·e + kd·ė, u in m/s²."""

    kp_per_s2: float
    """Proportional gain, (m/s²)/m."""
    kd_per_s: float
    """Derivative gain on ė = v_ref − v̂, (m/s²)/(m/s)."""


@dataclass(frozen=True, slots=True)
class AxisGains:
    """PID gains of one axis (PID_pos): u = kp·e + ki·∫e dt + kd·ė, u in m/s²."""

    kp_per_s2: float
    """Proportional gain, (m/s²)/m."""
    kd_per_s: float
    """Derivative gain on ė = v_ref − v̂, (m/s²)/(m/s)."""
    ki_per_s3: float
    """Integral gain, (m/s²)/(m·s)."""


@dataclass(frozen=True, slots=True)
class AnnParams:
    """Parameters of one axis' sliding-mode-trained network (see ``SlidingModeANN``)."""

    alpha0_mps3: float
    """Initial learning rate α(0), m/s³."""
    gamma_per_s2: float
    """Learning rate of α (α̇ = 2γ|u_PD|), s⁻²."""
    alpha_max_mps3: float
    """Upper bound of α (eq 21 made concrete), m/s³; the lower bound is 0."""
    weight_max_mps2: float
    """Bound on every weight, hence on |u_ANN|, m/s²."""
    n_hidden: int = 9
    """Hidden neurons n2 (paper: 9)."""
    boundary_layer_mps2: float = 0.0
    """0 = the faithful hard sign(u_PD); > 0 = sat(u_PD/φ) with this φ (reduces chattering)."""
    alpha_leak_per_s: float = 0.0
    """0 = α only grows (faithful); > 0 = σ-modification α̇ = 2γ|u_PD| − leak·α."""
    hidden: str = "code"
    """Hidden layer: "code" (the authors': v_ji = 1, σ = saturation, so h̄ ≡ 1/n2) or
    "logistic" (eq 17 with a logistic σ and fixed seeded v_ji ~ U[−1, 1])."""
    at_limit: str = "continue"
    """What learning does while the mapping cuts this axis' output (``AT_LIMIT_MODES``):
    "continue" (the authors'), "pause" or "conditional"."""


ANN_XY_DEFAULT = AnnParams(
    alpha0_mps3=_CODE_TIME_PER_REAL_TIME * _AUTHORS_ALPHA0 * _XY_MPS2_PER_U,
    gamma_per_s2=_CODE_TIME_PER_REAL_TIME**2 * _AUTHORS_GAMMA,
    alpha_max_mps3=_CODE_TIME_PER_REAL_TIME * _AUTHORS_ALPHA_MAX * _XY_MPS2_PER_U,
    weight_max_mps2=_ANN_XY_WEIGHT_MAX_MPS2,
)
"""Horizontal ANN: α0 = 0.031 m/s³, γ = 0.01 s⁻², α ≤ 3.12 m/s³, |w| ≤ 2.0 m/s²."""

ANN_Z_DEFAULT = AnnParams(
    alpha0_mps3=_CODE_TIME_PER_REAL_TIME * _AUTHORS_ALPHA0 * _Z_MPS2_PER_U,
    gamma_per_s2=_CODE_TIME_PER_REAL_TIME**2 * _AUTHORS_GAMMA,
    alpha_max_mps3=_CODE_TIME_PER_REAL_TIME * _AUTHORS_ALPHA_MAX * _Z_MPS2_PER_U,
    weight_max_mps2=GRAVITY_MPS2,
    at_limit="conditional",
)
"""Vertical ANN: α0 = 0.040 m/s³, γ = 0.01 s⁻², α ≤ 4.0 m/s³, |w| ≤ g, no learning step further
into the thrust limit (the authors' ``at_limit = "continue"`` winds up on a crippled vehicle)."""


@dataclass(frozen=True, slots=True)
class AttitudeParams:
    """Limits and mode of the acceleration → attitude + thrust mapping (``attitude.py``)."""

    tilt_max_rad: float = TILT_MAX_DEFAULT_RAD
    thrust_min: float = THRUST_MIN_DEFAULT
    thrust_max: float = THRUST_MAX_DEFAULT
    mapping: str = "thrust_vector"
    """"thrust_vector" (PX4 ``bodyzToAttitude``) or "small_angle" (the authors' ``safeY6``)."""
    vertical_first: bool = True
    """True: a tilted thrust vector never asks for more specific force than level flight at the
    tilt limit needs, g/cos(tilt_max_rad); when the vertical channel wants more (the vehicle sinks,
    e.g. after a rotor failure at full tilt), the horizontal part gives way first. False: only the
    tilt cone and ``thrust_max`` limit it (PX4's own order). docs/controller.md, "The attitude
    mapping"."""


_KP_XY_PER_S2 = _AUTHORS_KP_XY * _XY_MPS2_PER_U
_KD_XY_PER_S = _AUTHORS_KD_XY * _AUTHORS_VELOCITY_FACTOR * _XY_MPS2_PER_U
_KP_Z_PER_S2 = _AUTHORS_KP_Z * _Z_MPS2_PER_U
_KD_Z_PER_S = _AUTHORS_KD_Z * _AUTHORS_VELOCITY_FACTOR * _Z_MPS2_PER_U


@dataclass(frozen=True, slots=True)
class AnnPdGains:
    """ANN-PD's gains: the PD part of each axis, the networks and the attitude mapping."""

    xy: PdAxisGains = PdAxisGains(kp_per_s2=_KP_XY_PER_S2, kd_per_s=_KD_XY_PER_S)
    """Horizontal PD: kp = 6.24 s⁻², kd = 3.75 s⁻¹."""
    z: PdAxisGains = PdAxisGains(kp_per_s2=_KP_Z_PER_S2, kd_per_s=_KD_Z_PER_S)
    """Vertical PD: kp = 8.0 s⁻², kd = 4.0 s⁻¹."""
    ann_xy: AnnParams = ANN_XY_DEFAULT
    ann_z: AnnParams = ANN_Z_DEFAULT
    z_error_governor: bool = True
    """True: the vertical position error the PD (and so the network) acts on is bounded so that
    kp·e asks for at most a share of the thrust margin the hover-thrust estimate leaves, and while
    the reference descends so that the descent asked stays within 0.25 m/s of the reference's
    (``controllers._governed_vertical_error_m``; docs/controller.md, "At the thrust limit");
    False: the paper's error, unbounded."""
    attitude: AttitudeParams = field(default_factory=AttitudeParams)


@dataclass(frozen=True, slots=True)
class PidPosGains:
    """PID_pos's gains: the PID of each axis, its integrator and the attitude mapping.

    ``integrator`` chooses the integrator: "unclamped" is the faithful one (``PID.cpp`` has no
    anti-windup, clamp or reset); "clamped" limits |ki·∫e| to ``integral_limit_mps2``; "none" is a
    PD alone.
    """

    xy: AxisGains = AxisGains(kp_per_s2=_KP_XY_PER_S2, kd_per_s=_KD_XY_PER_S, ki_per_s3=_AUTHORS_KI * _XY_MPS2_PER_U)
    """Horizontal: kp = 6.24 s⁻², kd = 3.75 s⁻¹, ki = 0.31 s⁻³."""
    z: AxisGains = AxisGains(kp_per_s2=_KP_Z_PER_S2, kd_per_s=_KD_Z_PER_S, ki_per_s3=_AUTHORS_KI * _Z_MPS2_PER_U)
    """Vertical: kp = 8.0 s⁻², kd = 4.0 s⁻¹, ki = 0.40 s⁻³."""
    integrator: str = "unclamped"
    integral_limit_mps2: float = GRAVITY_MPS2 * math.tan(TILT_MAX_DEFAULT_RAD)
    """Bound on |ki·∫e| for the "clamped" integrator, m/s² (what the tilt limit can deliver)."""
    xy_at_limit: str = "continue"
    """What the horizontal integrators do at the tilt limit (``AT_LIMIT_MODES``); the authors'."""
    z_error_governor: bool = True
    """As ``AnnPdGains.z_error_governor``, for the vertical PID (False: the authors' error)."""
    z_at_limit: str = "conditional"
    """What the vertical integrator does at the thrust limit (``AT_LIMIT_MODES``): no integration
    further into it, as PX4's vertical velocity integrator (the authors' "continue" winds up)."""
    attitude: AttitudeParams = field(default_factory=AttitudeParams)


@dataclass(frozen=True, slots=True)
class FcuGains:
    """PID_FCU's gains: PX4 position-control parameters, by their PX4 names, set on the vehicle.

    The defaults are PX4's (``multicopter_position_control_gain_params.c``; PX4's documented range
    in brackets), which the built-in vehicle boots with, so only the values that differ from them
    are set (PID_FCU declares its gains PX4 parameters: ``plugin.declaration.ControllerInfo.px4_params``).
    On the built-in vehicle they are set at boot; a real autopilot keeps its own tuning (set it
    there, e.g. with QGroundControl).
    """

    MPC_XY_P: float = 0.95
    """Horizontal position P, 1/s [0-2]."""
    MPC_Z_P: float = 1.0
    """Vertical position P, 1/s [0.1-1.5]."""
    MPC_XY_VEL_P_ACC: float = 1.8
    """Horizontal velocity P, (m/s²)/(m/s) [1.2-5]."""
    MPC_XY_VEL_I_ACC: float = 0.4
    """Horizontal velocity I, (m/s²)/m [0-60]."""
    MPC_XY_VEL_D_ACC: float = 0.2
    """Horizontal velocity D, (m/s²)/(m/s²) [0.1-2]."""
    MPC_Z_VEL_P_ACC: float = 4.0
    """Vertical velocity P, (m/s²)/(m/s) [2-15]."""
    MPC_Z_VEL_I_ACC: float = 2.0
    """Vertical velocity I, (m/s²)/m [0.2-3]."""
    MPC_Z_VEL_D_ACC: float = 0.0
    """Vertical velocity D, (m/s²)/(m/s²) [0-2]."""
