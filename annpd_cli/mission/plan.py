"""From validated phases to a time-parametrised reference r(t) and timed motor events.

The whole reference is precomputed as a sorted list of pieces, each a cubic polynomial per NED axis
in the time since the piece starts; :meth:`Plan.reference` finds its piece by bisection and evaluates
it with Horner's rule, allocating nothing but the returned :class:`Reference`.

Two kinds of reference (``[settings] reference``):

- ``"paper"``, as the authors' ``trajectory.cpp`` (docs/scenario.md, "The scenario"): every leg is
  flown at its constant speed from its first instant (the speed steps at each waypoint), and the
  velocity and acceleration feed-forward are zero. A trajectory phase is linear between its CSV rows.
- ``"smooth"``: every leg is a rest-to-rest jerk-limited profile (``profile.py``) with velocity and
  acceleration feed-forward, so the reference stops at each waypoint; a trajectory phase is a C¹
  Catmull-Rom spline through its rows (velocity continuous, zero at both ends; acceleration
  piecewise linear).

Decisions, both kinds: takeoff climbs vertically from the start position; land flies to its site at
the current altitude, then descends at ``descent_mps`` through ground level (home's altitude) on to
``LANDING_OVERSHOOT_M`` below it and holds there, so that the vehicle really touches down; the
flight loop detects the touchdown itself (EXTENDED_SYS_STATE). ``duration_s`` ends when the
reference reaches ground level. Before t = 0 the reference is the start position.

Validation: ``build_plan(..., validate=True)`` (what ``load_mission`` runs, from home on the ground)
rejects geometry the vehicle cannot fly, and a plan longer than ``schema.MAX_MISSION_DURATION_S``
or reaching beyond PX4's largest geofence (``schema.MAX_DISTANCE_M``, ``MAX_ALTITUDE_M``) where
the mission's own geofence sets no limit. The flight loop plans from wherever the vehicle really is
at t = 0 with ``validate=False``, which never raises: a flight must not abort at its first step over
a start a few centimetres off home. From any start, a trajectory's first row is pinned to where
its phase really starts (validation requires them to coincide within
``TRAJECTORY_START_TOLERANCE_M``), which absorbs the start's offset.
"""

from __future__ import annotations

import dataclasses
import math
from bisect import bisect_right
from collections.abc import Iterable
from dataclasses import dataclass

from annpd_cli.mission.autopilot import FlightLimits
from annpd_cli.mission.errors import MissionError, SourceMap
from annpd_cli.mission.model import (
    Dash,
    EventSpec,
    Geofence,
    Hover,
    Land,
    Mapping,
    Phase,
    SmoothLimits,
    Takeoff,
    Trajectory,
    Waypoints,
    phase_type,
)
from annpd_cli.mission.profile import jerk_limited_profile
from annpd_cli.mission.schema import MAX_ALTITUDE_M, MAX_DISTANCE_M, MAX_MISSION_DURATION_S
from annpd_cli.state import ZERO3, Reference, Vector3

# How far below ground level the landing reference goes before it holds: enough that the vehicle
# settles on the ground with a downward demand (PX4's land detector needs that), little enough
# that the position error at touchdown stays small.
LANDING_OVERSHOOT_M = 1.0
# How close a trajectory's first row must be to where its phase starts, when validating.
TRAJECTORY_START_TOLERANCE_M = 0.01
# Samples per piece for the path length (Simpson's rule) and the peak speed of each phase.
_SAMPLES_PER_PIECE = 32
# Legs shorter than this are skipped (no piece); positions are metres, so this is rounding noise.
_MIN_LEG_M = 1e-9

# A piece's coefficients: (c0, c1, c2, c3) per axis, flattened as
# (c0x, c0y, c0z, c1x, c1y, c1z, c2x, c2y, c2z, c3x, c3y, c3z); p(tau) = c0 + c1 tau + c2 tau² + c3 tau³.
Coefficients = tuple[float, float, float, float, float, float, float, float, float, float, float, float]


@dataclass(frozen=True)
class PlannedPhase:
    """One phase as planned: its mission-time span, path length and peak reference speeds (of the
    reference's motion, the "paper" kind's too, though it feeds none forward): along the path,
    horizontally, up and down (m/s)."""

    type: str
    index: int  # 1-based
    t_start_s: float
    t_end_s: float
    length_m: float
    peak_speed_mps: float
    peak_horizontal_mps: float = 0.0
    peak_climb_mps: float = 0.0
    peak_descent_mps: float = 0.0

    @property
    def duration_s(self) -> float:
        """``t_end_s - t_start_s``."""
        return self.t_end_s - self.t_start_s


@dataclass(frozen=True)
class MotorEvent:
    """A motor failing (``restore`` False) or coming back (True) at mission time ``t_s``;
    ``announced`` False: the built-in vehicle fails it itself, as ``kind`` (``model.FAILURE_KINDS``)."""

    motor: int  # 1-6, the paper's numbering
    restore: bool
    t_s: float
    announced: bool = True
    kind: str = "stop"


class Plan:
    """A mission planned from a start position: the reference, the phases and the events.

    Attributes: ``phases`` (list of :class:`PlannedPhase`, in order), ``events`` (list of
    :class:`MotorEvent`, sorted by time), ``duration_s`` (mission time at which the land phase's
    reference reaches ground level), ``landing_site_ned_m`` (the land phase's site at ground level;
    never None, since every mission ends in a land phase), ``reference_kind``.
    """

    __slots__ = (
        "_feed_forward",
        "_phase_starts_s",
        "_piece_starts_s",
        "_pieces",
        "_yaw_rad",
        "duration_s",
        "events",
        "landing_site_ned_m",
        "phases",
        "reference_kind",
    )

    def __init__(
        self,
        *,
        reference_kind: str,
        yaw_rad: float,
        piece_starts_s: list[float],
        pieces: list[Coefficients],
        phases: list[PlannedPhase],
        events: list[MotorEvent],
        duration_s: float,
        landing_site_ned_m: Vector3,
    ) -> None:
        self.reference_kind = reference_kind
        self.phases = phases
        self.events = events
        self.duration_s = duration_s
        self.landing_site_ned_m = landing_site_ned_m
        self._piece_starts_s = piece_starts_s
        self._pieces = pieces
        self._phase_starts_s = [phase.t_start_s for phase in phases]
        self._feed_forward = reference_kind == "smooth"
        self._yaw_rad = yaw_rad

    def reference(self, t_s: float) -> Reference:
        """The reference at mission time ``t_s`` (NED metres, m/s, m/s²; yaw in rad).

        Before 0 it is the start position; after the landing it holds below ground level.
        """
        t_s = max(t_s, 0.0)
        index = bisect_right(self._piece_starts_s, t_s) - 1
        tau = t_s - self._piece_starts_s[index]
        px, py, pz, vx, vy, vz, ax, ay, az, jx, jy, jz = self._pieces[index]
        position = (
            px + tau * (vx + tau * (ax + tau * jx)),
            py + tau * (vy + tau * (ay + tau * jy)),
            pz + tau * (vz + tau * (az + tau * jz)),
        )
        if not self._feed_forward:
            return Reference(position, ZERO3, ZERO3, self._yaw_rad)
        return Reference(
            position,
            (
                vx + tau * (2.0 * ax + 3.0 * tau * jx),
                vy + tau * (2.0 * ay + 3.0 * tau * jy),
                vz + tau * (2.0 * az + 3.0 * tau * jz),
            ),
            (2.0 * ax + 6.0 * tau * jx, 2.0 * ay + 6.0 * tau * jy, 2.0 * az + 6.0 * tau * jz),
            self._yaw_rad,
        )

    def phase_at(self, t_s: float) -> int:
        """The 1-based index of the phase flown at mission time ``t_s``; 1 before the start, the
        land phase after the end. At a boundary the later phase wins."""
        return max(1, bisect_right(self._phase_starts_s, t_s))


def build_plan(
    phases: tuple[Phase, ...],
    events: tuple[EventSpec, ...],
    start_position_ned_m: Vector3,
    *,
    reference_kind: str,
    smooth_limits: SmoothLimits,
    yaw_deg: float,
    geofence: Geofence,
    source: SourceMap,
    validate: bool,
    limits: FlightLimits | None = None,
) -> Plan:
    """Plan ``phases`` (ending in a land phase) from ``start_position_ned_m`` and resolve ``events``.

    With ``validate``, raises :class:`MissionError` for what only the geometry reveals: a leg
    faster than ``limits`` (the mission's declared speed limits; None: PX4's defaults), a point
    outside the geofence (PX4's largest where the mission sets none) or underground, a trajectory
    that does not start where its phase starts, a mission longer than ``MAX_MISSION_DURATION_S``,
    an event outside the mission or its phase, a motor failing twice or restored before failing.
    Without, never raises.
    """
    builder = _Builder(
        start_position_ned_m, reference_kind, smooth_limits, geofence, source, validate, limits or FlightLimits()
    )
    planned = []
    for phase in phases:
        t_start_s, first_piece = builder.t_s, len(builder.pieces)
        t_end_s = builder.add(phase)
        if validate and not t_end_s <= MAX_MISSION_DURATION_S:
            raise source.error(
                f"phase[{phase.index}]",
                f"the mission would last {t_end_s:.6g} s by the end of this phase; at most "
                f"{MAX_MISSION_DURATION_S:g} s",
            )
        planned.append(_planned(builder, phase_type(phase), phase.index, first_piece, t_start_s, t_end_s))
    builder.hold_forever()
    duration_s = planned[-1].t_end_s
    north_m, east_m, _ = builder.position
    return Plan(
        reference_kind=reference_kind,
        yaw_rad=math.remainder(math.radians(yaw_deg), math.tau),
        piece_starts_s=builder.piece_starts_s,
        pieces=builder.pieces,
        phases=planned,
        events=_resolve_events(events, planned, duration_s, source if validate else None),
        duration_s=duration_s,
        landing_site_ned_m=(north_m, east_m, 0.0),
    )


def _resolve_events(
    events: tuple[EventSpec, ...], phases: list[PlannedPhase], duration_s: float, source: SourceMap | None
) -> list[MotorEvent]:
    """Mission times of the events, sorted (stable); checked against the mission and each other
    when a ``source`` to blame is given."""
    timed: list[tuple[float, EventSpec]] = []
    for event in events:
        field = f"event[{event.index}]"
        if event.phase is None:
            assert event.at_s is not None  # EventSpec: exactly one of at_s and phase
            t_s = event.at_s
            if source is not None and t_s > duration_s:
                raise source.error(
                    f"{field}.at_s",
                    f"{t_s:g} s is after the landing (the mission reaches the ground at {duration_s:.2f} s)",
                )
        else:
            phase = phases[event.phase - 1]
            if source is not None and event.after_s > phase.duration_s:
                raise source.error(
                    f"{field}.after_s",
                    f"{event.after_s:g} s is after the end of "
                    f"phase {phase.index} ({phase.type}, {phase.duration_s:.2f} s long)",
                )
            t_s = phase.t_start_s + event.after_s
        timed.append((t_s, event))
    timed.sort(key=lambda item: item[0])
    if source is not None:
        failed_motors: set[int] = set()
        for t_s, event in timed:
            if event.restore and event.motor not in failed_motors:
                raise source.error(
                    f"event[{event.index}].motor",
                    f"motor {event.motor} is restored at {t_s:.2f} s but has not failed by then",
                )
            if not event.restore and event.motor in failed_motors:
                raise source.error(
                    f"event[{event.index}].motor", f"motor {event.motor} fails at {t_s:.2f} s but has already failed"
                )
            (failed_motors.discard if event.restore else failed_motors.add)(event.motor)
    return [
        MotorEvent(motor=event.motor, restore=event.restore, t_s=t_s, announced=event.announced, kind=event.kind)
        for t_s, event in timed
    ]


def response_plan(
    flown: Plan,
    t_s: float,
    start_ned_m: Vector3,
    site_ne_m: tuple[float, float] | None,
    *,
    altitude_m: float,
    speed_mps: float,
    hover_s: float,
    descent_mps: float,
    smooth_limits: SmoothLimits,
    limits: FlightLimits,
) -> Plan:
    """``flown`` up to mission time ``t_s``, then a landing from ``start_ned_m`` (where the vehicle is).

    With a ``site_ne_m`` (the divert): climb straight up to ``altitude_m`` above home (or hold the
    altitude when higher), fly there to above the site at ``speed_mps`` (phase ``divert``), hold
    ``hover_s``, land (descend at ``descent_mps``). Without (land where it is): hold ``hover_s``
    at ``start_ned_m``, land. The legs are of ``flown``'s reference kind; the climb is held to the
    vehicle's climb limit. The phases up to ``t_s`` are kept (the last one cut at ``t_s``), the
    motor events after ``t_s`` too. Never raises: the site and the altitude were validated with the
    mission; the straight path between two points inside the cylindrical geofence stays inside it.
    """
    builder = _Builder(
        start_ned_m, flown.reference_kind, smooth_limits, Geofence(), SourceMap("", {}), validate=False, limits=limits
    )
    kept = bisect_right(flown._piece_starts_s, t_s)
    builder.piece_starts_s = flown._piece_starts_s[:kept]
    builder.pieces = flown._pieces[:kept]
    builder.t_s = t_s
    phases = [
        dataclasses.replace(phase, t_end_s=min(phase.t_end_s, t_s)) for phase in flown.phases if phase.t_start_s < t_s
    ]
    if site_ne_m is not None:
        first = len(builder.pieces)
        north_m, east_m, down_m = start_ned_m
        cruise_z_m = min(down_m, -altitude_m)
        builder._leg((north_m, east_m, cruise_z_m), min(speed_mps, limits.climb_speed_mps), "")
        builder._leg((site_ne_m[0], site_ne_m[1], cruise_z_m), speed_mps, "")
        phases.append(_planned(builder, "divert", len(phases) + 1, first, t_s, builder.t_s))
    if hover_s > 0.0:
        first, hover_start_s = len(builder.pieces), builder.t_s
        builder._hold(hover_s)
        phases.append(_planned(builder, "hover", len(phases) + 1, first, hover_start_s, builder.t_s))
    first, land_start_s = len(builder.pieces), builder.t_s
    land = Land(len(phases) + 1, at_ne_m=None, speed_mps=speed_mps, descent_mps=descent_mps)
    land_end_s = builder.add(land)
    phases.append(_planned(builder, "land", land.index, first, land_start_s, land_end_s))
    builder.hold_forever()
    north_m, east_m, _ = builder.position
    return Plan(
        reference_kind=flown.reference_kind,
        yaw_rad=flown._yaw_rad,
        piece_starts_s=builder.piece_starts_s,
        pieces=builder.pieces,
        phases=phases,
        events=[event for event in flown.events if event.t_s > t_s],
        duration_s=land_end_s,
        landing_site_ned_m=(north_m, east_m, 0.0),
    )


def _planned(
    builder: _Builder, kind: str, index: int, first_piece: int, t_start_s: float, t_end_s: float
) -> PlannedPhase:
    """The phase of ``kind`` over [``t_start_s``, ``t_end_s``], whose pieces the builder appended
    from ``first_piece`` on: its length and peak speeds."""
    length_m, peaks = builder.length_and_peak_speeds(first_piece, t_start_s, t_end_s)
    return PlannedPhase(
        type=kind,
        index=index,
        t_start_s=t_start_s,
        t_end_s=t_end_s,
        length_m=length_m,
        peak_speed_mps=peaks[0],
        peak_horizontal_mps=peaks[1],
        peak_climb_mps=peaks[2],
        peak_descent_mps=peaks[3],
    )


class _Builder:
    """Appends the pieces of each phase in turn, tracking where and when the reference is."""

    def __init__(
        self,
        start_ned_m: Vector3,
        reference_kind: str,
        smooth_limits: SmoothLimits,
        geofence: Geofence,
        source: SourceMap,
        validate: bool,
        limits: FlightLimits,
    ) -> None:
        self.position: Vector3 = _vector(float(x) for x in start_ned_m)
        self._speed_limits = limits
        self.t_s = 0.0
        self.piece_starts_s: list[float] = []
        self.pieces: list[Coefficients] = []
        self._smooth = reference_kind == "smooth"
        self._limits = smooth_limits
        # What validation holds the points to: the mission's geofence, PX4's largest where it sets none.
        self._geofence = Geofence(
            radius_m=MAX_DISTANCE_M if geofence.radius_m is None else geofence.radius_m,
            max_altitude_m=MAX_ALTITUDE_M if geofence.max_altitude_m is None else geofence.max_altitude_m,
        )
        self._fence_text = _format_fence(self._geofence)
        if geofence.radius_m is None or geofence.max_altitude_m is None:
            self._fence_text += "; PX4's largest where [geofence] sets none"
        self._source = source
        self._validate = validate

    # -- phases -------------------------------------------------------------------------------

    def add(self, phase: Phase) -> float:
        """Append ``phase``'s pieces and return the mission time at which the phase ends."""
        field = f"phase[{phase.index}]"
        if isinstance(phase, Takeoff):
            north_m, east_m, _ = self.position
            top = (north_m, east_m, -phase.altitude_m)
            self._check_point(top, f"{field}.altitude_m", "the takeoff's top")
            self._leg(top, phase.speed_mps, f"{field}.speed_mps")
        elif isinstance(phase, Hover):
            self._hold(phase.duration_s)
        elif isinstance(phase, Dash):
            self._check_point(phase.to_ned_m, f"{field}.to", "the dash's end")
            self._leg(phase.to_ned_m, phase.speed_mps, f"{field}.speed_mps")
        elif isinstance(phase, Mapping):
            origin = self.position if phase.origin_ned_m is None else phase.origin_ned_m
            self._check_point(origin, f"{field}.origin", "the pattern's origin")
            self._leg(origin, phase.speed_mps, f"{field}.speed_mps")
            for number, corner in enumerate(_mapping_corners(phase, origin), start=1):
                self._check_point(corner, field, f"corner {number} of the pattern")
                self._leg(corner, phase.speed_mps, f"{field}.speed_mps")
        elif isinstance(phase, Waypoints):
            for number, point in enumerate(phase.points_ned_m, start=1):
                self._check_point(point, f"{field}.points[{number}]", f"waypoint {number}")
                self._leg(point, phase.speed_mps, f"{field}.speed_mps")
        elif isinstance(phase, Trajectory):
            self._trajectory(phase)
        else:
            return self._land(phase)
        return self.t_s

    def _land(self, phase: Land) -> float:
        field = f"phase[{phase.index}]"
        north_m, east_m, down_m = self.position
        if phase.at_ne_m is not None:
            north_m, east_m = phase.at_ne_m
        self._check_point((north_m, east_m, down_m), f"{field}.at", "the landing site")
        self._leg((north_m, east_m, down_m), phase.speed_mps, f"{field}.speed_mps")
        first_piece = len(self.pieces)
        self._leg((north_m, east_m, LANDING_OVERSHOOT_M), phase.descent_mps, f"{field}.descent_mps")
        return self._time_at_ground(first_piece)

    def _trajectory(self, phase: Trajectory) -> None:
        csv_path = str(phase.file)
        origin = ZERO3 if phase.absolute else self.position
        points = [_vector(o + d for o, d in zip(origin, point, strict=True)) for point in phase.points_ned_m]
        if self._validate:
            for point, line in zip(points, phase.csv_lines, strict=True):
                if not self._geofence.contains(point):
                    raise MissionError(
                        csv_path,
                        line,
                        "row",
                        f"{_format_ned(point)} is outside the geofence ({self._fence_text})",
                    )
                if point[2] >= 0.0:
                    raise MissionError(
                        csv_path, line, "altitude_m", f"{_format_ned(point)} is at or below ground level"
                    )
            gap_m = math.dist(points[0], self.position)
            if gap_m > TRAJECTORY_START_TOLERANCE_M:
                raise MissionError(
                    csv_path,
                    phase.csv_lines[0],
                    "row",
                    f"the trajectory starts {gap_m:.2f} m from where phase {phase.index} starts, "
                    f"{_format_ned(self.position)}; add a waypoints phase to get there",
                )
        points[0] = self.position
        times = phase.times_s
        count = len(points)
        if self._smooth:
            # Catmull-Rom tangents, zero at both ends so that the phase joins rest-to-rest legs.
            tangents = (
                [ZERO3]
                + [
                    _vector(
                        (b - a) / (times[i + 1] - times[i - 1])
                        for a, b in zip(points[i - 1], points[i + 1], strict=True)
                    )
                    for i in range(1, count - 1)
                ]
                + [ZERO3]
            )
        for i in range(count - 1):
            h = times[i + 1] - times[i]
            p0, p1 = points[i], points[i + 1]
            if self._smooth:
                m0, m1 = tangents[i], tangents[i + 1]
                c2 = _vector(
                    (3.0 * (b - a) / h - 2.0 * ma - mb) / h for a, b, ma, mb in zip(p0, p1, m0, m1, strict=True)
                )
                c3 = _vector(
                    (2.0 * (a - b) / h + ma + mb) / (h * h) for a, b, ma, mb in zip(p0, p1, m0, m1, strict=True)
                )
                self._append(h, (*p0, *m0, *c2, *c3))
            else:
                self._append(h, (*p0, *_vector((b - a) / h for a, b in zip(p0, p1, strict=True)), *ZERO3, *ZERO3))
        self.position = points[-1]

    # -- pieces ---------------------------------------------------------------------------------

    def _append(self, duration_s: float, coefficients: Coefficients) -> None:
        self.piece_starts_s.append(self.t_s)
        self.pieces.append(coefficients)
        self.t_s += duration_s

    def _hold(self, duration_s: float) -> None:
        self._append(duration_s, (*self.position, *ZERO3, *ZERO3, *ZERO3))

    def hold_forever(self) -> None:
        """Append the final piece, which holds the last position for all later times."""
        self.piece_starts_s.append(self.t_s)
        self.pieces.append((*self.position, *ZERO3, *ZERO3, *ZERO3))

    def _leg(self, to_ned_m: Vector3, speed_mps: float, speed_field: str) -> None:
        """A straight leg from the current position to ``to_ned_m`` at ``speed_mps`` along it."""
        start = self.position
        delta = _vector(b - a for a, b in zip(start, to_ned_m, strict=True))
        length_m = math.hypot(*delta)
        if length_m < _MIN_LEG_M:
            return
        if self._validate:
            self._check_speed(delta, length_m, speed_mps, speed_field)
        direction = _vector(d / length_m for d in delta)
        if self._smooth:
            for part in jerk_limited_profile(length_m, speed_mps, self._limits.accel_mps2, self._limits.jerk_mps3):
                self._append(
                    part.duration_s,
                    (
                        *_vector(s + u * part.s_m for s, u in zip(start, direction, strict=True)),
                        *_vector(u * part.speed_mps for u in direction),
                        *_vector(u * part.accel_mps2 / 2.0 for u in direction),
                        *_vector(u * part.jerk_mps3 / 6.0 for u in direction),
                    ),
                )
        else:
            self._append(length_m / speed_mps, (*start, *_vector(u * speed_mps for u in direction), *ZERO3, *ZERO3))
        self.position = _vector(float(x) for x in to_ned_m)

    # -- checks -----------------------------------------------------------------------------------

    def _check_speed(self, delta_ned_m: Vector3, length_m: float, speed_mps: float, field: str) -> None:
        horizontal_mps = speed_mps * math.hypot(delta_ned_m[0], delta_ned_m[1]) / length_m
        vertical_mps = speed_mps * delta_ned_m[2] / length_m  # positive down
        limits = self._speed_limits
        if horizontal_mps > limits.horizontal_speed_mps + 1e-9:
            raise self._source.error(
                field,
                f"this leg flies {horizontal_mps:.2f} m/s horizontally; the vehicle "
                f"flies at most {limits.horizontal_speed_mps:g} m/s ({limits.source('MPC_XY_VEL_MAX')})",
            )
        if -vertical_mps > limits.climb_speed_mps + 1e-9:
            raise self._source.error(
                field,
                f"this leg climbs at {-vertical_mps:.2f} m/s; the vehicle climbs at "
                f"most {limits.climb_speed_mps:g} m/s ({limits.source('MPC_Z_VEL_MAX_UP')})",
            )
        if vertical_mps > limits.descent_speed_mps + 1e-9:
            raise self._source.error(
                field,
                f"this leg descends at {vertical_mps:.2f} m/s; the vehicle descends "
                f"at most {limits.descent_speed_mps:g} m/s ({limits.source('MPC_Z_VEL_MAX_DN')})",
            )

    def _check_point(self, point_ned_m: Vector3, field: str, what: str) -> None:
        if not self._validate:
            return
        if point_ned_m[2] >= 0.0:
            raise self._source.error(field, f"{what}, {_format_ned(point_ned_m)}, is at or below ground level")
        if not self._geofence.contains(point_ned_m):
            raise self._source.error(
                field, f"{what}, {_format_ned(point_ned_m)}, is outside the geofence ({self._fence_text})"
            )

    # -- statistics -------------------------------------------------------------------------------

    def _velocity(self, index: int, tau: float) -> Vector3:
        _, _, _, vx, vy, vz, ax, ay, az, jx, jy, jz = self.pieces[index]
        return (
            vx + tau * (2.0 * ax + 3.0 * tau * jx),
            vy + tau * (2.0 * ay + 3.0 * tau * jy),
            vz + tau * (2.0 * az + 3.0 * tau * jz),
        )

    def length_and_peak_speeds(
        self, first_piece: int, t_start_s: float, t_end_s: float
    ) -> tuple[float, tuple[float, float, float, float]]:
        """Path length (m) and peak speeds (m/s: along the path, horizontal, up, down) of the
        reference over [t_start_s, t_end_s], from the pieces since ``first_piece``, each sampled at
        ``_SAMPLES_PER_PIECE + 1`` instants. The length is by composite Simpson's rule: exact for
        straight legs, whose speed is at most quadratic in time."""
        length_m = peak_mps = horizontal_mps = climb_mps = descent_mps = 0.0
        for index in range(first_piece, len(self.pieces)):
            piece_start_s = self.piece_starts_s[index]
            piece_end_s = self.piece_starts_s[index + 1] if index + 1 < len(self.pieces) else self.t_s
            low_s, high_s = max(piece_start_s, t_start_s), min(piece_end_s, t_end_s)
            if high_s <= low_s:
                continue
            step_s = (high_s - low_s) / _SAMPLES_PER_PIECE
            velocities = [
                self._velocity(index, low_s - piece_start_s + k * step_s) for k in range(_SAMPLES_PER_PIECE + 1)
            ]
            speeds = [math.hypot(*v) for v in velocities]
            odd, even = sum(speeds[1:-1:2]), sum(speeds[2:-1:2])
            length_m += step_s / 3.0 * (speeds[0] + 4.0 * odd + 2.0 * even + speeds[-1])
            peak_mps = max(peak_mps, max(speeds))
            horizontal_mps = max(horizontal_mps, max(math.hypot(v[0], v[1]) for v in velocities))
            climb_mps = max(climb_mps, max(-v[2] for v in velocities))
            descent_mps = max(descent_mps, max(v[2] for v in velocities))
        return length_m, (peak_mps, horizontal_mps, climb_mps, descent_mps)

    def _time_at_ground(self, first_piece: int) -> float:
        """Mission time at which the descent starting at ``first_piece`` reaches ground level."""
        for index in range(first_piece, len(self.pieces)):
            start_s = self.piece_starts_s[index]
            end_s = self.piece_starts_s[index + 1] if index + 1 < len(self.pieces) else self.t_s
            if self._down_m(index, end_s - start_s) >= 0.0:
                low, high = 0.0, end_s - start_s
                for _ in range(60):  # bisection to rounding: the descent is monotonic
                    middle = (low + high) / 2.0
                    low, high = (low, middle) if self._down_m(index, middle) >= 0.0 else (middle, high)
                return start_s + high
        return self.t_s

    def _down_m(self, index: int, tau: float) -> float:
        _, _, pz, _, _, vz, _, _, az, _, _, jz = self.pieces[index]
        return pz + tau * (vz + tau * (az + tau * jz))


def _mapping_corners(phase: Mapping, origin_ned_m: Vector3) -> list[Vector3]:
    """The 2*lanes - 1 corners of the lawnmower after its origin, in flying order."""
    heading_rad = math.radians(phase.heading_deg)
    along = (math.cos(heading_rad), math.sin(heading_rad))
    right = (-math.sin(heading_rad), math.cos(heading_rad))  # heading + 90°
    spacing_m = phase.width_m / (phase.lanes - 1)
    corners_ne = []
    for lane in range(phase.lanes):
        near = (origin_ned_m[0] + right[0] * lane * spacing_m, origin_ned_m[1] + right[1] * lane * spacing_m)
        far = (near[0] + along[0] * phase.length_m, near[1] + along[1] * phase.length_m)
        ends = [near, far] if lane % 2 == 0 else [far, near]
        corners_ne.extend(ends if lane else ends[1:])
    altitudes_m = phase.corner_altitudes_m
    if altitudes_m is None:
        altitudes_m = (-origin_ned_m[2],) * len(corners_ne)
    return [
        (north_m, east_m, -altitude_m) for (north_m, east_m), altitude_m in zip(corners_ne, altitudes_m, strict=True)
    ]


def _format_ned(point_ned_m: Vector3) -> str:
    """A NED point written as the mission file writes it: [north_m, east_m, altitude_m]."""
    return f"[{point_ned_m[0]:g}, {point_ned_m[1]:g}, {-point_ned_m[2] + 0.0:g}]"


def _format_fence(geofence: Geofence) -> str:
    parts = []
    if geofence.radius_m is not None:
        parts.append(f"radius {geofence.radius_m:g} m")
    if geofence.max_altitude_m is not None:
        parts.append(f"ceiling {geofence.max_altitude_m:g} m")
    return ", ".join(parts)


def _vector(components: Iterable[float]) -> Vector3:
    """The three components of a NED vector as a ``Vector3`` (ValueError for any other count)."""
    x, y, z = components
    return (x, y, z)
