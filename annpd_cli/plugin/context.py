"""A controller's context for one flight, from the vehicle's limits read at connect. Pure, no I/O.

The limits a controller flies within are the vehicle's; gains with an ``attitude`` table (an
:class:`~annpd_cli.control.AttitudeParams` field, as ANN-PD's and PID_pos') may ask for tighter
ones, never for more (``flight.limits.attitude_limits``: the smaller tilt, the overlap of the
thrust ranges), and the gains handed to the controller carry the limits it gets. The same holds for
every controller, built-in or not.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from annpd_cli.control import AttitudeParams
from annpd_cli.flight.limits import VehicleLimits, attitude_limits, hover_thrust_within
from annpd_cli.plugin.declaration import ControllerInfo
from annpd_cli.plugin.interface import Context, HoverThrust

ATTITUDE_FIELD = "attitude"
"""The gains field that holds the attitude mapping's limits and mode, when a controller has one."""


def gains_attitude(gains: Any) -> AttitudeParams | None:
    """The gains' ``attitude`` table, when they have one."""
    value = getattr(gains, ATTITUDE_FIELD, None)
    return value if isinstance(value, AttitudeParams) else None


def vehicle_warnings(gains: Any, vehicle: VehicleLimits) -> list[str]:
    """Where the gains' attitude limits and the vehicle's differ, one line each (none without an
    ``attitude`` table).

    Raises:
        ValueError: the two thrust ranges do not overlap (nothing can be flown).
    """
    attitude = gains_attitude(gains)
    return [] if attitude is None else attitude_limits(attitude, vehicle)[1]


def make_context(
    info: ControllerInfo, gains: Any, vehicle: VehicleLimits, rate_hz: float, seed: int, log_dir: Path | None
) -> tuple[Context, Any]:
    """The context of ``info``'s controller on ``vehicle`` and its gains held to the vehicle's
    limits (module docstring); the hover thrust starts at the advertised MPC_THR_HOVER, within
    the thrust range for the attitude setpoints.

    Raises:
        ValueError: the gains' thrust range and the vehicle's do not overlap.
    """
    attitude = gains_attitude(gains)
    if attitude is not None:
        attitude, _ = attitude_limits(attitude, vehicle)
        gains = dataclasses.replace(gains, **{ATTITUDE_FIELD: attitude})
    else:
        attitude = AttitudeParams(
            tilt_max_rad=math.radians(vehicle.tilt_max_deg),
            thrust_min=vehicle.thrust_min,
            thrust_max=vehicle.thrust_max,
        )
    hover = vehicle.hover_thrust if info.output == "position" else hover_thrust_within(vehicle, attitude)
    context = Context(
        vehicle=vehicle,
        rate_hz=rate_hz,
        seed=seed,
        hover_thrust=HoverThrust(hover),
        tilt_max_rad=attitude.tilt_max_rad,
        thrust_min=attitude.thrust_min,
        thrust_max=attitude.thrust_max,
        log_dir=log_dir,
    )
    return context, gains


def mapping_params(context: Context, gains: Any) -> AttitudeParams:
    """The attitude mapping of an ``"acceleration"`` controller: its gains' ``attitude`` table
    (held to the vehicle by :func:`make_context`), else ANN-PD's mapping within the context's limits."""
    attitude = gains_attitude(gains)
    if attitude is not None:
        return attitude
    return AttitudeParams(
        tilt_max_rad=context.tilt_max_rad, thrust_min=context.thrust_min, thrust_max=context.thrust_max
    )
