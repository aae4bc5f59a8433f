"""The control step: the one place that calls the controller, and the setpoint each sample sends.

While the controller flies, its setpoint goes out as it is (SET_ATTITUDE_TARGET or
SET_POSITION_TARGET_LOCAL_NED); otherwise an idle setpoint does: before the mission the vehicle's
own position (PID_FCU) or level at zero thrust, after ground contact the thrust spooled down over
:data:`SPOOL_DOWN_S`, after touchdown zero thrust or hold where it is. Every sample gets one, so
the offboard stream never stops while annpd is in charge.

Whatever should guard the controller (one that raises, returns NaN or takes too long) or shape its
output (saturation) belongs in :meth:`ControlStep.update` and :meth:`ControlStep.send`: nothing
else calls the controller or sends a setpoint.
"""

from __future__ import annotations

import math
from typing import Protocol

from ..control import PositionController, Setpoint
from ..state import Estimate, Quaternion, Reference, Vector3
from .landing import LandingMonitor

SPOOL_DOWN_S = 1.0  # mission seconds from ground contact to zero thrust (attitude controllers)


class SetpointSender(Protocol):
    """Where setpoints go: the link's setpoint stream (:class:`annpd_cli.link.setpoints.Setpoints`)."""

    def send_attitude(self, time_boot_ms: int, q_wxyz: Quaternion, thrust: float) -> None: ...

    def send_position(
        self, time_boot_ms: int, position_ned_m: Vector3, velocity_ned_mps: Vector3 | None, yaw_rad: float
    ) -> None: ...


class ControlStep:
    """Setpoints for one flight, sent to ``setpoints``: ``setpoint_kind`` "attitude" or "position"
    (what the controller sends, and so what the idle setpoints are)."""

    def __init__(self, setpoints: SetpointSender, setpoint_kind: str) -> None:
        self._setpoints = setpoints
        self.setpoint_kind = setpoint_kind
        self.controller: PositionController | None = None
        self._last_thrust = 0.0

    def start(self, controller: PositionController) -> None:
        """Fly ``controller`` from this sample on (mission t = 0): reset, then updated every sample."""
        self.controller = controller
        controller.reset()

    def update(self, t_vehicle_s: float, reference: Reference, estimate: Estimate) -> Setpoint:
        """The controller's setpoint for this sample (``t_vehicle_s``: the vehicle's clock, s)."""
        assert self.controller is not None  # started before the mission's first sample
        return self.controller.update(t_vehicle_s, reference, estimate)

    def send(self, time_boot_ms: int, setpoint: Setpoint, estimate: Estimate) -> None:
        """Send the controller's ``setpoint``, stamped with the sample's ``time_boot_ms``."""
        if setpoint.kind == "attitude":
            assert setpoint.attitude_q_wxyz is not None and setpoint.thrust is not None  # what "attitude" means
            self._setpoints.send_attitude(time_boot_ms, setpoint.attitude_q_wxyz, setpoint.thrust)
        else:
            # No position (a fault before any valid reference) means "stop where you are".
            position = setpoint.position_ned_m if setpoint.position_ned_m is not None else estimate.position_ned_m
            self._setpoints.send_position(time_boot_ms, position, setpoint.velocity_ned_mps, setpoint.yaw_rad)
        if setpoint.thrust is not None:
            self._last_thrust = setpoint.thrust  # where the spool-down after ground contact starts

    def send_idle(
        self, time_boot_ms: int, t_s: float, estimate: Estimate, reference: Reference, landing: LandingMonitor
    ) -> None:
        """Not flying: before the mission (``reference`` is then where the vehicle is), or after
        ground contact or touchdown (``landing`` says which), at mission time ``t_s``."""
        if self.setpoint_kind == "position":
            target = estimate.position_ned_m if landing.touched_down else reference.position_ned_m
            self._setpoints.send_position(time_boot_ms, target, None, reference.yaw_rad)
            return
        thrust = 0.0
        if landing.ground_contact and not landing.touched_down:
            thrust = self._last_thrust * max(0.0, 1.0 - (t_s - landing.ground_contact_t_s) / SPOOL_DOWN_S)
        self._setpoints.send_attitude(time_boot_ms, _level_q(reference.yaw_rad), thrust)


def _level_q(yaw_rad: float) -> Quaternion:
    half = 0.5 * yaw_rad
    return (math.cos(half), 0.0, 0.0, math.sin(half))
