"""Geometric tracking on SE(3) (Lee, Leok, McClamroch 2010), the position loop, as an annpd controller.

T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)",
49th IEEE Conference on Decision and Control, 2010, pp. 5420-5425 (doi:10.1109/CDC.2010.5717652).
Their model is m·ẍ = m·g·e3 − f·R·e3 with e3 down, which is local NED and body FRD as annpd has
them. Their position loop, per unit mass, with the reference's velocity and acceleration as
feed-forward (eqs 15-17 of the paper):

    e_x = x − x_d,  e_v = v − v_d
    A    = −k_x·e_x − k_v·e_v − g·e3 + ẍ_d          the specific force the thrust must give
    b3_d = −A / ‖A‖                                  the body z axis wanted
    f/m  = −A · (R·e3)                               the thrust, on the body z axis it has *now*
    b2_d = (b3_d × b1_c) / ‖b3_d × b1_c‖,  R_d = [b2_d × b3_d, b2_d, b3_d]

with b1_c = (cos ψ, sin ψ, 0) from the reference yaw. Their attitude loop (the moments on SO(3))
is the autopilot's here: the controller sends R_d and the collective thrust as SET_ATTITUDE_TARGET
(output "attitude"), and PX4's attitude and rate loops track them. What makes it geometric at
this level is the thrust: it is A projected on the body axis the vehicle has, not ‖A‖, so while
the attitude is still turning the thrust does not push the wrong way.

What the paper leaves to the vehicle, made concrete:

- thrust in annpd's normalised units: T = T_hover·(f/m)/g, with T_hover annpd's hover-thrust
  estimate (``context.hover_thrust``, learnt in flight: after a rotor failure it rises), clipped
  to the vehicle's thrust range;
- the tilt of b3_d within the vehicle's limit (``context.tilt_max_rad``): the horizontal part of
  A is shortened, the vertical kept, as PX4's ``ControlMath::limitTilt``; and A never asks the
  vehicle to push down (its upward part is at least what the minimum thrust gives);
- the gains per axis pair (x, y) and z, as annpd's other controllers have them; no integral term
  (the paper has none), so a steady disturbance (wind, a lost rotor's torque) leaves an offset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from annpd_cli.control.attitude import dcm_to_quaternion
from annpd_cli.plugin import INTERFACE_VERSION, Context, Estimate, Reference, Setpoint

GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True)
class Se3Gains:
    """The position loop's gains, per unit mass (u in m/s²). The defaults are the stiffness of
    ANN-PD's PD part (the authors' converted gains), so that a comparison is of the structure."""

    kx_xy_per_s2: float = 6.24
    """Position gain k_x, north and east, (m/s²)/m."""
    kx_z_per_s2: float = 8.0
    """Position gain k_x, down, (m/s²)/m."""
    kv_xy_per_s: float = 3.75
    """Velocity gain k_v, north and east, (m/s²)/(m/s)."""
    kv_z_per_s: float = 4.0
    """Velocity gain k_v, down, (m/s²)/(m/s)."""
    feed_forward: bool = True
    """True: the reference's velocity and acceleration enter e_v and A (the paper's); False: v_d
    and ẍ_d are taken as zero, as a PD on position flies."""

    def __post_init__(self) -> None:
        if not (self.kx_xy_per_s2 > 0.0 and self.kx_z_per_s2 > 0.0):
            raise ValueError("the position gains kx_xy_per_s2 and kx_z_per_s2 must be > 0")


class Se3Controller:
    """The SE(3) position loop (module docstring), declared through annpd's controller interface."""

    annpd_interface = INTERFACE_VERSION
    name = "se3"
    label = "SE(3)"
    output = "attitude"
    gains = Se3Gains
    search_space: ClassVar[dict[str, dict[str, object]]] = {
        # The PD-like gains bracketed by about a factor of 3 either way, as ANN-PD's PD part's.
        "kx_xy_per_s2": {"low": 2.0, "high": 20.0, "scale": "log"},
        "kv_xy_per_s": {"low": 1.2, "high": 12.0, "scale": "log"},
        "kx_z_per_s2": {"low": 2.5, "high": 25.0, "scale": "log"},
        "kv_z_per_s": {"low": 1.3, "high": 13.0, "scale": "log"},
    }
    log_columns = ("se3_fx_mps2", "se3_fy_mps2", "se3_fz_mps2", "se3_tilt_error_rad")
    compared_with = ("annpd",)
    color = "tab:green"

    def __init__(self, context: Context, gains: Se3Gains) -> None:
        self._hover = context.hover_thrust
        self._thrust_min = context.thrust_min
        self._thrust_max = context.thrust_max
        self._tan_tilt_max = math.tan(context.tilt_max_rad)
        self._gains = gains
        self._logged: tuple[float, float, float, float] = (math.nan, math.nan, math.nan, math.nan)

    def reset(self) -> None:
        """Nothing to forget: the loop has no state of its own."""
        self._logged = (math.nan, math.nan, math.nan, math.nan)

    def update(self, t_s: float, reference: Reference, estimate: Estimate) -> Setpoint:
        """One step: R_d and the collective thrust for the reference at vehicle time ``t_s``."""
        g = self._gains
        p, v = estimate.position_ned_m, estimate.velocity_ned_mps
        pd = reference.position_ned_m
        vd = reference.velocity_ned_mps if g.feed_forward else (0.0, 0.0, 0.0)
        ad = reference.acceleration_ned_mps2 if g.feed_forward else (0.0, 0.0, 0.0)
        ax = -g.kx_xy_per_s2 * (p[0] - pd[0]) - g.kv_xy_per_s * (v[0] - vd[0]) + ad[0]
        ay = -g.kx_xy_per_s2 * (p[1] - pd[1]) - g.kv_xy_per_s * (v[1] - vd[1]) + ad[1]
        az = -g.kx_z_per_s2 * (p[2] - pd[2]) - g.kv_z_per_s * (v[2] - vd[2]) + ad[2] - GRAVITY_MPS2
        ax, ay, az = self._within_limits(ax, ay, az)
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        b3 = (-ax / norm, -ay / norm, -az / norm)
        z_body = _body_z(estimate.attitude_q_wxyz)
        specific_thrust = -(ax * z_body[0] + ay * z_body[1] + az * z_body[2])
        thrust = self._hover.value * max(specific_thrust, 0.0) / GRAVITY_MPS2
        thrust = min(max(thrust, self._thrust_min), self._thrust_max)
        cos_error = b3[0] * z_body[0] + b3[1] * z_body[1] + b3[2] * z_body[2]
        self._logged = (ax, ay, az + GRAVITY_MPS2, math.acos(min(1.0, max(-1.0, cos_error))))
        yaw = reference.yaw_rad
        return Setpoint(kind="attitude", attitude_q_wxyz=_attitude(b3, yaw), thrust=thrust, yaw_rad=yaw)

    def log_values(self) -> tuple[float, float, float, float]:
        """The demand A + g·e3 (the acceleration asked for, NED, m/s²) and the angle between b3_d
        and the body z axis the vehicle has (rad), for this step."""
        return self._logged

    def _within_limits(self, ax: float, ay: float, az: float) -> tuple[float, float, float]:
        """A with its upward part at least the minimum thrust's and its tilt within the limit."""
        up_min = GRAVITY_MPS2 * self._thrust_min / self._hover.value
        up = max(-az, up_min)
        horizontal = math.hypot(ax, ay)
        limit = up * self._tan_tilt_max
        if horizontal > limit:
            ax, ay = ax * limit / horizontal, ay * limit / horizontal
        return ax, ay, -up


def _body_z(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """R·e3: the body z axis in NED of the attitude q (w, x, y, z), body FRD → NED."""
    w, x, y, z = q
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


def _attitude(b3: tuple[float, float, float], yaw_rad: float) -> tuple[float, float, float, float]:
    """R_d = [b2_d × b3_d, b2_d, b3_d] with b2_d = b3_d × b1_c / ‖·‖, b1_c = (cos ψ, sin ψ, 0), as a
    quaternion (w, x, y, z), w ≥ 0."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    b2 = (-b3[2] * s, b3[2] * c, b3[0] * s - b3[1] * c)  # b3 × (c, s, 0)
    n = math.sqrt(b2[0] * b2[0] + b2[1] * b2[1] + b2[2] * b2[2])
    b2 = (b2[0] / n, b2[1] / n, b2[2] / n)
    b1 = (b2[1] * b3[2] - b2[2] * b3[1], b2[2] * b3[0] - b2[0] * b3[2], b2[0] * b3[1] - b2[1] * b3[0])
    return dcm_to_quaternion(b1[0], b2[0], b3[0], b1[1], b2[1], b3[1], b1[2], b2[2], b3[2])
