"""The Y6 airframe: physical parameters, the rotor table and the allocation matrices of eqs 11-14.

The paper writes its geometry in a z-up body frame (FLU) with the single arm (rotors 3-4) at the
rear. The simulator works in FRD, so the paper's geometry is converted here, once, into the rotor
table; everything else (rigid body, allocation) reads the table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ROTOR_COUNT = 6
GRAVITY_MPS2 = 9.80665  # CONSTANTS_ONE_G in PX4


@dataclass(frozen=True)
class AirframeParams:
    """Physical parameters of the Y6 (defaults and their sources: docs/vehicle.md, "Parameters")."""

    mass_kg: float = 2.206  # the real Y6 (safeY6.cpp)
    arm_length_m: float = 0.28  # l of eq 2
    k_f_n_per_radps2: float = 8.55e-6  # K_F of eq 10, thrust per Ω²
    k_tau_over_k_f_m: float = 0.016  # K_τ / K_F: yaw reaction torque per unit thrust
    # Ω at full command. Not y6.sdf's 1100 rad/s: that is the 1.845 kg Gazebo model's motor; at the
    # real 2.206 kg and with the lower rotors' coaxial loss it would hover at 0.387, and with a
    # fixed B⁺ the dead rotor is then commanded 3 × 0.387 > 1, so PX4's desaturation (which lowers
    # thrust to unsaturate) makes the vehicle sink metres after a rotor loss, which the paper's
    # vehicle did not. 1369 rad/s gives thrust/weight 4, the authors' own figure (safeY6.cpp
    # `thrust_multiplier` 4: "hover thrust is 1/multiplier"): hover at 0.25, dead rotor at 0.75.
    omega_max_radps: float = 1369.0
    inertia_xx_kgm2: float = 0.022
    inertia_yy_kgm2: float = 0.030
    inertia_zz_kgm2: float = 0.040
    motor_time_constant_up_s: float = 0.0125  # first-order lag on Ω while spinning up
    motor_time_constant_down_s: float = 0.025  # ... and while spinning down
    lower_rotor_efficiency: float = 0.8  # thrust factor of a lower rotor in its upper rotor's slipstream
    # Drag: 0.5·ρ·CdA·v² body drag (≈ 9.8 N at 20 m/s) plus rotor drag -k·Ω·v_rel⊥ per rotor with
    # k = PX4 SITL's iris rotorDragCoefficient (≈ 12 N at 20 m/s in total): a level 20 m/s needs
    # ≈ 45° of tilt, and 50° holds at most ≈ 23 m/s (docs/vehicle.md, "Parameters").
    air_density_kgpm3: float = 1.225
    body_drag_area_m2: float = 0.04  # Cd·A, isotropic
    rotor_drag_n_per_radps_mps: float = 1.75e-4  # k of the rotor's in-plane drag per rad/s and m/s (iris)
    ground_friction: float = 0.5  # Coulomb coefficient of the landing gear on the ground

    @property
    def k_tau_nm_per_radps2(self) -> float:
        """K_τ of eq 10: yaw reaction torque per Ω², N·m/(rad/s)²."""
        return self.k_f_n_per_radps2 * self.k_tau_over_k_f_m

    @property
    def rotor_thrust_max_n(self) -> float:
        """Thrust of one clean-inflow rotor at full command, N."""
        return self.k_f_n_per_radps2 * self.omega_max_radps**2

    def hover_thrust(self, mass_kg: float | None = None) -> float:
        """Normalised collective command (0..1) that holds ``mass_kg`` (default: this airframe's) level.

        Thrust is linear in the command (Ω² ∝ command), so hover = m·g / (full thrust of all six
        rotors, with the lower rotors' coaxial loss). This is the published ``MPC_THR_HOVER``.
        """
        m = self.mass_kg if mass_kg is None else mass_kg
        pairs = ROTOR_COUNT // 2
        full_n = pairs * self.rotor_thrust_max_n * (1.0 + self.lower_rotor_efficiency)
        return m * GRAVITY_MPS2 / full_n


@dataclass(frozen=True, slots=True)
class Rotor:
    """One rotor: position in body FRD (m), spin and whether it is the upper of its coaxial pair."""

    number: int  # 1..6 as eq 2
    x_m: float
    y_m: float
    yaw_torque_sign: float  # sign of its reaction torque about body z (FRD, down)
    upper: bool
    partner_index: int  # 0-based index of the other rotor on the same arm


def rotor_table(params: AirframeParams) -> tuple[Rotor, ...]:
    """The six rotors in FRD, numbered as eq 2 (odd = upper CW, even = lower CCW), built from the
    paper's FLU geometry (eq 2; docs/vehicle.md, "Allocation").

    FLU: arm of rotors 1-2 at (l/2, -√3/2·l) front right, 3-4 at (-l, 0) rear, 5-6 at (l/2, +√3/2·l)
    front left. FRD flips y. Upper rotors spin CW seen from above, so their reaction torque turns the
    body CCW seen from above: negative about FRD z (down); the paper's eq 2 writes it +τ about FLU z.
    """
    arm_m = params.arm_length_m
    h = math.sqrt(3.0) / 2.0 * arm_m
    arms_frd = ((0.5 * arm_m, h), (-arm_m, 0.0), (0.5 * arm_m, -h))  # front right, rear, front left (FRD y)
    rotors = []
    for arm, (x, y) in enumerate(arms_frd):
        upper_index = 2 * arm
        rotors.append(Rotor(upper_index + 1, x, y, -1.0, True, upper_index + 1))
        rotors.append(Rotor(upper_index + 2, x, y, +1.0, False, upper_index))
    return tuple(rotors)


def allocation_matrix_flu(params: AirframeParams) -> np.ndarray:
    """B of eq 12 (4×6): [T, τ_p, τ_q, τ_r] (paper, FLU) = B · [Ω₁², …, Ω₆²]."""
    kf, kt, arm_m = params.k_f_n_per_radps2, params.k_tau_nm_per_radps2, params.arm_length_m
    s = math.sqrt(3.0) / 2.0 * arm_m
    half = arm_m / 2
    return np.array(
        [
            [kf, kf, kf, kf, kf, kf],
            [-kf * s, -kf * s, 0.0, 0.0, kf * s, kf * s],
            [-kf * half, -kf * half, kf * arm_m, kf * arm_m, -kf * half, -kf * half],
            [kt, -kt, kt, -kt, kt, -kt],
        ]
    )


def allocation_pinv_flu(params: AirframeParams) -> np.ndarray:
    """B⁺ of eq 14 (6×4), corrected: the right pseudo-inverse Bᵀ(BBᵀ)⁻¹ (eq 13 prints (BᵀB)⁻¹Bᵀ,
    which does not exist for a 4×6 B), with K₂ = 2."""
    kf, kt = params.k_f_n_per_radps2, params.k_tau_nm_per_radps2
    kfl = kf * params.arm_length_m
    r3 = math.sqrt(3.0)
    rows = [
        [1 / kf, -r3 / kfl, -1 / kfl, 1 / kt],
        [1 / kf, -r3 / kfl, -1 / kfl, -1 / kt],
        [1 / kf, 0.0, 2 / kfl, 1 / kt],
        [1 / kf, 0.0, 2 / kfl, -1 / kt],
        [1 / kf, r3 / kfl, -1 / kfl, 1 / kt],
        [1 / kf, r3 / kfl, -1 / kfl, -1 / kt],
    ]
    pinv: np.ndarray = np.array(rows) / 6.0  # numpy types the quotient as Any
    return pinv


# FRD wrench [T (up, N), τx, τy, τz] = FLU_TO_FRD · [T, τ_p, τ_q, τ_r]: x is shared, y and z flip.
FLU_TO_FRD = np.diag([1.0, 1.0, -1.0, -1.0])
