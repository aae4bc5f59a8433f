"""The control step: the one place that calls the controller, the guard around it, and the setpoint each sample sends.

While the controller flies, its setpoint goes out as it is (SET_ATTITUDE_TARGET or
SET_POSITION_TARGET_LOCAL_NED); otherwise an idle setpoint does: before the mission the vehicle's
own position (PID_FCU) or level at zero thrust, after ground contact the thrust spooled down over
:data:`SPOOL_DOWN_S`, after touchdown zero thrust or hold where it is. Every sample gets one, so
the offboard stream never stops while annpd is in charge.

The guard, the same for every controller, built-in or not (docs/writing-a-controller.md, "When a
controller fails"):

- a step that raises, or returns what cannot be sent (not a Setpoint of the declared kind, a
  non-finite value, a thrust outside 0..1, a quaternion that is not a unit one) is a
  :class:`ControllerFault`: the controller is not called again, a safe setpoint goes out instead
  (level at the hover thrust, or hold where it is) and the flight loop commands AUTO.LAND;
- a step that has not returned after ``watchdog.HANG_AFTER_S`` is stopped (:class:`~annpd_cli.
  flight.watchdog.StepHung`) and counts as a fault that sends nothing more: the setpoints have
  stopped, and the vehicle's offboard-loss failsafe has taken over;
- a step slower than its budget, the control period at real time (1 / the mission's ``rate_hz``,
  wall time), is counted (:class:`StepTiming`), and the flight task reports it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Protocol, cast

from ..control import PositionController, Setpoint
from ..state import Estimate, Quaternion, Reference, Vector3
from .landing import LandingMonitor
from .watchdog import HANG_AFTER_S, StepHung, Watchdog

SPOOL_DOWN_S = 1.0  # mission seconds from ground contact to zero thrust (attitude controllers)
UNIT_QUATERNION_TOLERANCE = 1e-3  # |‖q‖ − 1| beyond this is no attitude (PX4 takes q as given)


class BadControllerOutput(Exception):
    """What a controller returned cannot be sent; the message says what (raised by the plug-in
    adapter, ``plugin.adapters``, for what only it can check)."""


@dataclass(frozen=True, slots=True)
class ControllerFault:
    """Why the guard stopped calling the controller: at ``step`` (1 = the first ``update`` after
    ``reset``), vehicle time ``t_s`` (s), because of ``reason`` (one line); ``hung``: the step
    never returned, so no setpoint was sent since."""

    step: int
    t_s: float
    reason: str
    hung: bool = False


@dataclass(slots=True)
class StepTiming:
    """The controller's steps against their budget, wall seconds: how many ran, how many took
    longer than ``budget_s``, the first and the slowest of those (step number, seconds)."""

    budget_s: float
    steps: int = 0
    over_budget: int = 0
    first_over_step: int = 0
    worst_s: float = 0.0
    worst_step: int = 0


class SetpointSender(Protocol):
    """Where setpoints go: the link's setpoint stream (:class:`annpd_cli.link.setpoints.Setpoints`)."""

    def send_attitude(self, time_boot_ms: int, q_wxyz: Quaternion, thrust: float) -> None: ...

    def send_position(
        self, time_boot_ms: int, position_ned_m: Vector3, velocity_ned_mps: Vector3 | None, yaw_rad: float
    ) -> None: ...


class ControlStep:
    """Setpoints for one flight, sent to ``setpoints``: ``setpoint_kind`` "attitude" or "position"
    (what the controller sends, and so what the idle setpoints are); ``budget_s``: the time a step
    may take at real time (wall seconds, the control period); ``hang_after_s``: when a step that has
    not returned counts as hung. ``fault`` is the guard's verdict (None while the controller
    flies), ``timing`` the steps against their budget."""

    def __init__(
        self,
        setpoints: SetpointSender,
        setpoint_kind: str,
        budget_s: float = math.inf,
        hang_after_s: float = HANG_AFTER_S,
    ) -> None:
        self._setpoints = setpoints
        self.setpoint_kind = setpoint_kind
        self.controller: PositionController | None = None
        self.fault: ControllerFault | None = None
        self.timing = StepTiming(budget_s)
        self._last_thrust = 0.0
        self._hover_thrust = 0.0
        self._last_good: Setpoint | None = None
        self._watchdog = Watchdog(hang_after_s)

    def start(self, controller: PositionController, hover_thrust: float) -> None:
        """Fly ``controller`` from this sample on (mission t = 0): reset, then updated every sample,
        the watchdog on; ``hover_thrust``: the vehicle's, for the safe setpoint before any other."""
        self.controller = controller
        self._hover_thrust = hover_thrust
        controller.reset()
        self._watchdog.start()

    def stop(self) -> None:
        """The flight is over: the watchdog off (idempotent)."""
        self._watchdog.stop()

    def update(self, t_vehicle_s: float, reference: Reference, estimate: Estimate) -> Setpoint | None:
        """The controller's setpoint for this sample (``t_vehicle_s``: the vehicle's clock, s), or,
        once it failed (``fault``), the safe one; None once it hung (nothing is to be sent)."""
        # Any, and the output an object: compiled, a call through the PositionController protocol
        # checks that the result is a Setpoint, and would turn what cannot be sent into a
        # TypeError; ``unsendable`` says what it is instead.
        controller: Any = self.controller
        assert controller is not None  # started before the mission's first sample
        if self.fault is not None:
            return None if self.fault.hung else self._safe(reference)
        timing, watchdog = self.timing, self._watchdog
        timing.steps += 1
        started_s = time.perf_counter()
        try:
            watchdog.started_s = started_s
            output: object = controller.update(t_vehicle_s, reference, estimate)
        except StepHung:
            reason = f"hung: its step had not returned after {watchdog.hang_after_s:g} s"
            self.fault = ControllerFault(timing.steps, t_vehicle_s, reason, hung=True)
            return None
        except BadControllerOutput as bad_output:
            return self._trip(str(bad_output), t_vehicle_s, reference)
        except Exception as exc:  # noqa: BLE001 - whatever a controller raises is its fault
            # A name of its own per except clause: mypyc types a name by its first binding, and
            # a RuntimeError bound to the BadControllerOutput's name is a TypeError when compiled.
            return self._trip(f"raised {type(exc).__name__}: {exc}", t_vehicle_s, reference)
        finally:
            # Between steps, Ctrl-C's KeyboardInterrupt included, the watchdog has nothing to stop;
            # its handler looks again when it runs, so a late signal finds this and does nothing.
            watchdog.started_s = -1.0
        elapsed_s = time.perf_counter() - started_s
        if elapsed_s > timing.budget_s:
            self._over_budget(elapsed_s)
        bad = unsendable(output, self.setpoint_kind)
        if bad is not None:
            return self._trip(bad, t_vehicle_s, reference)
        setpoint = cast(Setpoint, output)  # unsendable checked it is one
        self._last_good = setpoint
        return setpoint

    def _over_budget(self, elapsed_s: float) -> None:
        timing = self.timing
        timing.over_budget += 1
        if timing.over_budget == 1:
            timing.first_over_step = timing.steps
        if elapsed_s > timing.worst_s:
            timing.worst_s, timing.worst_step = elapsed_s, timing.steps

    def _trip(self, reason: str, t_vehicle_s: float, reference: Reference) -> Setpoint:
        """The controller failed at this step: remember why, and the safe setpoint."""
        self.fault = ControllerFault(self.timing.steps, t_vehicle_s, " ".join(reason.split()))
        return self._safe(reference)

    def _safe(self, reference: Reference) -> Setpoint:
        """What goes out after a fault until the autopilot lands the vehicle: level at the last
        hover thrust the controller used (the vehicle's before any), or hold where it is."""
        last = self._last_good
        yaw = last.yaw_rad if last is not None else reference.yaw_rad
        yaw = yaw if math.isfinite(yaw) else 0.0
        fault = self.fault.reason if self.fault is not None else None
        if self.setpoint_kind == "position":
            return Setpoint(kind="position", velocity_ned_mps=(0.0, 0.0, 0.0), yaw_rad=yaw, fault=fault)
        hover = last.hover_thrust if last is not None and last.hover_thrust is not None else self._hover_thrust
        return Setpoint(kind="attitude", attitude_q_wxyz=_level_q(yaw), thrust=hover, yaw_rad=yaw, fault=fault)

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

    def send_hold(self, time_boot_ms: int, estimate: Estimate, yaw_rad: float) -> None:
        """Once PX4 has taken over: hold where the vehicle is (a position setpoint, whatever the
        controller sends: PX4 flies none outside OFFBOARD, and this is the one that could do no
        harm if it ever did)."""
        self._setpoints.send_position(time_boot_ms, estimate.position_ned_m, None, yaw_rad)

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


def unsendable(setpoint: object, kind: str) -> str | None:
    """Why ``setpoint`` cannot be sent for a controller of setpoint ``kind``, or None."""
    if not isinstance(setpoint, Setpoint):
        return f"returned {type(setpoint).__name__}, not a Setpoint"
    if setpoint.kind != kind:
        return f"returned a {setpoint.kind!r} setpoint, not the {kind!r} one it declares"
    if not math.isfinite(setpoint.yaw_rad):
        return f"returned a non-finite yaw_rad ({setpoint.yaw_rad})"
    if kind == "position":
        for name, vector in (
            ("position_ned_m", setpoint.position_ned_m),
            ("velocity_ned_mps", setpoint.velocity_ned_mps),
        ):
            if vector is not None and not _finite3(vector):
                return f"returned a non-finite {name} {vector}"
        return None
    q, thrust = setpoint.attitude_q_wxyz, setpoint.thrust
    if q is None or thrust is None:
        return "returned an attitude setpoint without attitude_q_wxyz and thrust"
    if not math.isfinite(thrust):
        return f"returned a non-finite thrust ({thrust})"
    if not 0.0 <= thrust <= 1.0:
        return f"returned thrust {thrust:g}, outside 0..1"
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if not abs(norm - 1.0) <= UNIT_QUATERNION_TOLERANCE:
        return f"returned attitude_q_wxyz {q}, not a unit quaternion"
    return None


def _finite3(v: Vector3) -> bool:
    return math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])
