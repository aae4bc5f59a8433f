"""The validated content of a mission file, already converted to local NED.

Mission files write positions as ``[north_m, east_m, altitude_m]`` (altitude up, relative to home);
everything here is NED (z down), converted once by the loader. Phase and event numbers are 1-based,
as in the file's field names and the flight log's ``phase`` column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from annpd_cli.state import Vector3

PHASE_TYPES = ("takeoff", "hover", "dash", "mapping", "waypoints", "trajectory", "land")
REFERENCE_KINDS = ("paper", "smooth")
TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")
# How the built-in vehicle fails a rotor unannounced (``python -m sim --failure ...,kind=K``): the
# motor stops though commanded, it loses its propeller, or its ESC dies (its telemetry stops).
FAILURE_KINDS = ("stop", "prop", "esc")
# What a flight does once it detects a failure ([failure] response).
RESPONSES = ("continue", "divert", "land")
# What a detection by the model-free detector alone does ([failure] model_free).
MODEL_FREE_ACTIONS = ("respond", "warn")


@dataclass(frozen=True)
class SmoothLimits:
    """Acceleration and jerk along each leg of the "smooth" reference; the defaults are PX4's for
    autonomous flight (``MPC_ACC_HOR``, ``MPC_JERK_AUTO`` in ``multicopter_autonomous_params.c``)."""

    accel_mps2: float = 3.0
    jerk_mps3: float = 4.0


@dataclass(frozen=True)
class VehicleConfig:
    """The ``[vehicle]`` table: honoured by the built-in vehicle, ignored (with a warning, by the
    caller) on a real autopilot. ``mass_kg`` None keeps the vehicle's own mass (2.206 kg);
    ``params`` are the PX4 parameters it boots with, (name, value) in file order."""

    seed: int = 1
    mass_kg: float | None = None
    wind_speed_mps: float = 0.0
    wind_from_deg: float = 0.0  # compass direction the wind blows from (meteorological)
    turbulence: str = "none"  # one of TURBULENCE_LEVELS (Dryden, MIL-F-8785C)
    params: tuple[tuple[str, float], ...] = ()
    esc_telemetry: bool = True  # DShot ESCs reporting rpm and current; False: PWM ESCs (PX4 SITL's SIH)


@dataclass(frozen=True)
class Geofence:
    """A cylinder around home: ``radius_m`` horizontally, ``max_altitude_m`` up; None = unlimited."""

    radius_m: float | None = None
    max_altitude_m: float | None = None

    def contains(self, position_ned_m: Vector3) -> bool:
        """True when the NED point (metres from home) is inside the fence (boundary included)."""
        north_m, east_m, down_m = position_ned_m
        if self.radius_m is not None and math.hypot(north_m, east_m) > self.radius_m:
            return False
        return self.max_altitude_m is None or -down_m <= self.max_altitude_m


@dataclass(frozen=True)
class Takeoff:
    """Climb vertically from where the vehicle is to ``altitude_m`` above home."""

    index: int
    altitude_m: float
    speed_mps: float


@dataclass(frozen=True)
class Hover:
    """Hold the position where the phase starts for ``duration_s``."""

    index: int
    duration_s: float


@dataclass(frozen=True)
class Dash:
    """Fly straight to ``to_ned_m`` at ``speed_mps`` (the paper's fast flight)."""

    index: int
    to_ned_m: Vector3
    speed_mps: float


@dataclass(frozen=True)
class Mapping:
    """A lawnmower (boustrophedon) over a ``length_m`` × ``width_m`` rectangle at ``speed_mps``.

    The first lane starts at ``origin_ned_m`` (None: where the phase starts; otherwise the phase
    first flies there) and runs ``length_m`` along ``heading_deg`` (compass, 0 = north); the
    ``lanes`` lanes are spread evenly over ``width_m`` to the right of that heading, flown
    alternately out and back. ``corner_altitudes_m`` (None: the origin's altitude throughout) gives
    the altitude of each of the 2*lanes - 1 corners after the origin, so the pattern may climb and
    sink as the authors' waypoint file does.
    """

    index: int
    origin_ned_m: Vector3 | None
    length_m: float
    width_m: float
    lanes: int
    heading_deg: float
    speed_mps: float
    corner_altitudes_m: tuple[float, ...] | None


@dataclass(frozen=True)
class Waypoints:
    """Fly straight through ``points_ned_m`` in order at ``speed_mps``."""

    index: int
    points_ned_m: tuple[Vector3, ...]
    speed_mps: float


@dataclass(frozen=True)
class Trajectory:
    """A time-stamped reference read from ``file`` (CSV ``t_s,north_m,east_m,altitude_m``).

    ``times_s`` starts at 0 and increases strictly. ``points_ned_m`` are NED positions when
    ``absolute``, else NED offsets from where the phase starts (so the first is zero).
    ``csv_lines`` is the CSV line of each row, for errors found when planning.
    """

    index: int
    file: Path
    absolute: bool
    times_s: tuple[float, ...]
    points_ned_m: tuple[Vector3, ...]
    csv_lines: tuple[int, ...]


@dataclass(frozen=True)
class Land:
    """Fly to ``at_ne_m`` (None: stay) at the current altitude at ``speed_mps``, then descend at
    ``descent_mps`` to ground level and on below it until the vehicle has touched down."""

    index: int
    at_ne_m: tuple[float, float] | None
    speed_mps: float
    descent_mps: float


Phase = Takeoff | Hover | Dash | Mapping | Waypoints | Trajectory | Land


@dataclass(frozen=True)
class EventSpec:
    """A ``[[event]]`` as written: a motor fails (or is restored) at mission time ``at_s``, or
    ``after_s`` after phase ``phase`` starts. Exactly one of ``at_s`` and ``phase`` is set.

    ``announced`` False: the built-in vehicle fails the rotor itself, as ``kind`` (one of
    ``FAILURE_KINDS``), unannounced to annpd; only a failure can be unannounced."""

    index: int
    motor: int  # 1-based: the paper's numbering on the built-in Y6 (docs/contracts.md §1), PX4's elsewhere
    restore: bool
    at_s: float | None
    phase: int | None
    after_s: float
    announced: bool = True
    kind: str = "stop"


@dataclass(frozen=True)
class FailureResponse:
    """The ``[failure]`` table: what the flight does once it detects a motor failure.

    ``response`` (one of ``RESPONSES``): fly the plan on, divert to the secure site (the land
    phase's site: climb to ``altitude_m``, or hold when higher; fly there at ``speed_mps``; hold
    ``hover_s``; land), or land where it is (hold ``hover_s``, land). ``model_free`` (one of
    ``MODEL_FREE_ACTIONS``): whether a detection by the model-free detector alone triggers it.
    ``altitude_m`` None: the plan's altitude where its land phase begins."""

    response: str = "continue"
    model_free: str = "respond"
    altitude_m: float | None = None
    speed_mps: float = 2.0
    hover_s: float = 3.0


def phase_type(phase: Phase) -> str:
    """The ``type`` string of a phase, as written in the mission file."""
    return type(phase).__name__.lower()
