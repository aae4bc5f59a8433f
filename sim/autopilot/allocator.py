"""Control allocation: the corrected pseudo-inverse of eq 12 with PX4's sequential desaturation.

The mix is B⁺ (eq 14, corrected) in command units, with its columns normalised as PX4's
``ControlAllocationPseudoInverse::updateControlAllocationMatrixScale`` does, so that the rate
controller's normalised torques mean what they mean on PX4. It is computed once and never
remapped after a rotor failure (the paper's premise): a dead rotor keeps being commanded.
Desaturation follows ``ControlAllocationSequentialDesaturation::mixAirmodeDisabled`` (MC_AIRMODE
0): thrust is never raised to unsaturate, roll/pitch are kept before yaw, yaw is lowest priority.
PX4's CA_METHOD selects it: 2 (automatic, the default: desaturation on a multicopter) or 1; with 0
the pseudo-inverse's output is only clipped to 0..1 (``ControlAllocationPseudoInverse``).
"""

from __future__ import annotations

import numpy as np

from sim.physics.airframe import FLU_TO_FRD, ROTOR_COUNT, AirframeParams, allocation_pinv_flu
from sim.physics.rotation import Vec3

# ruff: noqa: FURB136, PLR1730 - the clamps of these per-step loops stay conditionals (no builtin calls)

MINIMUM_YAW_MARGIN = 0.15  # PX4: yaw may push the upper limit by 15 % before thrust gives way
_NONE_SATURATED = (False, False, False)


def normalised_mix(params: AirframeParams) -> np.ndarray:
    """The 6×4 mix from [thrust, τx, τy, τz] (normalised, FRD) to motor commands 0..1."""
    # Commands c = Ω²/Ω_max², and the FRD wrench is FLU_TO_FRD · (FLU wrench).
    mix = allocation_pinv_flu(params) @ FLU_TO_FRD / params.omega_max_radps**2
    thrust, roll, pitch, yaw = mix[:, 0], mix[:, 1], mix[:, 2], mix[:, 3]
    nz_roll = np.count_nonzero(np.abs(roll / np.abs(roll).max()) > 1e-3)
    nz_pitch = np.count_nonzero(np.abs(pitch / np.abs(pitch).max()) > 1e-3)
    rp_scale = max(np.sqrt(roll @ roll / (nz_roll / 2.0)), np.sqrt(pitch @ pitch / (nz_pitch / 2.0)))
    out = np.empty_like(mix)
    out[:, 0] = thrust / np.abs(thrust).mean()
    out[:, 1] = roll / rp_scale
    out[:, 2] = pitch / rp_scale
    out[:, 3] = yaw / yaw.max()
    return out


class Allocator:
    """Inputs: ``update(thrust, torque)``; outputs motor commands 0..1 and the saturation flags.

    thrust: normalised collective 0..1 (1 = every rotor at full command); torque: normalised FRD.
    ``desaturate`` False: plain output clipping (PX4 CA_METHOD 0).
    """

    def __init__(self, params: AirframeParams, desaturate: bool = True) -> None:
        self.desaturate = desaturate
        mix = normalised_mix(params)
        # Effectiveness (pseudo-inverse of the mix): what thrust and torque a command vector delivers.
        self._mix = mix
        self._effectiveness = np.linalg.pinv(mix)
        #: Motors taken out of the allocation (bit n = motor n+1; PX4 CA_FAILURE_MODE 1).
        self.removed_mask = 0
        self._set_mix(mix, self._effectiveness)
        self.commands = [0.0] * ROTOR_COUNT
        #: The collective thrust the commands produce (PX4: setpoint minus ``unallocated_thrust``).
        self.allocated_thrust = 0.0
        self.saturation_positive = (False, False, False)
        self.saturation_negative = (False, False, False)

    def _set_mix(self, mix: np.ndarray, effectiveness: np.ndarray) -> None:
        self._thrust = tuple(float(v) for v in mix[:, 0])
        self._roll = tuple(float(v) for v in mix[:, 1])
        self._pitch = tuple(float(v) for v in mix[:, 2])
        self._yaw = tuple(float(v) for v in mix[:, 3])
        self._rows_tpy = tuple(zip(self._thrust, self._roll, self._pitch, self._yaw, strict=True))
        self._eff_torque = tuple(tuple(float(v) for v in effectiveness[k]) for k in (1, 2, 3))
        self._eff_thrust = tuple(float(v) for v in effectiveness[0])

    def remove_motor(self, index: int) -> None:
        """Take motor ``index`` (0-based) out of the allocation, as PX4's ControlAllocator does for
        CA_FAILURE_MODE 1 (``check_for_motor_failures``): its effectiveness column is zeroed and the
        pseudo-inverse computed again, keeping the normalisation of the full vehicle (PX4 does not
        rescale after an actuator failure); the motor is then commanded 0."""
        effectiveness = self._effectiveness.copy()
        effectiveness[:, index] = 0.0
        mix = np.linalg.pinv(effectiveness)
        mix[np.abs(mix) < 1e-3] = 0.0  # PX4 normalizeControlAllocationMatrix: small elements to 0
        self.removed_mask |= 1 << index
        self._set_mix(mix, effectiveness)

    def restore_motors(self) -> None:
        """Every motor back in the allocation ("Restoring all motors")."""
        self.removed_mask = 0
        self._set_mix(self._mix, self._effectiveness)

    def update(self, thrust: float, torque: Vec3) -> list[float]:
        """Allocate; returns (and keeps in ``commands``) the six motor commands, clipped to 0..1."""
        tx, ty, tz = torque
        tv, rv, pv, yv = self._thrust, self._roll, self._pitch, self._yaw
        # One plain loop over preallocated lists (no comprehensions, appends or min/max calls):
        # this runs at 500 Hz.
        sp = [0.0] * ROTOR_COUNT
        full = [0.0] * ROTOR_COUNT
        in_range = True
        i = 0
        for t, r, p, y in self._rows_tpy:
            c = t * thrust + r * tx + p * ty
            f = c + y * tz
            sp[i] = c
            full[i] = f
            i += 1  # noqa: SIM113 - cheaper than enumerate's tuple per rotor
            if not (0.0 <= c <= 1.0 and 0.0 <= f <= 1.0):
                in_range = False
        # Fast path: nothing saturated (the common case) needs no desaturation and misses no torque.
        if in_range:
            self.commands = full
            self.allocated_thrust = thrust
            self.saturation_positive = self.saturation_negative = _NONE_SATURATED
            return full
        if self.desaturate:
            _desaturate(sp, tv, 1.0, reduce_only=True)
            _desaturate(sp, rv, 1.0, reduce_only=False)
            _desaturate(sp, pv, 1.0, reduce_only=False)
            for i in range(ROTOR_COUNT):
                sp[i] += yv[i] * tz
            _desaturate(sp, yv, 1.0 + MINIMUM_YAW_MARGIN, reduce_only=False)
            _desaturate(sp, tv, 1.0, reduce_only=True)
        else:
            sp = full
        for i in range(ROTOR_COUNT):
            c = sp[i]
            sp[i] = 0.0 if c < 0.0 else (1.0 if c > 1.0 else c)
        self.commands = sp
        row = self._eff_thrust
        self.allocated_thrust = (
            row[0] * sp[0] + row[1] * sp[1] + row[2] * sp[2] + row[3] * sp[3] + row[4] * sp[4] + row[5] * sp[5]
        )
        # Unallocated torque per axis sets the rate integrators' anti-windup flags.
        pos = []
        neg = []
        for k, want in enumerate(torque):
            row = self._eff_torque[k]
            got = row[0] * sp[0] + row[1] * sp[1] + row[2] * sp[2] + row[3] * sp[3] + row[4] * sp[4] + row[5] * sp[5]
            miss = want - got
            pos.append(miss > 1e-3)
            neg.append(miss < -1e-3)
        self.saturation_positive = (pos[0], pos[1], pos[2])
        self.saturation_negative = (neg[0], neg[1], neg[2])
        return sp


def _gain(sp: list[float], vec: tuple[float, ...], upper: float) -> float:
    """PX4 ``computeDesaturationGain``: the shift along vec that best unsaturates sp in [0, upper]."""
    k_min = 0.0
    k_max = 0.0
    for i in range(ROTOR_COUNT):
        v = vec[i]
        if -1e-6 < v < 1e-6:
            continue
        s = sp[i]
        if s < 0.0:
            k = -s / v
        elif s > upper:
            k = (upper - s) / v
        else:
            continue
        if k < k_min:
            k_min = k
        if k > k_max:
            k_max = k
    return k_min + k_max


def _desaturate(sp: list[float], vec: tuple[float, ...], upper: float, reduce_only: bool) -> None:
    """PX4 ``desaturateActuators``: shift along vec, then by half of the remaining correction.

    reduce_only (for thrust): the first shift may only decrease thrust; as in PX4, the half
    second shift is not restricted.
    """
    k = _gain(sp, vec, upper)
    if reduce_only and k > 0.0:
        return
    for i in range(ROTOR_COUNT):
        sp[i] += k * vec[i]
    k = 0.5 * _gain(sp, vec, upper)
    for i in range(ROTOR_COUNT):
        sp[i] += k * vec[i]
