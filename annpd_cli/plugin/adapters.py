"""A plug-in as the control step calls it: what annpd does around its ``update`` each step.

:class:`PluginController` is a :class:`~annpd_cli.control.PositionController` around the
controller a declaration built, and does for it what ANN-PD and PID_pos do inside their own loop
(``control/controllers.py``, ``_AccelerationController``):

1. the hover-thrust estimate (``control.hover_thrust``): updated from the estimate before the
   step and handed to the controller in ``context.hover_thrust`` (held within the thrust range,
   as the attitude mapping needs it), fed back with the thrust commanded after it unless that
   thrust was at a limit; logged in flight.csv's ``hover_thrust_est`` and ``hover_thrust_var``;
2. an ``"acceleration"`` output mapped to attitude and thrust by ANN-PD's mapping
   (``control.attitude.AccelerationToAttitude``) at that hover thrust;
3. the values of the controller's own log columns, taken after each step (``last_log_values``).

What a plug-in returns that annpd cannot send is a :class:`BadControllerOutput` naming it, which
the control step's guard treats as any other fault. Built-in controllers never come through here
(:func:`build` hands them to the control step as they are).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from annpd_cli.control import AccelerationToAttitude, PositionController, Setpoint
from annpd_cli.control.hover_thrust import HoverThrustEstimator
from annpd_cli.flight.control_step import BadControllerOutput
from annpd_cli.plugin.context import mapping_params
from annpd_cli.plugin.declaration import ControllerError, ControllerInfo
from annpd_cli.plugin.interface import AccelerationSetpoint, Context, finite3
from annpd_cli.state import Estimate, Reference


def build(info: ControllerInfo, context: Context, gains: Any) -> PositionController:
    """``info``'s controller for one flight (``info.factory(context, gains)``), as the control
    step calls it: behind :class:`PluginController` when annpd keeps its hover-thrust estimate,
    maps its acceleration or logs its columns; as it is otherwise (the built-in three).

    Raises:
        ControllerError: what the factory built is not a controller (no ``reset``, ``update``,
            or ``log_values`` for its columns). Anything the factory raises, as it is.
    """
    controller = info.factory(context, gains)
    methods = ("reset", "update", "log_values") if info.log_columns else ("reset", "update")
    for method in methods:
        if not callable(getattr(controller, method, None)):
            raise ControllerError(
                f"{info.name} ({info.source}): what it builds, a {type(controller).__name__}, has no {method}()"
            )
    own_hover_thrust = info.estimates_hover_thrust or info.output == "position"
    if own_hover_thrust and info.output != "acceleration" and not info.log_columns:
        return controller
    return PluginController(controller, info, context, gains)


class PluginController:
    """``controller`` (built by ``info``'s declaration for ``context``) with the hover-thrust
    estimate, the acceleration mapping and the log columns annpd keeps for it (module docstring)."""

    def __init__(self, controller: PositionController, info: ControllerInfo, context: Context, gains: Any) -> None:
        self._controller = controller
        self._view = context.hover_thrust
        self._start_hover_thrust = context.hover_thrust.value
        self._thrust_min = context.thrust_min
        self._thrust_max = context.thrust_max
        learns = info.output != "position" and not info.estimates_hover_thrust
        self._hover = HoverThrustEstimator(self._start_hover_thrust) if learns else None
        self._mapper = (
            AccelerationToAttitude(self._start_hover_thrust, mapping_params(context, gains))
            if info.output == "acceleration"
            else None
        )
        self._columns = info.log_columns
        self.last_log_values: tuple[float | None, ...] = (None,) * len(self._columns)

    def reset(self) -> None:
        """Reset the controller, and the estimate to the advertised hover thrust."""
        self._controller.reset()
        if self._hover is not None:
            self._hover.reset()
            self._view.value, self._view.variance = self._start_hover_thrust, None
        if self._mapper is not None:
            self._mapper.set_hover_thrust(self._start_hover_thrust)
        self.last_log_values = (None,) * len(self._columns)

    def update(self, t_s: float, reference: Reference, estimate: Estimate) -> Setpoint:
        """One step of the controller, with the estimate before and the feedback after it."""
        hover = self._hover
        if hover is not None:
            hover.update(estimate)
            self._view.value = min(max(hover.hover_thrust, 1.01 * self._thrust_min), self._thrust_max)
            self._view.variance = hover.variance
        output = self._controller.update(t_s, reference, estimate)
        setpoint = self._mapped(output) if self._mapper is not None else output
        if not isinstance(setpoint, Setpoint):
            raise BadControllerOutput(f"returned {type(setpoint).__name__}, not a Setpoint")
        thrust = setpoint.thrust
        if hover is not None and setpoint.kind == "attitude" and thrust is not None:
            at_limit = not self._thrust_min < thrust < self._thrust_max
            hover.set_commanded_thrust(None if at_limit else thrust, estimate.attitude_q_wxyz)
            if setpoint.hover_thrust is None:
                setpoint = replace(setpoint, hover_thrust=hover.hover_thrust, hover_thrust_var=hover.variance)
        if self._columns:
            self.last_log_values = self._log_values()
        return setpoint

    def _mapped(self, output: object) -> Setpoint:
        """An ``"acceleration"`` output as the attitude setpoint of ANN-PD's mapping."""
        if not isinstance(output, AccelerationSetpoint):
            raise BadControllerOutput(
                f"returned {type(output).__name__}; an 'acceleration' controller returns an AccelerationSetpoint"
            )
        a, yaw = output.acceleration_ned_mps2, output.yaw_rad
        if not (finite3(a) and math.isfinite(yaw)):
            raise BadControllerOutput(f"returned a non-finite acceleration {a} or yaw {yaw}")
        mapper = self._mapper
        assert mapper is not None  # an "acceleration" controller
        mapper.set_hover_thrust(self._view.value)
        q, thrust = mapper.compute(a[0], a[1], a[2], yaw)
        return Setpoint(kind="attitude", attitude_q_wxyz=q, thrust=thrust, yaw_rad=yaw, fault=output.fault)

    def _log_values(self) -> tuple[float | None, ...]:
        values: Sequence[Any] = self._controller.log_values()  # type: ignore[attr-defined]  # declared columns
        if len(values) != len(self._columns):
            raise BadControllerOutput(f"log_values() gave {len(values)} values for {len(self._columns)} log_columns")
        try:
            return tuple(None if value is None else float(value) for value in values)
        except (TypeError, ValueError):
            raise BadControllerOutput(f"log_values() gave {values!r}: numbers or None") from None
