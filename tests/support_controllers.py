"""Controllers of one's own for the tests, loaded from this file as a user would
(``--controller tests/support_controllers.py:NAME``): a PD that flies, and PDs that fail.

``Pd`` flies through the ``"acceleration"`` output (annpd maps it with ANN-PD's mapping and its
hover-thrust estimate); ``AttitudePd`` computes its own attitude and thrust (the ``"attitude"``
output) from the context's limits and hover thrust. Each faulty one flies as they do until its
step ``FAULT_STEP`` (counted from 1 after ``reset``), then fails in its own way.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import ClassVar

from annpd_cli.control import AccelerationToAttitude, AttitudeParams
from annpd_cli.plugin import INTERFACE_VERSION, AccelerationSetpoint, Setpoint

FAULT_STEP = 100  # 2 s into the mission at 50 Hz


@dataclass(frozen=True)
class PdGains:
    """A PD per axis pair, (m/s²)/m and (m/s²)/(m/s)."""

    kp_per_s2: float = 4.0
    kd_per_s: float = 3.0


class Pd:
    """A PD with the reference's acceleration as feed-forward: the acceleration annpd maps."""

    annpd_interface = INTERFACE_VERSION
    name = "test_pd"
    output = "acceleration"
    gains = PdGains
    search_space: ClassVar = {"kp_per_s2": {"low": 2.0, "high": 8.0}}

    def __init__(self, context, gains: PdGains) -> None:
        self.context, self.g, self.steps = context, gains, 0

    def reset(self) -> None:
        self.steps = 0

    def acceleration(self, reference, estimate) -> tuple[float, float, float]:
        g, p, v = self.g, estimate.position_ned_m, estimate.velocity_ned_mps
        return tuple(
            g.kp_per_s2 * (r - x) + g.kd_per_s * (rv - xv) + ra
            for r, x, rv, xv, ra in zip(
                reference.position_ned_m,
                p,
                reference.velocity_ned_mps,
                v,
                reference.acceleration_ned_mps2,
                strict=True,
            )
        )

    def update(self, t_s, reference, estimate):
        self.steps += 1
        return AccelerationSetpoint(self.acceleration(reference, estimate), reference.yaw_rad)


class RaisesAtStep(Pd):
    name = "test_raises"

    def update(self, t_s, reference, estimate):
        setpoint = super().update(t_s, reference, estimate)
        if self.steps == FAULT_STEP:
            raise RuntimeError(f"boom at step {self.steps}")
        return setpoint


class AttitudePd(Pd):
    """The same PD, mapped by the controller itself: an ``"attitude"`` controller."""

    name = "test_attitude_pd"
    output = "attitude"

    def __init__(self, context, gains: PdGains) -> None:
        super().__init__(context, gains)
        limits = AttitudeParams(context.tilt_max_rad, context.thrust_min, context.thrust_max)
        self.mapper = AccelerationToAttitude(context.hover_thrust.value, limits)

    def update(self, t_s, reference, estimate):
        self.steps += 1
        self.mapper.set_hover_thrust(self.context.hover_thrust.value)
        q, thrust = self.mapper.compute(*self.acceleration(reference, estimate), reference.yaw_rad)
        return Setpoint(kind="attitude", attitude_q_wxyz=q, thrust=thrust, yaw_rad=reference.yaw_rad)


class NanAtStep(AttitudePd):
    name = "test_nan"

    def update(self, t_s, reference, estimate):
        setpoint = super().update(t_s, reference, estimate)
        if self.steps >= FAULT_STEP:
            return Setpoint(kind="attitude", attitude_q_wxyz=setpoint.attitude_q_wxyz, thrust=math.nan)
        return setpoint


class HangsAtStep(Pd):
    name = "test_hangs"
    hang_step = 50  # 1 s into the mission, climbing

    def update(self, t_s, reference, estimate):
        setpoint = super().update(t_s, reference, estimate)
        if self.steps == self.hang_step:
            time.sleep(3600.0)
        return setpoint


class SlowSteps(Pd):
    """Every 20th step takes 30 ms, longer than the 20 ms budget at 50 Hz."""

    name = "test_slow"

    def update(self, t_s, reference, estimate):
        setpoint = super().update(t_s, reference, estimate)
        if self.steps % 20 == 0:
            time.sleep(0.03)
        return setpoint


class Logs(Pd):
    """Logs the acceleration it asks for in columns of its own."""

    name = "test_logs"
    log_columns = ("test_ax", "test_az")

    def update(self, t_s, reference, estimate):
        setpoint = super().update(t_s, reference, estimate)
        self.last = setpoint.acceleration_ned_mps2
        return setpoint

    def log_values(self):
        return (self.last[0], self.last[2])


class Annpd(Pd):
    """Claims a built-in controller's name."""

    name = "annpd"


class OtherVersion(Pd):
    name = "test_future"
    annpd_interface = 99
