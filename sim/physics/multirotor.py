"""Rigid-body Y6: rotors (eq 10) with first-order motor lag, drag, ground contact, 500 Hz integration.

State in local NED (position, velocity), attitude as a unit quaternion body FRD → NED, body rates
FRD. This is the paper's eqs 3-9 in world-velocity form (m·v̇_NED = R·F_body + m·g·e_z + drag, which
is eq 7 with the Coriolis term absorbed by writing v in the world frame) with eq 9 corrected
(ṙ uses p·q). Pure, no I/O, no randomness.

Integration: the motor lag is integrated exactly over the step (first order, command held); the
rigid body uses semi-implicit (symplectic) Euler with an exact quaternion exponential. That is one
force evaluation per step instead of RK4's four; ``tests/test_sim_physics.py`` checks it against a
0.1 ms RK4 reference on an aggressive manoeuvre.
"""

from __future__ import annotations

import math

from sim.physics.airframe import GRAVITY_MPS2, ROTOR_COUNT, AirframeParams
from sim.physics.rotation import Quat, Vec3


class Multirotor:
    """The vehicle's physics. Inputs: motor commands (0..1), wind, failed rotors; then ``update(dt_s)``.

    Motor command c maps linearly to thrust: Ω_target² = c·Ω_max² (PX4 with THR_MDL_FAC = 1).
    A failed rotor stops (Ω → 0 at once, as the Gazebo motor-failure plugin sets its joint velocity
    to 0): zero thrust and zero torque; its lower partner then sees clean inflow (efficiency 1).
    """

    def __init__(self, params: AirframeParams, mass_kg: float | None = None) -> None:
        self.params = params
        self.mass_kg = params.mass_kg if mass_kg is None else mass_kg
        self._rotors = params.rotor_table()
        self._kf = params.k_f_n_per_radps2
        self._kt = params.k_tau_nm_per_radps2
        self._omega_max2 = params.omega_max_radps**2
        self._ixx, self._iyy, self._izz = params.inertia_xx_kgm2, params.inertia_yy_kgm2, params.inertia_zz_kgm2
        self._drag_coef = 0.5 * params.air_density_kgpm3 * params.body_drag_area_m2
        # Position, velocity (NED), attitude (body → NED), body rates (FRD).
        self.position_ned_m: Vec3 = (0.0, 0.0, 0.0)
        self.velocity_ned_mps: Vec3 = (0.0, 0.0, 0.0)
        self.attitude_q: Quat = (1.0, 0.0, 0.0, 0.0)
        self.rate_frd_radps: Vec3 = (0.0, 0.0, 0.0)
        self.acceleration_ned_mps2: Vec3 = (0.0, 0.0, 0.0)  # realised over the last step
        self.rotor_speed_radps = [0.0] * ROTOR_COUNT
        self.on_ground = True
        self._commands = [0.0] * ROTOR_COUNT
        self._failed = [False] * ROTOR_COUNT
        self._wind_ned_mps: Vec3 = (0.0, 0.0, 0.0)

    # -- inputs ------------------------------------------------------------------------------------
    def set_motor_commands(self, commands: list[float]) -> None:
        """Normalised motor commands 0..1 (values outside are clipped by the ESC model)."""
        self._commands = commands

    def set_wind(self, wind_ned_mps: Vec3) -> None:
        """Wind velocity (air mass velocity) in NED, m/s."""
        self._wind_ned_mps = wind_ned_mps

    def set_rotor_failed(self, index: int, failed: bool) -> None:
        """Stop (failed=True) or restore rotor ``index`` (0-based)."""
        self._failed[index] = failed
        if failed:
            self.rotor_speed_radps[index] = 0.0

    @property
    def rotor_failed(self) -> tuple[bool, ...]:
        """Which rotors are stopped, in motor order 1-6."""
        return tuple(self._failed)

    # -- model -------------------------------------------------------------------------------------
    def wrench(self) -> tuple[float, float, float, float, float]:
        """Rotor wrench at the current rotor speeds: (thrust N (up), τx, τy, τz N·m FRD, ΣΩ rad/s)."""
        kf, kt = self._kf, self._kt
        eta_low = self.params.lower_rotor_efficiency
        speed, failed = self.rotor_speed_radps, self._failed
        thrust = tau_x = tau_y = tau_z = omega_sum = 0.0
        for i, rotor in enumerate(self._rotors):
            omega = speed[i]
            if omega == 0.0:
                continue
            w2 = omega * omega
            f = kf * w2
            if not rotor.upper and not failed[rotor.partner_index]:
                f *= eta_low
            thrust += f
            # Force F_z = -f (up) at (x, y, 0): τ = r × F gives τx = y·F_z, τy = -x·F_z.
            tau_x -= rotor.y_m * f
            tau_y += rotor.x_m * f
            tau_z += rotor.yaw_torque_sign * kt * w2
            omega_sum += omega
        return thrust, tau_x, tau_y, tau_z, omega_sum

    def accelerations(
        self, velocity: Vec3, q: Quat, rate: Vec3, wrench: tuple[float, float, float, float, float]
    ) -> tuple[Vec3, Vec3]:
        """Linear acceleration (NED, m/s²) and angular acceleration (FRD, rad/s²) of a state.

        Ground contact is not included (it is a constraint applied after the step).
        """
        thrust, tau_x, tau_y, tau_z, omega_sum = wrench
        w, x, y, z = q
        # Body z axis (down) in NED: third column of R(q).
        zx = 2.0 * (w * y + x * z)
        zy = 2.0 * (y * z - w * x)
        zz = w * w - x * x - y * y + z * z
        m = self.mass_kg
        rx = velocity[0] - self._wind_ned_mps[0]
        ry = velocity[1] - self._wind_ned_mps[1]
        rz = velocity[2] - self._wind_ned_mps[2]
        speed = math.sqrt(rx * rx + ry * ry + rz * rz)
        # Rotor drag acts on the air-relative velocity in the rotor plane (⊥ body z).
        axial = rx * zx + ry * zy + rz * zz
        k_rot = self.params.rotor_drag_n_per_radps_mps * omega_sum
        k_body = self._drag_coef * speed
        fx = -thrust * zx - k_rot * (rx - axial * zx) - k_body * rx
        fy = -thrust * zy - k_rot * (ry - axial * zy) - k_body * ry
        fz = -thrust * zz - k_rot * (rz - axial * zz) - k_body * rz
        acc = (fx / m, fy / m, fz / m + GRAVITY_MPS2)
        p, qr, r = rate
        ixx, iyy, izz = self._ixx, self._iyy, self._izz
        ang = (
            (tau_x - (izz - iyy) * qr * r) / ixx,
            (tau_y - (ixx - izz) * p * r) / iyy,
            (tau_z - (iyy - ixx) * p * qr) / izz,
        )
        return acc, ang

    def _update_motors(self, dt_s: float) -> None:
        """Exact first-order lag of each rotor speed towards its commanded speed over dt_s."""
        params = self.params
        a_up = 1.0 - math.exp(-dt_s / params.motor_time_constant_up_s)
        a_down = 1.0 - math.exp(-dt_s / params.motor_time_constant_down_s)
        omega_max2 = self._omega_max2
        speed = self.rotor_speed_radps
        for i in range(ROTOR_COUNT):
            if self._failed[i]:
                continue
            c = self._commands[i]
            c = 0.0 if c < 0.0 else (1.0 if c > 1.0 else c)
            target = math.sqrt(c * omega_max2)
            current = speed[i]
            speed[i] = current + (target - current) * (a_up if target > current else a_down)

    def update(self, dt_s: float) -> None:
        """Advance the physics by dt_s seconds."""
        self._update_motors(dt_s)
        wrench = self.wrench()
        v0 = self.velocity_ned_mps
        q = self.attitude_q
        acc, ang = self.accelerations(v0, q, self.rate_frd_radps, wrench)
        # Semi-implicit Euler: velocities first, then positions/attitude with the new velocities.
        p, qr, r = self.rate_frd_radps
        p += ang[0] * dt_s
        qr += ang[1] * dt_s
        r += ang[2] * dt_s
        vx = v0[0] + acc[0] * dt_s
        vy = v0[1] + acc[1] * dt_s
        vz = v0[2] + acc[2] * dt_s
        px, py, pz = self.position_ned_m
        px += vx * dt_s
        py += vy * dt_s
        pz += vz * dt_s
        q = _integrate_attitude(q, p, qr, r, dt_s)

        # Ground contact at z = 0 (home level, flat). The gear is a unilateral constraint: it
        # stops penetration, and while the vehicle is pressed onto it (rotor lift below weight)
        # it holds the vehicle level and at rest, with Coulomb friction on the horizontal motion.
        on_ground = False
        if pz >= 0.0:
            pz = 0.0
            if vz > 0.0:
                vz = 0.0
            thrust_up_n = wrench[0] * (q[0] * q[0] - q[1] * q[1] - q[2] * q[2] + q[3] * q[3])
            normal_n = self.mass_kg * GRAVITY_MPS2 - thrust_up_n
            if normal_n > 0.0:
                on_ground = True
                vz = 0.0
                dv = self.params.ground_friction * normal_n / self.mass_kg * dt_s
                h = math.hypot(vx, vy)
                if h <= dv:
                    vx = vy = 0.0
                else:
                    scale = (h - dv) / h
                    vx *= scale
                    vy *= scale
                # Level the body, keep its heading, stop its rotation.
                yaw = math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))
                q = (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))
                p = qr = r = 0.0
        self.on_ground = on_ground
        inv_dt = 1.0 / dt_s
        self.acceleration_ned_mps2 = ((vx - v0[0]) * inv_dt, (vy - v0[1]) * inv_dt, (vz - v0[2]) * inv_dt)
        self.velocity_ned_mps = (vx, vy, vz)
        self.position_ned_m = (px, py, pz)
        self.rate_frd_radps = (p, qr, r)
        self.attitude_q = q

    def specific_force_frd_mps2(self) -> Vec3:
        """What an ideal accelerometer reads now: R(q)ᵀ·(a - g·e_z), m/s², body FRD."""
        ax, ay, az = self.acceleration_ned_mps2
        w, x, y, z = self.attitude_q
        # Inline R(q)ᵀ·v.
        vx, vy, vz = ax, ay, az - GRAVITY_MPS2
        x, y, z = -x, -y, -z
        tx = 2.0 * (y * vz - z * vy)
        ty = 2.0 * (z * vx - x * vz)
        tz = 2.0 * (x * vy - y * vx)
        return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx))


def _integrate_attitude(q: Quat, p: float, qr: float, r: float, dt_s: float) -> Quat:
    """q ⊗ exp(½·ω·dt): exact for a body rate held over the step; renormalised against round-off."""
    angle = math.sqrt(p * p + qr * qr + r * r) * dt_s
    if angle < 1e-12:
        return q
    half = 0.5 * angle
    s = math.sin(half) / angle * dt_s
    dw, dx, dy, dz = math.cos(half), p * s, qr * s, r * s
    w, x, y, z = q
    nw = w * dw - x * dx - y * dy - z * dz
    nx = w * dx + x * dw + y * dz - z * dy
    ny = w * dy - x * dz + y * dw + z * dx
    nz = w * dz + x * dy - y * dx + z * dw
    n = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    return (nw * n, nx * n, ny * n, nz * n)
