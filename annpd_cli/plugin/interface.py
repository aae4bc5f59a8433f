"""The controller interface, version 1: what a controller of one's own gets, returns and declares.

docs/writing-a-controller.md is its manual. In short, a controller is any class (or
object) that declares, as plain class attributes:

- ``annpd_interface = 1``: the version of this interface it is written for (``INTERFACE_VERSION``);
- ``name``: its id on the command line, in gains files and in logs (``[a-z][a-z0-9_]*``);
- ``output``: what it returns, one of ``OUTPUTS``;

and optionally ``label``, ``gains``, ``search_space``, ``log_columns``, ``paper_results``,
``compared_with``, ``color``, ``gains_are_px4_params`` and ``estimates_hover_thrust`` (each below,
and in ``declaration.ControllerInfo``). Called with ``(context, gains)`` it builds the controller,
a :class:`~annpd_cli.control.PositionController`: ``reset()`` once at mission t = 0, then
``update(t_s, reference, estimate)`` once per state sample, and ``log_values()`` after each
update when it declares ``log_columns``. It is a protocol, not a base class: nothing is inherited
(the built-in controllers are compiled with mypyc, and interpreted code cannot subclass them), and
the built-in three are declared the same way (``builtin.py``).

Frames and units as everywhere in annpd: local NED (x north, y east, z down; m, m/s, m/s²), body
FRD, quaternions (w, x, y, z) rotating NED into FRD, ``t_s`` the vehicle's clock in seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

from annpd_cli.control.controllers import PositionController, Setpoint
from annpd_cli.state import Estimate, Reference, Vector3

if TYPE_CHECKING:
    from pathlib import Path

    from annpd_cli.flight.limits import VehicleLimits

INTERFACE_VERSION = 1
"""The version of this interface; a controller declares the one it is written for (``annpd_interface``)."""

SUPPORTED_VERSIONS: tuple[int, ...] = (1,)
"""The interface versions this annpd flies."""

OUTPUTS: tuple[str, ...] = ("attitude", "acceleration", "position")
"""What ``update`` returns, by the declared ``output``:

- ``"attitude"``: a :class:`Setpoint` of kind "attitude" (``attitude_q_wxyz``, ``thrust`` 0..1,
  ``yaw_rad``), sent as SET_ATTITUDE_TARGET;
- ``"acceleration"``: an :class:`AccelerationSetpoint`, which annpd maps to attitude and thrust
  with ANN-PD's mapping (``control.attitude.AccelerationToAttitude``) and its hover-thrust estimate;
- ``"position"``: a :class:`Setpoint` of kind "position" (``position_ned_m``, optional
  ``velocity_ned_mps`` feed-forward, ``yaw_rad``) for the autopilot's own position loop, sent as
  SET_POSITION_TARGET_LOCAL_NED, as PID_FCU does.
"""


class AccelerationSetpoint(NamedTuple):
    """What an ``"acceleration"`` controller returns: the acceleration the vehicle should have,
    local NED in m/s² without gravity (annpd adds it: a hover is (0, 0, 0)), and the yaw to hold
    (rad). ``fault``: None, or why this is a held output (logged in flight.csv's ``fault``).
    (A named tuple: one per step, as cheap to make as a tuple.)"""

    acceleration_ned_mps2: Vector3
    yaw_rad: float = 0.0
    fault: str | None = None


class HoverThrust:
    """The hover thrust a controller can use this step: ``value`` (normalised collective thrust
    that holds 1 g) and ``variance`` (normalised², None when it is not estimated).

    For ``"attitude"`` and ``"acceleration"`` controllers annpd learns it in flight with ANN-PD's
    estimator (``control.hover_thrust``: from the advertised MPC_THR_HOVER, fed back with the
    thrust commanded) and updates these fields before every ``update``; it is logged in
    flight.csv's ``hover_thrust_est``. A controller that declares ``estimates_hover_thrust``, or
    sends position setpoints, keeps the advertised value here.
    """

    __slots__ = ("value", "variance")

    def __init__(self, value: float, variance: float | None = None) -> None:
        self.value = value
        self.variance = variance


@dataclass(frozen=True)
class Context:
    """What a controller is built with, once the vehicle's parameters are read (before arming).

    Attributes:
        vehicle: the vehicle's limits as read at connect
            (:class:`~annpd_cli.flight.limits.VehicleLimits`: MPC_THR_HOVER, MPC_THR_MIN/MAX,
            MPC_TILTMAX_AIR in degrees, MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_UP/DN, the motor count).
        rate_hz: the state samples per second (the mission's ``rate_hz``): one ``update`` each.
        seed: the flight's seed, for a controller's own random state.
        hover_thrust: the hover-thrust estimate, updated before each step (:class:`HoverThrust`).
        tilt_max_rad, thrust_min, thrust_max: the limits annpd's attitude mapping keeps to: the
            vehicle's, or tighter where the gains' ``attitude`` table says so.
        log_dir: the flight's log folder, for a file of the controller's own (None in tests).
    """

    vehicle: VehicleLimits
    rate_hz: float
    seed: int
    hover_thrust: HoverThrust
    tilt_max_rad: float
    thrust_min: float
    thrust_max: float
    log_dir: Path | None = None


class ControllerClass(Protocol):
    """What annpd reads of a declared controller (a class, usually; see the module docstring).
    Only ``annpd_interface``, ``name`` and ``output`` are required; the rest have defaults."""

    annpd_interface: int
    name: str
    output: str

    def __call__(self, context: Context, gains: Any) -> PositionController: ...


class LogsValues(Protocol):
    """A controller that declares ``log_columns``: one value per column after each ``update``."""

    def log_values(self) -> Sequence[float | None]: ...


Factory = Callable[[Context, Any], PositionController]
"""Builds a controller from its context and gains: the declared object called."""


def finite3(values: Vector3) -> bool:
    """True if the three components are finite."""
    isf = math.isfinite
    return isf(values[0]) and isf(values[1]) and isf(values[2])


__all__ = [
    "INTERFACE_VERSION",
    "OUTPUTS",
    "SUPPORTED_VERSIONS",
    "AccelerationSetpoint",
    "Context",
    "ControllerClass",
    "Estimate",
    "Factory",
    "HoverThrust",
    "LogsValues",
    "PositionController",
    "Reference",
    "Setpoint",
    "finite3",
]
