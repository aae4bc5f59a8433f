"""The hover thrust learnt in flight: a one-state Kalman filter after PX4's hover-thrust estimator.

The attitude controllers map accelerations to thrust with the vehicle's hover thrust, and the
vehicle's ``MPC_THR_HOVER`` is only what it advertises: a default never tuned (PX4 SITL's 0.5 on a
vehicle that hovers at 0.33), a battery sagging, a payload. This estimator starts from the
advertised value and corrects it from the client's own data, as PX4 does onboard
(``mc_hover_thrust_estimator``); the controllers feed the estimate to the attitude mapping every
step (docs/controller.md, "The attitude mapping").

Model (local NED, up positive for the measurement): the vertical specific force is proportional to
the vertical thrust, so a_up = g·T_up/T_h − g, with T_up the collective thrust commanded at the
previous sample projected on the vertical with the attitude measured then, and T_h the state.
Measurement: a_up from the difference of successive velocity estimates (LOCAL_POSITION_NED),
low-passed at ``accel_lowpass_hz`` together with T_up, so that both see the same delay.

Why the commanded thrust: PX4 fuses the thrust its allocator produced
(``MulticopterHoverThrustEstimator.cpp``), which a client cannot see. The actuator outputs
(SERVO_OUTPUT_RAW) are not that thrust: a stopped motor reads zero there, while PX4's allocator,
not told of the failure, still counts it at its setpoint (``ControlAllocator.cpp``). Their
collective is the thrust delivered, whose hover value a rotor failure does not change, while the
mapping's command still goes through that allocator; fusing it was measured worse in every
rotor-failure flight (docs/gains.md, "What else was tried").

Filter, per sample of period dt: the state variance grows by process_noise²·dt² (PX4's form);
the innovation ν = a_up − (g·T_up/T_h − g) with H = −g·T_up/T_h² and S = H²·P + R; a sample is
fused when ν²/(gate²·S) < 1, else (and if the low-passed signed test ratio shows a persistent
offset, > 0.2) the variance is bumped by 1000 times its step growth so the filter relearns a
changed hover thrust. R is learnt from the residuals (2 s time constant, in [1, 400] (m/s²)²,
starting at 5) and scaled up by the speed above ``vz_threshold_mps`` / ``vxy_threshold_mps``
(drag and prop wash). The state stays within the advertised value ± ``thrust_range`` (and
0.1..0.9). It runs only in air: once the vehicle has been ``in_air_height_m`` above where it
stood at the first update after :meth:`HoverThrustEstimator.reset`. Pure and deterministic.

Why 0.3 m and not PX4's 1 m: the wait keeps ground contact out of the measurement (the ground
carries part of the weight, so a_up = 0 at less than hover thrust, and the estimate would learn low).
PX4 waits for ``dist_bottom`` > 1 m because its land detector clears "landed" before the vehicle
is clear of the ground and ``dist_bottom`` may come from a range finder or a terrain estimate
(``MulticopterHoverThrustEstimator.cpp``). The client measures height with the estimate it
controls on, from where the vehicle stood when the flight began; on the built-in vehicle that
height wanders at most 0.10 m on the ground (σ 0.02 m), so 0.3 m is clear of the ground, and ground
effect there is about 1.6 % of thrust for a 12-inch rotor (Cheeseman-Bennett, 1/(1 − (R/4z)²)). A
vehicle that loses a rotor while it climbs slowly (a payload it was not told of) learns the hover
thrust 1.5 s sooner (docs/vehicle.md, "One rotor failed").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from annpd_cli.control.gains import GRAVITY_MPS2
from annpd_cli.state import Estimate, Quaternion

_LPF_TIME_S = 1.0  # residual bias and test-ratio low-pass
_NOISE_LEARNING_TIME_S = 2.0
_OFFSET_RATIO = 0.2
_BUMP = 1000.0
_R_INITIAL = 5.0
_R_MIN = 1.0
_R_MAX = 400.0
_P_MIN = 1e-10
_P_MAX = 1.0
_HOVER_MIN = 0.1
_HOVER_MAX = 0.9


@dataclass(frozen=True, slots=True)
class HoverThrustParams:
    """The estimator's settings; the defaults are PX4's (``hover_thrust_estimator_params.c``)."""

    process_noise_per_s: float = 0.0036  # HTE_HT_NOISE, normalised thrust per second
    gate_sd: float = 3.0  # HTE_ACC_GATE, standard deviations
    initial_sd: float = 0.1  # HTE_HT_ERR_INIT, normalised thrust
    thrust_range: float = 0.2  # HTE_THR_RANGE: the estimate stays within advertised ± this
    vz_threshold_mps: float = 2.0  # HTE_VZ_THR
    vxy_threshold_mps: float = 10.0  # HTE_VXY_THR
    accel_lowpass_hz: float = 5.0  # PX4's velocity-derivative low-pass (MPC_VELD_LP)
    in_air_height_m: float = 0.3  # m above the start; PX4 waits for dist_bottom > 1 m (module docstring)


class HoverThrustEstimator:
    """See the module docstring. Per state sample: :meth:`update` with the estimate, then (once
    the controller has decided) :meth:`set_commanded_thrust`; read ``hover_thrust`` (the
    estimate, normalised) and ``variance`` (normalised thrust²)."""

    __slots__ = (
        "_acc_lpf",
        "_bias_lpf",
        "_filtering",
        "_ground_z_m",
        "_in_air",
        "_last",
        "_max",
        "_min",
        "_params",
        "_r",
        "_ratio_lpf",
        "_thrust_lpf",
        "_thrust_up",
        "advertised",
        "hover_thrust",
        "variance",
    )

    def __init__(self, advertised_hover_thrust: float, params: HoverThrustParams | None = None) -> None:
        """``advertised_hover_thrust``: the vehicle's MPC_THR_HOVER, normalised, in (0, 1)."""
        if not 0.0 < advertised_hover_thrust < 1.0:
            raise ValueError(f"advertised_hover_thrust must be in (0, 1), got {advertised_hover_thrust}")
        self._params = p = params or HoverThrustParams()
        self.advertised = advertised_hover_thrust
        self._min = max(advertised_hover_thrust - p.thrust_range, _HOVER_MIN)
        self._max = min(advertised_hover_thrust + p.thrust_range, _HOVER_MAX)
        self.hover_thrust = advertised_hover_thrust
        self.variance = p.initial_sd**2
        self._r = _R_INITIAL
        self._bias_lpf = 0.0
        self._ratio_lpf = 0.0
        self._acc_lpf = 0.0
        self._thrust_lpf = 0.0
        self._filtering = False
        self._ground_z_m: float | None = None
        self._in_air = False
        self._last: tuple[float, float] | None = None  # (t_s, v_z) of the last sample
        self._thrust_up = math.nan  # commanded at the last sample, projected on the vertical

    def reset(self) -> None:
        """Back to the advertised hover thrust and its initial uncertainty, on the ground."""
        self.hover_thrust = self.advertised
        self.variance = self._params.initial_sd**2
        self._r = _R_INITIAL
        self._bias_lpf = self._ratio_lpf = self._acc_lpf = self._thrust_lpf = 0.0
        self._filtering = False
        self._ground_z_m = None
        self._in_air = False
        self._last = None
        self._thrust_up = math.nan

    def set_commanded_thrust(self, thrust: float | None, attitude_q_wxyz: Quaternion) -> None:
        """The collective thrust (normalised) commanded at this sample, None if none was or it
        says nothing (a fault, a thrust at its limit), and the attitude measured at it: the next
        sample's measurement is taken against their vertical component (skipped after None)."""
        _, qx, qy, _ = attitude_q_wxyz
        r22 = 1.0 - 2.0 * (qx * qx + qy * qy)  # the body z axis's vertical component
        self._thrust_up = math.nan if thrust is None else thrust * r22

    def update(self, estimate: Estimate) -> None:
        """One state sample (vehicle time, local NED position and velocity): fuse the vertical
        acceleration since the last sample against the thrust commanded then."""
        t_s, p = estimate.t_s, self._params
        z_m = estimate.position_ned_m[2]
        vx, vy, vz = estimate.velocity_ned_mps
        if self._ground_z_m is None:
            self._ground_z_m = z_m
        if self._ground_z_m - z_m > p.in_air_height_m:
            self._in_air = True
        last, thrust_up = self._last, self._thrust_up
        self._last = (t_s, vz)
        self._thrust_up = math.nan  # until the controller says what it commands at this sample
        if last is None or not self._in_air or not math.isfinite(thrust_up):
            return
        last_t_s, last_vz = last
        dt_s = t_s - last_t_s
        if not 0.0 < dt_s < 1.0:
            return
        acc_up = -(vz - last_vz) / dt_s
        alpha = dt_s / (dt_s + 1.0 / (2.0 * math.pi * p.accel_lowpass_hz))
        if not self._filtering:  # the first sample in air starts the low-passes at its values
            self._acc_lpf, self._thrust_lpf = acc_up, thrust_up
            self._filtering = True
        self._acc_lpf += alpha * (acc_up - self._acc_lpf)
        self._thrust_lpf += alpha * (thrust_up - self._thrust_lpf)
        noise_scale = max(abs(vz) - p.vz_threshold_mps + 1.0, math.hypot(vx, vy) - p.vxy_threshold_mps + 1.0, 1.0)
        self._fuse(self._acc_lpf, self._thrust_lpf, dt_s, noise_scale)

    def _fuse(self, acc_up: float, thrust_up: float, dt_s: float, noise_scale: float) -> None:
        p = self._params
        step_var = (p.process_noise_per_s * dt_s) ** 2
        self.variance += step_var
        g = GRAVITY_MPS2
        hover = self.hover_thrust
        h = -g * thrust_up / (hover * hover)
        r = self._r * noise_scale * noise_scale
        s = max(h * h * self.variance + r, r)
        innovation = acc_up - (g * thrust_up / hover - g)
        ratio = innovation * innovation / (p.gate_sd * p.gate_sd * s)
        residual = innovation
        if ratio < 1.0:
            gain = self.variance * h / s
            self.hover_thrust = min(max(hover + gain * innovation, self._min), self._max)
            self.variance = min(max((1.0 - gain * h) * self.variance, _P_MIN), _P_MAX)
            residual = acc_up - (g * thrust_up / self.hover_thrust - g)
        elif abs(self._ratio_lpf) > _OFFSET_RATIO:
            self.variance += _BUMP * step_var
        alpha = dt_s / (_LPF_TIME_S + dt_s)
        self._bias_lpf += alpha * (residual - self._bias_lpf)
        self._ratio_lpf += alpha * (math.copysign(min(ratio, 1.0), innovation) - self._ratio_lpf)
        alpha = dt_s / (_NOISE_LEARNING_TIME_S + dt_s)
        unbiased = residual - self._bias_lpf
        self._r = min(
            max((1.0 - alpha) * self._r + alpha * (unbiased * unbiased + h * h * self.variance), _R_MIN), _R_MAX
        )
