"""Wind: a mean wind, Dryden turbulence (MIL-F-8785C, low altitude) and an optional gust window.

Turbulence components are in the mean-wind frame (u along the mean wind, v to its right, w down),
shaped by the MIL-F-8785C forming filters (algorithm.md §6.1)

    H_u = σ_u·√(2L_u/(πV)) / (1 + (L_u/V)s)
    H_v = σ_v·√(L_v/(πV)) · (1 + √3(L_v/V)s) / (1 + (L_v/V)s)²      (H_w: L_w, σ_w)

driven by white noise of spectral density π (the convention behind these gains: each component's
variance is then σ²), discretised with a zero-order hold on the noise at ``update`` rate.
V = max(airspeed, 1 m/s), since frozen turbulence breaks down in hover. Pure and seeded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.environment.noise import NormalStream

KNOT_MPS = 0.514444
FOOT_M = 0.3048
TURBULENCE_W20_KT = {"none": 0.0, "light": 15.0, "moderate": 30.0, "severe": 45.0}


@dataclass(frozen=True)
class WindParams:
    """Mean wind, turbulence level and an optional gust (PX4 gazebo wind plugin style window)."""

    speed_mps: float = 0.0
    from_deg: float = 0.0  # meteorological: the direction the wind blows from, 0 = north
    turbulence: str = "none"  # none | light | moderate | severe (W20 = 15/30/45 kt)
    gust_start_s: float | None = None
    gust_duration_s: float = 0.0
    gust_speed_mps: float = 0.0  # added along the mean direction during the window

    def __post_init__(self) -> None:
        if self.turbulence not in TURBULENCE_W20_KT:
            raise ValueError(f"turbulence must be one of {sorted(TURBULENCE_W20_KT)}, not {self.turbulence!r}")


def dryden_scales(altitude_m: float, w20_mps: float) -> tuple[float, float, float, float]:
    """MIL-F-8785C low-altitude (L_u = L_v, L_w, σ_u = σ_v, σ_w), metres and m/s; h clamped to ≥ 10 ft."""
    h_ft = max(10.0, min(1000.0, altitude_m / FOOT_M))
    base = 0.177 + 0.000823 * h_ft
    l_w_ft = h_ft
    l_uv_ft = h_ft / base**1.2
    sigma_w = 0.1 * w20_mps
    sigma_uv = sigma_w / base**0.4
    return l_uv_ft * FOOT_M, l_w_ft * FOOT_M, sigma_uv, sigma_w


class WindModel:
    """Inputs: ``update(t_s, dt_s, altitude_m, airspeed_mps)``; output ``wind_ned_mps``."""

    def __init__(self, params: WindParams, seed: int) -> None:
        self.params = params
        self._w20_mps = TURBULENCE_W20_KT[params.turbulence] * KNOT_MPS
        to_rad = math.radians(params.from_deg + 180.0)  # blowing towards
        self._dir = (math.cos(to_rad), math.sin(to_rad))
        self._mean = (params.speed_mps * self._dir[0], params.speed_mps * self._dir[1], 0.0)
        self._noise = [NormalStream(seed, f"wind.dryden.{axis}") for axis in "uvw"]
        self._u = 0.0
        self._v_state = [0.0, 0.0]
        self._w_state = [0.0, 0.0]
        self.turbulence_uvw_mps = (0.0, 0.0, 0.0)
        self.wind_ned_mps = self._mean

    def update(self, t_s: float, dt_s: float, altitude_m: float, airspeed_mps: float) -> tuple[float, float, float]:
        """Advance the turbulence filters by dt_s and return the wind (NED, m/s) to hold until the next call."""
        p = self.params
        if self._w20_mps > 0.0:
            l_uv, l_w, s_uv, s_w = dryden_scales(altitude_m, self._w20_mps)
            speed = max(1.0, airspeed_mps)
            self._u = _first_order(self._u, l_uv / speed, s_uv, dt_s, self._noise[0].next())
            v = _second_order(self._v_state, l_uv / speed, s_uv, dt_s, self._noise[1].next())
            w = _second_order(self._w_state, l_w / speed, s_w, dt_s, self._noise[2].next())
            self.turbulence_uvw_mps = (self._u, v, w)
        u, v, w = self.turbulence_uvw_mps
        along = u
        if p.gust_start_s is not None and p.gust_start_s <= t_s < p.gust_start_s + p.gust_duration_s:
            along += p.gust_speed_mps
        dx, dy = self._dir
        # v is to the right of the wind direction (NED: rotate (dx, dy) by +90°).
        self.wind_ned_mps = (self._mean[0] + along * dx - v * dy, self._mean[1] + along * dy + v * dx, w)
        return self.wind_ned_mps


def _first_order(x: float, tau_s: float, sigma: float, dt_s: float, n: float) -> float:
    """H_u (first order, time constant T = L/V) as its exact AR(1) equivalent with variance σ²."""
    a = math.exp(-dt_s / tau_s)
    return a * x + sigma * math.sqrt(1.0 - a * a) * n


def _second_order(state: list[float], tau_s: float, sigma: float, dt_s: float, n: float) -> float:
    """H_v = σ√(L/(πV))·(1 + √3·T s)/(1 + T s)² (T = L/V) under PSD-π noise; returns the output.

    Equivalently σ√T·G(s), G = (1 + √3·T s)/(1 + T s)², under unit-PSD noise: G's output variance
    is 1/T, so the output's is σ². State (x1, x2): x1' = x2, x2' = (u - x1 - 2T·x2)/T², output
    ∝ x1 + √3·T·x2. The noise sample n ~ N(0, 1) is held over the step as u = n/√dt (unit PSD).
    """
    x1, x2 = state
    lam = -1.0 / tau_s
    e = math.exp(lam * dt_s)
    # Φ = e^{λdt}(I + N·dt) with N = A - λI = [[1/T, 1], [-1/T², -1/T]].
    n11, n12, n21, n22 = 1.0 / tau_s, 1.0, -1.0 / tau_s**2, -1.0 / tau_s
    f11 = e * (1.0 + n11 * dt_s)
    f12 = e * n12 * dt_s
    f21 = e * n21 * dt_s
    f22 = e * (1.0 + n22 * dt_s)
    # Γ = ∫₀^dt e^{λs}(I + N s) ds · B with B = (0, 1/T²).
    i0 = (e - 1.0) / lam
    i1 = (e * (lam * dt_s - 1.0) + 1.0) / (lam * lam)
    b2 = 1.0 / tau_s**2
    g1 = n12 * i1 * b2
    g2 = (i0 + n22 * i1) * b2
    u = n / math.sqrt(dt_s)  # unit-PSD white noise held over the step
    x1, x2 = f11 * x1 + f12 * x2 + g1 * u, f21 * x1 + f22 * x2 + g2 * u
    state[0], state[1] = x1, x2
    return sigma * math.sqrt(tau_s) * (x1 + math.sqrt(3.0) * tau_s * x2)
