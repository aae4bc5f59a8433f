"""Desired acceleration (local NED) + yaw → attitude quaternion (NED→FRD) + normalised thrust.

Pure and deterministic. Frames: accelerations in local NED (z down, m/s²); the quaternion is
(w, x, y, z) of the rotation from body FRD to NED, which is the quaternion MAVLink's
SET_ATTITUDE_TARGET carries ("from MAV_FRAME_LOCAL_NED to MAV_FRAME_BODY_FRD") and PX4's ``q_d``.
Thrust is normalised collective thrust in [0, 1], linear in force with ``hover_thrust``
(the vehicle's MPC_THR_HOVER) producing 1 g, as PX4's position controller assumes.
"""

from __future__ import annotations

import math

from annpd_cli.control.gains import GRAVITY_MPS2, AttitudeParams
from annpd_cli.state import Quaternion, Vector3

MAPPINGS = ("thrust_vector", "small_angle")
_DEFAULT_PARAMS = AttitudeParams()


class AccelerationToAttitude:
    """Maps a desired acceleration to an attitude setpoint and collective thrust.

    ``mapping="thrust_vector"`` (default) is PX4's convention: the thrust must supply the
    specific force f = a − g·e_z; the body z axis is −f/|f| and ``bodyzToAttitude`` completes the
    frame from the yaw (PX4 ``src/modules/mc_pos_control/PositionControl/ControlMath.cpp``).
    Limits, in PX4's order of priority:

    1. The upward specific force is at least what ``thrust_min`` gives level, so the vehicle is
       never asked to push down (commands to fall faster than that are not feasible).
    2. Tilt ≤ ``tilt_max_rad``: the horizontal part is shortened, the vertical part kept (PX4
       ``ControlMath::limitTilt`` followed by dividing the vertical thrust by cos(tilt)).
    3. Thrust ≤ ``thrust_max`` with vertical priority: horizontal thrust gets what is left
       (``PositionControl``'s thrust saturation, without the later MPC_THR_XY_MARG margin).
    4. With ``vertical_first`` (default), an upward specific force above 1 g leaves the
       horizontal part only what keeps |f| ≤ g/cos(tilt_max), the force of level flight at the
       tilt limit: a vehicle that sinks at full tilt (a rotor lost in a dash) levels first
       instead of waiting for the thrust limit, which a crippled vehicle never reaches.

    Unlike PX4's modern ``_accelerationControl``, which tilts by (−a_x, −a_y, g) and so scales the
    horizontal acceleration by (1 − a_z/g), the exact vector f is used, so the achieved
    acceleration equals the desired one within the limits (``attitude_to_acceleration`` inverts
    it). Tilt stays below 90°, so PX4's inverted-flight branches never apply.

    ``mapping="small_angle"`` is the authors' ``safeY6.cpp`` mapping written in NED/FRD with u in
    m/s² (docs/controller.md, "The attitude mapping"): pitch = −a_forward/g, roll = a_right/g, each clipped to
    the tilt limit, thrust = T_hover·(1 − a_z/g)·(1/cos φ + 1/cos θ − 1), clipped to the thrust
    limits.
    """

    __slots__ = (
        "_f_level_tilt_sq_mps4",
        "_f_max_mps2",
        "_f_up_min_mps2",
        "_hover_thrust",
        "_small_angle",
        "_tan_tilt_max",
        "_thrust_max",
        "_thrust_min",
        "_tilt_cut_x",
        "_tilt_cut_y",
        "_tilt_max_rad",
        "_vertical_cut",
    )

    def __init__(self, hover_thrust: float, params: AttitudeParams = _DEFAULT_PARAMS) -> None:
        """``hover_thrust``: normalised thrust that holds 1 g (MPC_THR_HOVER, or its estimate), in
        (thrust_min, thrust_max]."""
        if params.mapping not in MAPPINGS:
            raise ValueError(f"mapping must be one of {MAPPINGS}, got {params.mapping!r}")
        if not 0.0 < params.tilt_max_rad < math.pi / 2:
            raise ValueError(f"tilt_max_rad must be in (0, pi/2), got {params.tilt_max_rad}")
        if not 0.0 <= params.thrust_min < params.thrust_max <= 1.0:
            raise ValueError(f"need 0 <= thrust_min < thrust_max <= 1, got {params.thrust_min}, {params.thrust_max}")
        self._tilt_max_rad = params.tilt_max_rad
        self._tan_tilt_max = math.tan(params.tilt_max_rad)
        self._thrust_min = params.thrust_min
        self._thrust_max = params.thrust_max
        self._small_angle = params.mapping == "small_angle"
        # |f|² of level flight at the tilt limit, (g/cos(tilt_max))²; infinite: no such bound.
        level_tilt_mps2 = GRAVITY_MPS2 / math.cos(params.tilt_max_rad)
        self._f_level_tilt_sq_mps4 = level_tilt_mps2 * level_tilt_mps2 if params.vertical_first else math.inf
        self._hover_thrust = 0.0
        self._f_up_min_mps2 = 0.0
        self._f_max_mps2 = 0.0
        self.set_hover_thrust(hover_thrust)
        self._tilt_cut_x = 0
        self._tilt_cut_y = 0
        self._vertical_cut = 0

    @property
    def hover_thrust(self) -> float:
        """The normalised thrust that holds 1 g, as last set."""
        return self._hover_thrust

    @property
    def thrust_min(self) -> float:
        """The lowest collective thrust the mapping commands (normalised)."""
        return self._thrust_min

    @property
    def thrust_max(self) -> float:
        """The highest collective thrust the mapping commands (normalised)."""
        return self._thrust_max

    def set_hover_thrust(self, hover_thrust: float) -> None:
        """A new hover thrust (normalised, in (thrust_min, thrust_max]); the next ``compute`` uses it."""
        if not self._thrust_min < hover_thrust <= self._thrust_max:
            raise ValueError(
                f"need thrust_min < hover_thrust <= thrust_max, got {self._thrust_min}, {hover_thrust}, "
                f"{self._thrust_max}"
            )
        self._hover_thrust = float(hover_thrust)
        # Specific forces (m/s²) at the thrust limits.
        self._f_up_min_mps2 = GRAVITY_MPS2 * self._thrust_min / hover_thrust
        self._f_max_mps2 = GRAVITY_MPS2 * self._thrust_max / hover_thrust

    @property
    def tilt_limited(self) -> bool:
        """True if the last ``compute`` cut the horizontal acceleration (tilt or thrust limit)."""
        return self._tilt_cut_x != 0 or self._tilt_cut_y != 0

    @property
    def thrust_limited(self) -> bool:
        """True if the last ``compute`` clipped the collective thrust to its limits."""
        return self._vertical_cut != 0

    @property
    def cut_ned(self) -> tuple[int, int, int]:
        """Per NED axis, the side on which the last ``compute`` cut the desired acceleration: −1
        where it wanted more than the limits give towards −axis, +1 towards +axis, 0 uncut. On z,
        −1 is an upward demand beyond ``thrust_max``, +1 a downward one below ``thrust_min``; on x
        and y, the sign of a component the tilt (or thrust) limit shortened."""
        return (self._tilt_cut_x, self._tilt_cut_y, self._vertical_cut)

    def compute(self, ax: float, ay: float, az: float, yaw_rad: float) -> tuple[Quaternion, float]:
        """Return (q_wxyz, thrust) for the desired NED acceleration (m/s²) and yaw (rad)."""
        if self._small_angle:
            return self._small_angle_map(ax, ay, az, yaw_rad)
        f_up_wanted = GRAVITY_MPS2 - az
        f_up = max(f_up_wanted, self._f_up_min_mps2)
        f_h = math.hypot(ax, ay)
        f_h_max = f_up * self._tan_tilt_max
        f_total = math.hypot(f_h, f_up)
        if f_total > self._f_max_mps2:
            # Vertical priority: keep f_up (up to the maximum), give the horizontal what is left.
            if f_up >= self._f_max_mps2:
                f_up = self._f_max_mps2
                f_h_max = 0.0
            else:
                f_h_max = min(f_h_max, math.sqrt(self._f_max_mps2**2 - f_up**2))
        if f_up > GRAVITY_MPS2:
            # Vertical first: above 1 g upward the horizontal part gets only what keeps |f| within
            # level flight at the tilt limit (below 1 g the tilt cone is the tighter bound).
            room_sq = self._f_level_tilt_sq_mps4 - f_up * f_up
            f_h_max = min(f_h_max, math.sqrt(room_sq)) if room_sq > 0.0 else 0.0
        self._set_tilt_cut(f_h > f_h_max, ax, ay)
        if f_h > f_h_max:
            # Normalise by the larger component first: exact even when hypot overflowed.
            m = max(abs(ax), abs(ay))
            ux, uy = ax / m, ay / m
            scale = f_h_max / math.hypot(ux, uy)
            ax, ay = ux * scale, uy * scale
            f_h = f_h_max
        f_total = math.hypot(f_h, f_up)
        thrust = self._hover_thrust * f_total / GRAVITY_MPS2
        thrust = min(max(thrust, self._thrust_min), self._thrust_max)
        self._vertical_cut = -1 if f_up < f_up_wanted else (1 if f_up > f_up_wanted else 0)
        inv = 1.0 / f_total
        return _body_z_to_quaternion(-ax * inv, -ay * inv, f_up * inv, yaw_rad), thrust

    def _small_angle_map(self, ax: float, ay: float, az: float, yaw_rad: float) -> tuple[Quaternion, float]:
        """The authors' ``safeY6`` mapping (class docstring)."""
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        lim = self._tilt_max_rad
        pitch_wanted = -(ax * c + ay * s) / GRAVITY_MPS2
        roll_wanted = (-ax * s + ay * c) / GRAVITY_MPS2
        pitch = min(max(pitch_wanted, -lim), lim)
        roll = min(max(roll_wanted, -lim), lim)
        self._set_tilt_cut(pitch != pitch_wanted or roll != roll_wanted, ax, ay)
        thrust_wanted = (
            self._hover_thrust * (1.0 - az / GRAVITY_MPS2) * (1.0 / math.cos(roll) + 1.0 / math.cos(pitch) - 1.0)
        )
        thrust = min(max(thrust_wanted, self._thrust_min), self._thrust_max)
        # More thrust than the maximum is an upward (−z) demand cut.
        self._vertical_cut = -1 if thrust < thrust_wanted else (1 if thrust > thrust_wanted else 0)
        return euler_to_quaternion(roll, pitch, yaw_rad), thrust

    def _set_tilt_cut(self, cut: bool, ax: float, ay: float) -> None:
        """Record the sides of a horizontal cut: those of the desired components."""
        if cut:
            self._tilt_cut_x = 1 if ax > 0.0 else (-1 if ax < 0.0 else 0)
            self._tilt_cut_y = 1 if ay > 0.0 else (-1 if ay < 0.0 else 0)
        else:
            self._tilt_cut_x = 0
            self._tilt_cut_y = 0


def _body_z_to_quaternion(bz0: float, bz1: float, bz2: float, yaw_rad: float) -> Quaternion:
    """PX4 ``ControlMath::bodyzToAttitude`` for a unit body z (NED) with bz2 > 0, as a quaternion.

    x_b = normalize(y_C × z_b) with y_C = (−sin ψ, cos ψ, 0), y_b = z_b × x_b; R = [x_b y_b z_b].
    """
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    # y_C × z_b, written out
    bx0, bx1, bx2 = c * bz2, s * bz2, -s * bz1 - c * bz0
    n = 1.0 / math.sqrt(bx0 * bx0 + bx1 * bx1 + bx2 * bx2)
    bx0, bx1, bx2 = bx0 * n, bx1 * n, bx2 * n
    by0 = bz1 * bx2 - bz2 * bx1
    by1 = bz2 * bx0 - bz0 * bx2
    by2 = bz0 * bx1 - bz1 * bx0
    return dcm_to_quaternion(bx0, by0, bz0, bx1, by1, bz1, bx2, by2, bz2)


def dcm_to_quaternion(
    r00: float,
    r01: float,
    r02: float,
    r10: float,
    r11: float,
    r12: float,
    r20: float,
    r21: float,
    r22: float,
) -> Quaternion:
    """Rotation matrix (row-major, body→NED) → unit quaternion (w, x, y, z) with w ≥ 0.

    The branch on the largest diagonal term keeps the square root well away from zero
    (as PX4 ``matrix::Quaternion(const Dcm&)``).
    """
    tr = r00 + r11 + r22
    if tr > 0.0:
        t = math.sqrt(tr + 1.0) * 2.0
        w, x, y, z = 0.25 * t, (r21 - r12) / t, (r02 - r20) / t, (r10 - r01) / t
    elif r00 > r11 and r00 > r22:
        t = math.sqrt(1.0 + r00 - r11 - r22) * 2.0
        w, x, y, z = (r21 - r12) / t, 0.25 * t, (r01 + r10) / t, (r02 + r20) / t
    elif r11 > r22:
        t = math.sqrt(1.0 + r11 - r00 - r22) * 2.0
        w, x, y, z = (r02 - r20) / t, (r01 + r10) / t, 0.25 * t, (r12 + r21) / t
    else:
        t = math.sqrt(1.0 + r22 - r00 - r11) * 2.0
        w, x, y, z = (r10 - r01) / t, (r02 + r20) / t, (r12 + r21) / t, 0.25 * t
    if w < 0.0:
        return (-w, -x, -y, -z)
    return (w, x, y, z)


def euler_to_quaternion(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quaternion:
    """Z-Y-X (yaw, pitch, roll) Euler angles of FRD in NED → quaternion (w, x, y, z)."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def attitude_to_acceleration(q_wxyz: Quaternion, thrust: float, hover_thrust: float) -> Vector3:
    """The NED acceleration (m/s²) that attitude ``q_wxyz`` and normalised ``thrust`` produce.

    a = g·e_z − g·(thrust/hover_thrust)·z_b, z_b = third column of R(q): the inverse of the
    thrust-vector mapping, for checks and for users who log attitude setpoints.
    """
    w, x, y, z = q_wxyz
    zb0 = 2.0 * (x * z + w * y)
    zb1 = 2.0 * (y * z - w * x)
    zb2 = 1.0 - 2.0 * (x * x + y * y)
    k = GRAVITY_MPS2 * thrust / hover_thrust
    return (-k * zb0, -k * zb1, GRAVITY_MPS2 - k * zb2)
