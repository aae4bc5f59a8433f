"""Reading and validating a mission file (TOML; every key in ``schema.py``, documented in missions/README.md).

Everything is checked before anything flies, and every error names the file, the line and the
dotted field (``phase[2].speed_mps``; phases, events and array elements are numbered from 1):
TOML syntax (tomllib's own line), unknown keys, missing keys, wrong types and out-of-range values
(each key as its :class:`~annpd_cli.mission.schema.Key` says: this module reads every key through
the schema and nowhere else), the bounds on every count and size (``schema.MAX_*``), speeds the
vehicle cannot fly (the PX4 limits the mission declares in ``[autopilot] params``, else PX4's
defaults: :class:`~annpd_cli.mission.autopilot.FlightLimits`), PX4 parameters of the wrong form
or type (``autopilot.check_param``), points outside
the geofence, above its ceiling or underground, a missing trajectory CSV or bad CSV rows (the CSV's
own file and line), events pointing at phases that do not exist or outside the flight.

Structural rules (decisions): the first phase is a takeoff (the vehicle starts on the ground) and
the last a land (the flight loop ends at touchdown); neither appears anywhere else. Mission time 0
is when offboard control begins. The geometric checks run on a plan from home on the ground;
``Mission.plan`` from the real start does not repeat them (see ``plan.py``).
"""

from __future__ import annotations

import difflib
import math
import os
import re
from collections.abc import Callable
from collections.abc import Mapping as MappingType
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from annpd_cli.files import parse_toml, read_file_at_most
from annpd_cli.mission.autopilot import FlightLimits, check_param
from annpd_cli.mission.errors import MissionError, SourceMap
from annpd_cli.mission.locate import locate_lines
from annpd_cli.mission.model import (
    Dash,
    EventSpec,
    FailureResponse,
    Geofence,
    Hover,
    Land,
    Mapping,
    Phase,
    SmoothLimits,
    Takeoff,
    Trajectory,
    VehicleConfig,
    Waypoints,
)
from annpd_cli.mission.plan import Plan, build_plan
from annpd_cli.mission.schema import (
    EVENT_KEYS,
    MAX_MISSION_FILE_BYTES,
    MAX_NAME_CHARS,
    MAX_POINTS,
    MAX_TRAJECTORY_FILE_BYTES,
    MAX_TRAJECTORY_ROWS,
    MIN_ROW_STEP_S,
    MISSION_KEYS,
    PHASE_KEYS,
    PHASE_TYPE_KEY,
    REQUIRED,
    Key,
    find_key,
    key_names,
)
from annpd_cli.state import ZERO3, Vector3

TRAJECTORY_COLUMNS = ("t_s", "north_m", "east_m", "altitude_m")
_NAME_PATTERN = re.compile(rf"[A-Za-z0-9_.-]{{1,{MAX_NAME_CHARS}}}")
_POINT_NAMES = ("north_m", "east_m", "altitude_m")


@dataclass(frozen=True)
class Mission:
    """A validated mission. Positions are local NED (converted from the file's altitude-up form).

    ``rate_hz`` is the control rate (LOCAL_POSITION_NED is requested at it); ``reference_kind`` is
    "paper" or "smooth" (see ``plan.py``); ``yaw_deg`` the constant yaw reference (compass).
    ``autopilot_params`` are the PX4 parameters the mission needs of any autopilot, (name, value)
    in file order (``[autopilot] params``); ``limits`` the speeds its legs were held to;
    ``failure`` what the flight does once it detects a motor failure (``[failure]``).
    """

    path: Path
    name: str
    rate_hz: float
    reference_kind: str
    yaw_deg: float
    smooth_limits: SmoothLimits
    vehicle: VehicleConfig
    geofence: Geofence
    phases: tuple[Phase, ...]
    events: tuple[EventSpec, ...]
    source: SourceMap = field(repr=False)
    autopilot_params: tuple[tuple[str, float], ...] = ()
    limits: FlightLimits = field(default_factory=FlightLimits)
    failure: FailureResponse = field(default_factory=FailureResponse)

    def vehicle_args(self, seed_override: int | None = None) -> list[str]:
        """Arguments for ``python -m sim`` (docs/contracts.md §2) from ``[vehicle]`` and the
        unannounced failures (each ``after_arm_s`` its mission time: mission t = 0 comes a sample or
        two after arming); the seed is ``seed_override`` when given (``annpd fly --seed``)."""
        vehicle = self.vehicle
        args = [
            "--seed",
            str(vehicle.seed if seed_override is None else seed_override),
            "--wind-mps",
            repr(vehicle.wind_speed_mps),
            "--wind-from-deg",
            repr(vehicle.wind_from_deg),
            "--turbulence",
            vehicle.turbulence,
        ]
        if vehicle.mass_kg is not None:
            args += ["--mass-kg", repr(vehicle.mass_kg)]
        for name, value in vehicle.params:
            args += ["--param", f"{name}={value!r}"]
        if not vehicle.esc_telemetry:
            args.append("--no-esc-telemetry")
        for event in self.plan(ZERO3).events:
            if not event.announced:
                args += ["--failure", f"motor={event.motor},kind={event.kind},after_arm_s={event.t_s!r}"]
        return args

    def unannounced_events(self) -> list[EventSpec]:
        """The events the built-in vehicle makes happen itself (``announced = false``)."""
        return [event for event in self.events if not event.announced]

    def plan(self, start_position_ned_m: Vector3) -> Plan:
        """Plan the mission from where the vehicle is at mission t = 0 (NED metres from home).

        Never raises: the mission was validated when it loaded, from home on the ground; whether
        the real start is fit to fly from (e.g. inside the geofence) is the flight loop's check.
        """
        return self._plan(start_position_ned_m, validate=False)

    def _plan(self, start_position_ned_m: Vector3, validate: bool) -> Plan:
        return build_plan(
            self.phases,
            self.events,
            start_position_ned_m,
            reference_kind=self.reference_kind,
            smooth_limits=self.smooth_limits,
            yaw_deg=self.yaw_deg,
            geofence=self.geofence,
            source=self.source,
            validate=validate,
            limits=self.limits,
        )


def load_mission(path: str | os.PathLike[str]) -> Mission:
    """Read, parse and validate the mission file at ``path``; raises :class:`MissionError`."""
    path_text = os.fspath(path)
    mission_path = Path(path_text)
    try:
        data = read_file_at_most(path_text, MAX_MISSION_FILE_BYTES)
    except FileNotFoundError:
        raise MissionError(path_text, None, "file", "no such file") from None
    except OSError as error:
        raise MissionError(path_text, None, "file", error.strerror or str(error)) from None
    except ValueError as error:  # a NUL in the path
        raise MissionError(path_text, None, "file", str(error)) from None
    if data is None:
        raise MissionError(
            path_text, None, "file", f"larger than {MAX_MISSION_FILE_BYTES >> 20} MiB; a mission is a few KiB of TOML"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise MissionError(path_text, line, "file", f"not UTF-8 text ({error.reason})") from None
    document = parse_toml(text, path_text, MissionError)
    source = SourceMap(path_text, locate_lines(text))
    mission = _parse_mission(document, source, mission_path)
    mission._plan(ZERO3, validate=True)  # the geometric checks, from home on the ground
    return mission


def _parse_mission(document: dict[str, Any], source: SourceMap, mission_path: Path) -> Mission:
    top = _Table(source, document, "", MISSION_KEYS)
    name = top.read(find_key(MISSION_KEYS, "name"))
    if name is None:
        name = mission_path.stem
    if not _NAME_PATTERN.fullmatch(name):
        written = "" if top.has("name") else 'the file\'s stem, so set name = "..."; '
        raise top.error(
            "name",
            f"{name!r} ({written}it names the log folder) must be 1 to {MAX_NAME_CHARS} letters, digits, "
            "'.', '-' or '_'",
        )

    settings = top.table(find_key(MISSION_KEYS, "settings"))
    setting = settings.read_all()
    if setting["reference"] != "smooth":
        for key in ("max_accel_mps2", "max_jerk_mps3"):
            if settings.has(key):
                raise settings.error(key, 'only used with reference = "smooth"')

    vehicle_table = top.table(find_key(MISSION_KEYS, "vehicle"))
    vehicle = vehicle_table.read_all()
    wind = vehicle_table.table(find_key(vehicle_table.keys, "wind")).read_all()
    fence = top.table(find_key(MISSION_KEYS, "geofence")).read_all()
    autopilot = top.table(find_key(MISSION_KEYS, "autopilot")).read_all()
    autopilot_params = autopilot["params"] or ()
    limits = FlightLimits.from_params(dict(autopilot_params))

    phase_tables = top.tables(find_key(MISSION_KEYS, "phase"))
    if len(phase_tables) < 2:
        raise top.error("phase", "a mission needs at least a takeoff and a land phase ([[phase]] tables)")
    points = _PointCount()
    phases = tuple(_parse_phase(table, len(phase_tables), mission_path, points, limits) for table in phase_tables)
    events = tuple(_parse_event(table, len(phases)) for table in top.tables(find_key(MISSION_KEYS, "event")))
    failure = _parse_failure(top.table(find_key(MISSION_KEYS, "failure")), fence["max_altitude_m"])
    return Mission(
        path=mission_path,
        name=name,
        rate_hz=setting["rate_hz"],
        reference_kind=setting["reference"],
        yaw_deg=setting["yaw_deg"],
        smooth_limits=SmoothLimits(accel_mps2=setting["max_accel_mps2"], jerk_mps3=setting["max_jerk_mps3"]),
        vehicle=VehicleConfig(
            seed=vehicle["seed"],
            mass_kg=vehicle["mass_kg"],
            wind_speed_mps=wind["speed_mps"],
            wind_from_deg=wind["from_deg"],
            turbulence=wind["turbulence"],
            params=vehicle["params"] or (),
            esc_telemetry=vehicle["esc_telemetry"],
        ),
        geofence=Geofence(radius_m=fence["radius_m"], max_altitude_m=fence["max_altitude_m"]),
        phases=phases,
        events=events,
        source=source,
        autopilot_params=autopilot_params,
        limits=limits,
        failure=failure,
    )


class _PointCount:
    """The waypoints, mapping corners and trajectory rows of the phases read so far (``MAX_POINTS``)."""

    def __init__(self) -> None:
        self.total = 0

    def add(self, count: int, table: _Table, key: str) -> None:
        self.total += count
        if self.total > MAX_POINTS:
            raise table.error(
                key,
                f"this phase brings the mission to {self.total} waypoints, mapping corners and trajectory rows; "
                f"at most {MAX_POINTS} in a mission",
            )


def _parse_phase(
    table: _Table, phase_count: int, mission_path: Path, points: _PointCount, limits: FlightLimits
) -> Phase:
    index = table.number_in_array
    kind = table.read(PHASE_TYPE_KEY)
    keys = PHASE_KEYS[kind]
    table.allow((PHASE_TYPE_KEY.name, *key_names(keys)), keys)
    if index == 1 and kind != "takeoff":
        raise table.error("type", f"the first phase must be takeoff (the vehicle starts on the ground), got {kind!r}")
    if index == phase_count and kind != "land":
        raise table.error("type", f"the last phase must be land (the flight ends on the ground), got {kind!r}")
    if kind in ("takeoff", "land") and index not in (1, phase_count):
        raise table.error("type", f"{kind} is only allowed as the {'first' if kind == 'takeoff' else 'last'} phase")

    if kind == "mapping":
        lanes = table.read(find_key(keys, "lanes"))
        points.add(2 * lanes, table, "lanes")  # the origin and the corners
        value = table.read_all(counts={"altitudes_m": 2 * lanes - 1})
        return Mapping(
            index,
            origin_ned_m=value["origin"],
            length_m=value["length_m"],
            width_m=value["width_m"],
            lanes=lanes,
            heading_deg=value["heading_deg"],
            speed_mps=value["speed_mps"],
            corner_altitudes_m=value["altitudes_m"],
        )
    value = table.read_all()
    if kind == "takeoff":
        return Takeoff(index, altitude_m=value["altitude_m"], speed_mps=value["speed_mps"])
    if kind == "hover":
        return Hover(index, duration_s=value["duration_s"])
    if kind == "dash":
        return Dash(index, to_ned_m=value["to"], speed_mps=value["speed_mps"])
    if kind == "waypoints":
        points.add(len(value["points"]), table, "points")
        return Waypoints(index, points_ned_m=value["points"], speed_mps=value["speed_mps"])
    if kind == "trajectory":
        trajectory = _read_trajectory(table, mission_path, value["file"], value["absolute"], limits)
        points.add(len(trajectory.times_s), table, "file")
        return trajectory
    return Land(index, at_ne_m=value["at"], speed_mps=value["speed_mps"], descent_mps=value["descent_mps"])


def _parse_event(table: _Table, phase_count: int) -> EventSpec:
    table.allow(key_names(EVENT_KEYS), EVENT_KEYS)
    kind = table.read(find_key(EVENT_KEYS, "type"))
    motor = table.read(find_key(EVENT_KEYS, "motor"))
    if table.has("at_s") == table.has("phase"):
        raise table.error(
            "at_s" if table.has("at_s") else "",
            "give either at_s or phase (with after_s), not " + ("both" if table.has("at_s") else "neither"),
        )
    if table.has("after_s") and not table.has("phase"):
        raise table.error("after_s", "after_s counts from the start of a phase: give phase too")
    value = table.read_all(at_most={"phase": phase_count})
    if not value["announced"] and kind != "motor_failure":
        raise table.error("announced", "only a motor_failure can be unannounced (the vehicle's failures are for good)")
    if table.has("kind") and value["announced"]:
        raise table.error("kind", "only an unannounced failure (announced = false) has a kind")
    return EventSpec(
        index=table.number_in_array,
        motor=motor,
        restore=kind == "motor_restore",
        at_s=value["at_s"],
        phase=value["phase"],
        after_s=value["after_s"],
        announced=value["announced"],
        kind=value["kind"],
    )


def _parse_failure(table: _Table, ceiling_m: float | None) -> FailureResponse:
    value = table.read_all()
    altitude_m = value["altitude_m"]
    if altitude_m is not None and ceiling_m is not None and altitude_m > ceiling_m:
        raise table.error("altitude_m", f"{altitude_m:g} m is above the geofence's ceiling, {ceiling_m:g} m")
    if value["response"] != "divert":
        for key in ("altitude_m", "speed_mps"):
            if table.has(key):
                raise table.error(key, 'only used with response = "divert"')
    return FailureResponse(
        response=value["response"],
        model_free=value["model_free"],
        altitude_m=altitude_m,
        speed_mps=value["speed_mps"],
        hover_s=value["hover_s"],
    )


def _read_trajectory(table: _Table, mission_path: Path, file: str, absolute: bool, limits: FlightLimits) -> Trajectory:
    """The trajectory phase's CSV (relative to the mission file), checked row by row."""
    csv_path = mission_path.parent / file
    csv_text = str(csv_path)
    times: list[float] = []
    points: list[Vector3] = []
    lines: list[int] = []
    for line, row in enumerate(_trajectory_lines(table, csv_path, file), start=1):
        stripped = row.strip()
        if not stripped or stripped.startswith("#"):
            continue
        cells = [cell.strip() for cell in stripped.split(",")]
        if not times and tuple(cells) == TRAJECTORY_COLUMNS:
            continue  # the header
        if len(times) == MAX_TRAJECTORY_ROWS:
            raise MissionError(csv_text, line, "row", f"more than {MAX_TRAJECTORY_ROWS} rows")
        t_s, north_m, east_m, altitude_m = _trajectory_row(cells, csv_text, line)
        _check_row_time(t_s, times[-1] if times else None, csv_text, line)
        point = (north_m, east_m, -altitude_m)
        if times:
            _check_row_speed(points[-1], point, t_s - times[-1], csv_text, lines[-1], line, limits)
        times.append(t_s)
        points.append(point)
        lines.append(line)
    if len(times) < 2:
        raise MissionError(csv_text, None, "row", "a trajectory needs at least 2 rows")
    return Trajectory(
        table.number_in_array,
        file=csv_path,
        absolute=absolute,
        times_s=tuple(times),
        points_ned_m=tuple(points),
        csv_lines=tuple(lines),
    )


def _trajectory_lines(table: _Table, csv_path: Path, file: str) -> list[str]:
    """The trajectory CSV's lines, what "\\n" separates (as editors and the errors count them)."""
    if "\0" in file:
        raise table.error("file", "a file name cannot hold a NUL character")
    csv_text = str(csv_path)
    try:
        data = read_file_at_most(csv_path, MAX_TRAJECTORY_FILE_BYTES)
    except FileNotFoundError:
        raise table.error("file", f"no such file: {csv_text}") from None
    except OSError as error:
        raise table.error("file", f"cannot read {csv_text}: {error.strerror or error}") from None
    if data is None:
        raise table.error("file", f"{csv_text} is larger than {MAX_TRAJECTORY_FILE_BYTES >> 20} MiB")
    try:
        return data.decode("utf-8").split("\n")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise MissionError(csv_text, line, "row", f"not UTF-8 text ({error.reason})") from None


def _trajectory_row(cells: list[str], csv_text: str, line: int) -> tuple[float, float, float, float]:
    """One row's (t_s, north_m, east_m, altitude_m), each a finite number."""
    if len(cells) != len(TRAJECTORY_COLUMNS):
        raise MissionError(
            csv_text,
            line,
            "row",
            f"expected {len(TRAJECTORY_COLUMNS)} values ({','.join(TRAJECTORY_COLUMNS)}), got {len(cells)}",
        )
    values = []
    for column, cell in zip(TRAJECTORY_COLUMNS, cells, strict=True):
        try:
            value = float(cell)
        except ValueError:
            raise MissionError(csv_text, line, column, f"not a number: {cell!r}") from None
        if not math.isfinite(value):
            raise MissionError(csv_text, line, column, f"not a finite number: {cell!r}")
        values.append(value)
    t_s, north_m, east_m, altitude_m = values
    return t_s, north_m, east_m, altitude_m


def _check_row_time(t_s: float, previous_t_s: float | None, csv_text: str, line: int) -> None:
    """The first row at phase time 0, each later one at least MIN_ROW_STEP_S after the one before."""
    if previous_t_s is None:
        if t_s != 0.0:
            raise MissionError(csv_text, line, "t_s", f"the first row must be at t_s = 0 (phase time), got {t_s:g}")
        return
    if t_s <= previous_t_s:
        message = f"{t_s:g} s does not come after the previous row's {previous_t_s:g} s"
        raise MissionError(csv_text, line, "t_s", message)
    if t_s - previous_t_s < MIN_ROW_STEP_S:
        raise MissionError(
            csv_text,
            line,
            "t_s",
            f"{t_s:g} s is {t_s - previous_t_s:.3g} s after the previous row; rows must be at least "
            f"{MIN_ROW_STEP_S:g} s apart",
        )


def _check_row_speed(
    a: Vector3, b: Vector3, dt_s: float, csv_text: str, line_a: int, line_b: int, limits: FlightLimits
) -> None:
    """Reject a step between two trajectory rows that the vehicle cannot fly (straight, at the
    average speed; the smooth spline may exceed it slightly between rows)."""
    horizontal_mps = math.hypot(b[0] - a[0], b[1] - a[1]) / dt_s
    down_mps = (b[2] - a[2]) / dt_s
    for speed, limit, what, parameter in (
        (horizontal_mps, limits.horizontal_speed_mps, "horizontally", "MPC_XY_VEL_MAX"),
        (-down_mps, limits.climb_speed_mps, "up", "MPC_Z_VEL_MAX_UP"),
        (down_mps, limits.descent_speed_mps, "down", "MPC_Z_VEL_MAX_DN"),
    ):
        if speed > limit + 1e-9:
            raise MissionError(
                csv_text,
                line_b,
                "row",
                f"from line {line_a} the reference moves {speed:.2f} m/s "
                f"{what}; the vehicle flies at most {limit:g} m/s {what} ({limits.source(parameter)})",
            )


class _Table:
    """One TOML table being read against its schema keys: every error names the field."""

    def __init__(
        self,
        source: SourceMap,
        data: dict[str, Any],
        field: str,
        keys: tuple[Key, ...] = (),
        number_in_array: int = 0,
    ) -> None:
        """Wrap ``data`` (the table at dotted ``field``); with ``keys``, reject any other key at once."""
        self._source = source
        self._data = data
        self._field = field
        self.keys = keys
        self.number_in_array = number_in_array  # 1-based, for elements of arrays of tables
        if keys:
            self.allow(key_names(keys), keys)

    def path(self, key: str) -> str:
        """The dotted field name of ``key`` in this table ("" names the table itself)."""
        if not key:
            return self._field
        return f"{self._field}.{key}" if self._field else key

    def error(self, key: str, message: str) -> MissionError:
        """A :class:`MissionError` at ``key`` of this table."""
        return self._source.error(self.path(key), message)

    def has(self, key: str) -> bool:
        """Whether ``key`` is written in this table."""
        return key in self._data

    def allow(self, allowed: tuple[str, ...], keys: tuple[Key, ...]) -> None:
        """Reject the first key (in file order) that is not in ``allowed``; ``keys`` become this
        table's schema (what :meth:`read_all` reads)."""
        self.keys = keys
        unknown = [key for key in self._data if key not in allowed]
        if not unknown:
            return
        key = min(unknown, key=lambda k: self._source.line_of(self.path(k)) or 0)
        close = difflib.get_close_matches(key, allowed, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise self.error(key, f"unknown key; {hint}expected one of: {', '.join(allowed)}")

    def read_all(
        self, *, at_most: MappingType[str, float] | None = None, counts: MappingType[str, int] | None = None
    ) -> dict[str, Any]:
        """Every key of this table's schema but its sub-tables, in schema order, by name (see :meth:`read`)."""
        at_most, counts = at_most or {}, counts or {}
        return {
            key.name: self.read(key, at_most=at_most.get(key.name), count=counts.get(key.name))
            for key in self.keys
            if key.kind in _READERS
        }

    def read(self, key: Key, *, at_most: float | None = None, count: int | None = None) -> Any:
        """The value of ``key``, checked as its schema says: present when required (else its
        default), of its type, within its bounds. ``at_most`` overrides the schema's upper bound
        (an event's phase: the number of phases), ``count`` fixes the length of a ``numbers`` array.

        Numbers come as floats, points as NED tuples (z = -altitude), points arrays as tuples of them.
        """
        if key.name not in self._data:
            if key.default is REQUIRED:
                raise self.error(key.name, "missing (required)")
            return key.default
        value = self._data[key.name]
        field = self.path(key.name)
        upper = key.at_most if at_most is None else at_most
        reader = _READERS[key.kind]
        return reader(value, field, key, upper, count, self._source)

    def table(self, key: Key) -> _Table:
        """The sub-table ``key`` (an empty one when absent), with its keys checked."""
        value = self._data.get(key.name, {})
        if not isinstance(value, dict):
            raise self.error(key.name, f"expected a table, got {_describe(value)}")
        return _Table(self._source, value, self.path(key.name), key.keys)

    def tables(self, key: Key) -> list[_Table]:
        """The elements of the array of tables ``key`` (``[[key]]``), numbered from 1, at most
        ``key.max_items`` of them."""
        value = self._data.get(key.name, [])
        if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
            raise self.error(key.name, f"expected [[{key.name}]] tables, got {_describe(value)}")
        if key.max_items is not None and len(value) > key.max_items:
            raise self.error(
                f"{key.name}[{key.max_items + 1}]", f"more than {key.max_items} [[{key.name}]] tables in a mission"
            )
        return [
            _Table(self._source, item, f"{self.path(key.name)}[{number}]", number_in_array=number)
            for number, item in enumerate(value, start=1)
        ]


# -- the readers of each kind of key -----------------------------------------------------------------


def _read_number(
    value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap
) -> float:
    return _checked_number(value, field, source, key.above, key.at_least, key.below, at_most, key.unit)


def _read_integer(value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise source.error(field, f"expected an integer, got {_describe(value)}")
    low = None if key.at_least is None else int(key.at_least)
    high = None if at_most is None else int(at_most)
    if low is not None and high is None and value < low:
        raise source.error(field, f"must be >= {low}, got {_describe(value)}")
    if low is not None and high is not None and not low <= value <= high:
        raise source.error(field, f"must be between {low} and {high}, got {_describe(value)}")
    return value


def _read_string(value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap) -> str:
    if not isinstance(value, str):
        raise source.error(field, f"expected a string, got {_describe(value)}")
    if key.choices and value not in key.choices:
        raise source.error(field, f"{value[:40]!r} is not one of: {', '.join(key.choices)}")
    if key.max_items is not None and len(value) > key.max_items:
        raise source.error(field, f"longer than {key.max_items} characters")
    return value


def _read_boolean(
    value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap
) -> bool:
    if not isinstance(value, bool):
        raise source.error(field, f"expected true or false, got {_describe(value)}")
    return value


def _read_point(
    value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap
) -> Vector3:
    north_m, east_m, altitude_m = _checked_vector(value, field, _POINT_NAMES, source)
    return (north_m, east_m, -altitude_m)


def _read_north_east(
    value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap
) -> tuple[float, float]:
    north_m, east_m = _checked_vector(value, field, ("north_m", "east_m"), source)
    return (north_m, east_m)


def _read_points(
    value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap
) -> tuple[Vector3, ...]:
    if not isinstance(value, list) or not value:
        raise source.error(
            field, f"expected a non-empty array of [north_m, east_m, altitude_m], got {_describe(value)}"
        )
    if key.max_items is not None and len(value) > key.max_items:
        raise source.error(field, f"more than {key.max_items} points ({len(value)})")
    return tuple(
        _read_point(item, f"{field}[{number}]", key, None, None, source) for number, item in enumerate(value, start=1)
    )


def _read_numbers(
    value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap
) -> tuple[float, ...]:
    if not isinstance(value, list) or (count is not None and len(value) != count):
        raise source.error(field, f"expected an array of {count} numbers, got {_describe(value)}")
    return tuple(
        _checked_number(item, f"{field}[{number}]", source, key.above, key.at_least, key.below, at_most, key.unit)
        for number, item in enumerate(value, start=1)
    )


def _read_params(
    value: Any, field: str, key: Key, at_most: float | None, count: int | None, source: SourceMap
) -> tuple[tuple[str, float], ...]:
    if not isinstance(value, dict):
        raise source.error(field, f"expected a table of NAME = number, got {_describe(value)}")
    if key.max_items is not None and len(value) > key.max_items:
        raise source.error(field, f"more than {key.max_items} parameters ({len(value)})")
    params = []
    for name, number in value.items():
        try:
            params.append((name, check_param(name, number)))
        except ValueError as error:
            raise source.error(f"{field}.{name}", str(error)) from None
    return tuple(params)


_READERS: dict[str, Callable[[Any, str, Key, float | None, int | None, SourceMap], Any]] = {
    "number": _read_number,
    "integer": _read_integer,
    "string": _read_string,
    "boolean": _read_boolean,
    "point": _read_point,
    "north_east": _read_north_east,
    "points": _read_points,
    "numbers": _read_numbers,
    "params": _read_params,
}
"""How :meth:`_Table.read` reads each kind of key (tables are read by ``table`` and ``tables``)."""


def _checked_number(
    value: Any,
    field: str,
    source: SourceMap,
    above: float | None,
    at_least: float | None,
    below: float | None,
    at_most: float | None,
    unit: str,
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise source.error(field, f"expected a number, got {_describe(value)}")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond any float
        raise source.error(field, f"expected a finite number, got {_describe(value)}") from None
    if not math.isfinite(number):
        raise source.error(field, f"expected a finite number, got {value}")
    suffix = f" {unit}" if unit else ""
    checks: tuple[tuple[float | None, Callable[[float], bool], str], ...] = (
        (above, lambda b: number > b, ">"),
        (at_least, lambda b: number >= b, ">="),
        (below, lambda b: number < b, "<"),
        (at_most, lambda b: number <= b, "<="),
    )
    for bound, holds, relation in checks:
        if bound is not None and not holds(bound):
            raise source.error(field, f"must be {relation} {bound:g}{suffix}, got {number:g}")
    return number


def _checked_vector(value: Any, field: str, names: tuple[str, ...], source: SourceMap) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != len(names):
        raise source.error(field, f"expected [{', '.join(names)}], got {_describe(value)}")
    vector = tuple(
        _checked_number(item, f"{field}[{number}]", source, None, None, None, None, "")
        for number, item in enumerate(value, start=1)
    )
    if len(names) == 3 and vector[2] <= 0.0:
        raise source.error(f"{field}[3]", f"altitude must be > 0 m (above home), got {vector[2]:g}")
    return vector


def _describe(value: Any) -> str:
    """A short description of a TOML value for error messages."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, str):
        return f"the string {value[:40]!r}" + ("..." if len(value) > 40 else "")
    if isinstance(value, int):
        return str(value) if abs(value) < 10**30 else f"an integer of about {value.bit_length() * 0.30103:.0f} digits"
    return f"{type(value).__name__} {value!r}"
