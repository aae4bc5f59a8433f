"""Every key of a mission file in one table: what the loader checks and what missions/README.md says.

Each key of each table, phase type and event type is one :class:`Key`: its TOML type, unit,
whether it is required (or its default), its bounds and its meaning. ``loader.py`` reads every key
through its :class:`Key`, so presence, type and bounds are checked there and only there; the key
tables of missions/README.md are generated from these tables by ``readme.py``::

    python -m annpd_cli.mission.readme missions/README.md    # rewrite the tables in place

(tests/test_mission_schema.py fails when the README's tables are not what this writes). Rules that
tie keys together (the first phase is a takeoff, an event gives ``at_s`` or ``phase``, the number
of ``altitudes_m``) and the geometric checks of ``plan.py`` are written as the keys' meanings.

Bounds: every count and size a mission can set is bounded (the ``MAX_*`` constants below), so that
no file can make ``annpd mission check`` or a flight take unbounded time or memory. They are chosen
from what the built-in vehicle and a real flight can use; a bound that costs nothing to check (a
speed) follows PX4's own parameter ranges.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal

from annpd_cli.mission.autopilot import DEFAULT_MAX_MOTOR, PARAM_NAME_CHARS, VEHICLE_PARAMS
from annpd_cli.mission.model import (
    FAILURE_KINDS,
    MODEL_FREE_ACTIONS,
    PHASE_TYPES,
    REFERENCE_KINDS,
    RESPONSES,
    TURBULENCE_LEVELS,
)

# -- bounds ------------------------------------------------------------------------------------------

MAX_MISSION_FILE_BYTES: Final = 1 << 20  # 1 MiB; the shipped missions are under 3 KiB
MAX_NAME_CHARS: Final = 64  # the name is part of the log folder's name (file systems allow 255 bytes)
MAX_PHASES: Final = 100
MAX_EVENTS: Final = 100
MAX_WAYPOINTS: Final = 1000  # per waypoints phase
MAX_LANES: Final = 100  # 199 corners
# The longest mission: an hour, more than any multirotor battery lasts (the authors' Y6 flies about
# 15 minutes); its flight log at 50 Hz has 180 000 rows.
MAX_MISSION_DURATION_S: Final = 3600.0
MAX_TRAJECTORY_ROWS: Final = 36_000  # 10 rows a second for MAX_MISSION_DURATION_S
MAX_TRAJECTORY_FILE_BYTES: Final = 4 << 20  # 4 MiB: MAX_TRAJECTORY_ROWS rows of about 40 characters, and comments
# Waypoints, mapping corners and trajectory rows of the whole mission together: each is a leg of
# the plan, and planning one costs some tens of microseconds.
MAX_POINTS: Final = 36_000
# How far from home any point of the plan may be: the largest geofence PX4 accepts
# (GF_MAX_HOR_DIST and GF_MAX_VER_DIST range up to 10 000 m, navigator/geofence_params.c); a
# mission without a [geofence] is held to this one.
MAX_DISTANCE_M: Final = 10_000.0
MAX_ALTITUDE_M: Final = 10_000.0
# PX4 leaves offboard mode when setpoints come slower than 2 Hz; the built-in vehicle's physics runs
# at 500 Hz, so no state sample can come faster (docs/contracts.md §3).
MIN_RATE_HZ: Final = 2.0
MAX_RATE_HZ: Final = 500.0
# Trajectory rows closer in time than one step at the fastest control rate cannot be followed (and
# the smooth reference's spline divides by the square of the step).
MIN_ROW_STEP_S: Final = 1.0 / MAX_RATE_HZ
# The built-in vehicle's six rotors lift about 6.3 kg at full thrust; above 5 kg no margin is left
# to manoeuvre, let alone to lose a rotor.
MAX_MASS_KG: Final = 5.0
MAX_MOTOR: Final = DEFAULT_MAX_MOTOR  # offline; the vehicle's own count is checked at connect
MAX_PARAMS: Final = 100  # per params table; PX4 has about a thousand parameters, a mission needs a few
# The static bounds of a speed: the largest value PX4 accepts for the parameter that limits it (a leg
# is also held to the parameter's value: the mission's [autopilot] params, else PX4's default).
MAX_HORIZONTAL_SPEED_MPS: Final = VEHICLE_PARAMS["MPC_XY_VEL_MAX"].maximum
MAX_CLIMB_SPEED_MPS: Final = VEHICLE_PARAMS["MPC_Z_VEL_MAX_UP"].maximum
MAX_DESCENT_SPEED_MPS: Final = VEHICLE_PARAMS["MPC_Z_VEL_MAX_DN"].maximum

DEFAULT_TAKEOFF_SPEED_MPS: Final = 1.5  # PX4 MPC_TKO_SPEED (multicopter_takeoff_land_params.c)
DEFAULT_LAND_SPEED_MPS: Final = 5.0  # PX4 MPC_XY_CRUISE (multicopter_autonomous_params.c)
DEFAULT_DESCENT_MPS: Final = 0.7  # PX4 MPC_LAND_SPEED
# The divert's speed to the secure site: the paper's mapping speed, which its Y6 holds on five rotors.
DEFAULT_DIVERT_SPEED_MPS: Final = 2.0
# Held over the site before the descent: paper.toml's hold, without which ANN-PD on five rotors
# touched down 2 m off the site (it trails the reference by 1-3 m).
DEFAULT_DIVERT_HOVER_S: Final = 3.0
MAX_DIVERT_HOVER_S: Final = 60.0

EVENT_TYPES: Final = ("motor_failure", "motor_restore")


def number_text(value: float) -> str:
    """A bound or default as the README writes it: 10000 as 10 000, 0.7 as 0.7."""
    if float(value).is_integer() and abs(value) >= 10_000:
        return f"{value:,.0f}".replace(",", " ")
    return f"{value:g}"


# -- keys --------------------------------------------------------------------------------------------

Kind = Literal[
    "number", "integer", "string", "boolean", "point", "north_east", "points", "numbers", "params", "table", "tables"
]
"""A key's TOML type: ``point`` is ``[north_m, east_m, altitude_m]``, ``north_east`` is
``[north_m, east_m]``, ``points`` an array of points, ``numbers`` an array of numbers, ``params`` a
table (or inline table) of PX4 parameters ``NAME = number``, ``table`` a table (or inline table) of
``keys``, ``tables`` an array of tables (``[[phase]]``)."""


class _Required:
    """The default of a key that must be written."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Final = _Required()


@dataclass(frozen=True)
class Key:
    """One key of a mission table.

    ``default`` is the value when the key is absent (``REQUIRED``: it must be written; None: absent
    means "not set", and ``default_text`` says what that does). Numbers are checked against
    ``above`` (>), ``at_least`` (>=), ``below`` (<) and ``at_most`` (<=); integers against
    ``at_least`` and ``at_most``; strings against ``choices`` and ``max_items`` characters; arrays
    and arrays of tables hold ``min_items`` to ``max_items`` elements. ``bound_text`` adds the
    bounds that depend on other keys or on the plan, in words.
    """

    name: str
    kind: Kind
    meaning: str
    unit: str = ""
    default: object = REQUIRED
    default_text: str = ""
    above: float | None = None
    at_least: float | None = None
    below: float | None = None
    at_most: float | None = None
    choices: tuple[str, ...] = ()
    min_items: int = 0
    max_items: int | None = None
    keys: tuple[Key, ...] = ()
    bound_text: str = ""

    @property
    def required(self) -> bool:
        """Whether the key must be written."""
        return self.default is REQUIRED


def key_names(keys: tuple[Key, ...]) -> tuple[str, ...]:
    """The names of ``keys``, in order (what a table may hold)."""
    return tuple(key.name for key in keys)


def find_key(keys: tuple[Key, ...], name: str) -> Key:
    """The key called ``name`` among ``keys`` (KeyError when there is none: a programming error)."""
    for key in keys:
        if key.name == name:
            return key
    raise KeyError(name)


_POINT_BOUND = "inside the geofence, above ground"
_LEG_SPEED = Key(
    "speed_mps",
    "number",
    "speed along each leg (its horizontal, climb and descent parts within the vehicle's limits: Conventions)",
    unit="m/s",
    above=0.0,
    at_most=MAX_HORIZONTAL_SPEED_MPS,
    bound_text="within MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_UP, MPC_Z_VEL_MAX_DN",
)
_PARAMS_BOUND = (
    f"at most {MAX_PARAMS} names of at most {PARAM_NAME_CHARS} capitals, digits, `_`; finite numbers; "
    "PX4's range for the parameters annpd reads"
)

SETTINGS_KEYS: Final = (
    Key(
        "rate_hz",
        "number",
        "control rate: LOCAL_POSITION_NED is requested at it (above PX4's 2 Hz offboard timeout, at most the "
        "built-in vehicle's physics rate)",
        unit="Hz",
        default=50.0,
        above=MIN_RATE_HZ,
        at_most=MAX_RATE_HZ,
    ),
    Key("reference", "string", "how the reference runs through the phases (see below)", default="paper",
        choices=REFERENCE_KINDS),
    Key("yaw_deg", "number", "constant yaw reference, compass", unit="°", default=0.0, at_least=-360.0,
        at_most=360.0),
    Key("max_accel_mps2", "number", '"smooth" only: acceleration along each leg (PX4 MPC_ACC_HOR\'s range)',
        unit="m/s²", default=3.0, at_least=2.0, at_most=15.0),
    Key("max_jerk_mps3", "number", '"smooth" only: jerk along each leg (PX4 MPC_JERK_AUTO\'s range)',
        unit="m/s³", default=4.0, at_least=1.0, at_most=80.0),
)  # fmt: skip
WIND_KEYS: Final = (
    Key("speed_mps", "number", "mean wind speed (no more than the vehicle can fly against)", unit="m/s",
        default=0.0, at_least=0.0, at_most=MAX_HORIZONTAL_SPEED_MPS),
    Key("from_deg", "number", "compass direction the wind blows from", unit="°", default=0.0, at_least=0.0,
        below=360.0),
    Key("turbulence", "string", "Dryden turbulence (MIL-F-8785C)", default="none", choices=TURBULENCE_LEVELS),
)  # fmt: skip
VEHICLE_KEYS: Final = (
    Key("seed", "integer", "the built-in vehicle's random seed; `annpd fly --seed` overrides it", default=1,
        at_least=0, at_most=2**32 - 1),
    Key("mass_kg", "number", "the vehicle's mass", unit="kg", default=None, default_text="the vehicle's (2.206)",
        above=0.0, at_most=MAX_MASS_KG),
    Key("wind", "table", "the wind", default=None, default_text="calm", keys=WIND_KEYS),
    Key("params", "params", "PX4 parameters the built-in vehicle boots with (`python -m sim --param`, as PX4 "
        "SITL's PX4_PARAM_NAME); the vehicle checks the names", default=None, default_text="none",
        max_items=MAX_PARAMS, bound_text=_PARAMS_BOUND),
    Key("esc_telemetry", "boolean", "its ESCs report rpm and current (DShot telemetry: ESC_STATUS, ESC_INFO, the "
        "input of PX4's failure detector); false: PWM ESCs that report nothing, as PX4 SITL's SIH "
        "(`python -m sim --no-esc-telemetry`)", default=True),
)  # fmt: skip
AUTOPILOT_KEYS: Final = (
    Key("params", "params", "PX4 parameters the mission needs of any autopilot: set on the built-in vehicle after "
        "boot, on a real one only with `annpd fly --set-params` (see Autopilot parameters)", default=None,
        default_text="none", max_items=MAX_PARAMS, bound_text=_PARAMS_BOUND),
)  # fmt: skip
GEOFENCE_KEYS: Final = (
    Key("radius_m", "number", "a cylinder around home: its radius (PX4 GF_MAX_HOR_DIST's range)", unit="m",
        default=None, default_text="none", above=0.0, at_most=MAX_DISTANCE_M),
    Key("max_altitude_m", "number", "its ceiling (PX4 GF_MAX_VER_DIST's range)", unit="m", default=None,
        default_text="none", above=0.0, at_most=MAX_ALTITUDE_M),
)  # fmt: skip

PHASE_TYPE_KEY: Final = Key("type", "string", "the phase's type (below)", choices=PHASE_TYPES)
PHASE_MEANINGS: Final[dict[str, str]] = {
    "takeoff": "climbs vertically from where the vehicle is; only as the first phase",
    "hover": "holds where it is",
    "dash": "a straight leg",
    "mapping": "a lawnmower over a length × width rectangle: the first lane runs `length_m` along "
    "`heading_deg` from `origin`; `lanes` lanes spread evenly over `width_m` to the right of the heading, "
    "flown out and back",
    "waypoints": "straight legs through the points",
    "trajectory": "a time-stamped reference from a CSV (see Trajectory CSVs)",
    "land": "flies to `at` at the current altitude, then descends through ground level on to 1 m below it and "
    "holds, so that the vehicle really touches down (the flight loop detects touchdown); only as the last phase",
}
PHASE_KEYS: Final[dict[str, tuple[Key, ...]]] = {
    "takeoff": (
        Key("altitude_m", "number", "altitude to climb to, above home", unit="m", above=0.0, at_most=MAX_ALTITUDE_M,
            bound_text=_POINT_BOUND),
        Key("speed_mps", "number", "climb speed (PX4 MPC_TKO_SPEED's default; at most MPC_Z_VEL_MAX_UP)", unit="m/s",
            default=DEFAULT_TAKEOFF_SPEED_MPS, above=0.0, at_most=MAX_CLIMB_SPEED_MPS,
            bound_text="within MPC_Z_VEL_MAX_UP"),
    ),
    "hover": (
        Key("duration_s", "number", "how long it holds", unit="s", above=0.0, at_most=MAX_MISSION_DURATION_S),
    ),
    "dash": (
        Key("to", "point", "where the leg ends", unit="m", bound_text=_POINT_BOUND),
        _LEG_SPEED,
    ),
    "mapping": (
        Key("origin", "point", "where the first lane starts (the phase first flies there)", unit="m", default=None,
            default_text="where it is", bound_text=_POINT_BOUND),
        Key("length_m", "number", "length of each lane", unit="m", above=0.0, at_most=2 * MAX_DISTANCE_M),
        Key("width_m", "number", "distance from the first lane to the last", unit="m", above=0.0,
            at_most=2 * MAX_DISTANCE_M),
        Key("lanes", "integer", "number of lanes", default=2, at_least=2, at_most=MAX_LANES),
        Key("heading_deg", "number", "direction of the first lane, compass", unit="°", default=0.0, at_least=-360.0,
            at_most=360.0),
        _LEG_SPEED,
        Key("altitudes_m", "numbers", "altitude of each corner after the origin, so that the pattern may climb and "
            "sink", unit="m", default=None, default_text="the origin's", above=0.0, at_most=MAX_ALTITUDE_M,
            bound_text="2·lanes − 1 of them; " + _POINT_BOUND),
    ),
    "waypoints": (
        Key("points", "points", "the points, in order", unit="m", min_items=1, max_items=MAX_WAYPOINTS,
            bound_text=_POINT_BOUND),
        _LEG_SPEED,
    ),
    "trajectory": (
        Key("file", "string", "the CSV, relative to the mission file's folder",
            bound_text=f"at most {number_text(MAX_TRAJECTORY_ROWS)} rows and {MAX_TRAJECTORY_FILE_BYTES >> 20} MiB; "
            f"rows at least {MIN_ROW_STEP_S:g} s apart"),
        Key("absolute", "boolean", "true: the rows are positions from home; false: offsets from where the phase "
            "starts", default=False),
    ),
    "land": (
        Key("at", "north_east", "the landing site", unit="m", default=None, default_text="where it is",
            bound_text=_POINT_BOUND),
        Key("speed_mps", "number", "speed to the landing site (PX4 MPC_XY_CRUISE's default)", unit="m/s",
            default=DEFAULT_LAND_SPEED_MPS, above=0.0, at_most=MAX_HORIZONTAL_SPEED_MPS,
            bound_text="within MPC_XY_VEL_MAX"),
        Key("descent_mps", "number", "descent speed (PX4 MPC_LAND_SPEED's default; at most MPC_Z_VEL_MAX_DN)",
            unit="m/s", default=DEFAULT_DESCENT_MPS, above=0.0, at_most=MAX_DESCENT_SPEED_MPS,
            bound_text="within MPC_Z_VEL_MAX_DN"),
    ),
}  # fmt: skip

EVENT_KEYS: Final = (
    Key("type", "string", "a motor stops, or comes back", choices=EVENT_TYPES),
    Key("motor", "integer", "on the built-in Y6 the paper's numbering: odd upper, even lower; 1-2 front right, 3-4 "
        "rear, 5-6 front left; on PX4 its motor numbering; a motor cannot fail twice or come back before it failed",
        at_least=1, at_most=MAX_MOTOR, bound_text="at connect, at most the vehicle's motors (CA_ROTOR_COUNT, else "
        "MAV_TYPE)"),
    Key("at_s", "number", "mission time of the event (give `at_s`, or `phase` and `after_s`)", unit="s",
        default=None, default_text="–", at_least=0.0, bound_text="within the flight"),
    Key("phase", "integer", "the phase the event is timed from (1-based)", default=None, default_text="–",
        at_least=1, bound_text="an existing phase"),
    Key("after_s", "number", "time from the start of `phase`", unit="s", default=0.0, at_least=0.0,
        bound_text="within the phase"),
    Key("announced", "boolean", "true: annpd commands the failure (MAV_CMD_INJECT_FAILURE) and knows when it "
        "came; false: the built-in vehicle fails the rotor on its own clock (`python -m sim --failure`), "
        "unannounced, as a real rotor fails, and annpd must detect it", default=True,
        bound_text="false only for a `motor_failure`, on the built-in vehicle (refused with `annpd fly --connect`)"),
    Key("kind", "string", "how an unannounced failure fails the rotor: the motor stops though commanded, loses "
        "its propeller, or its ESC dies and stops reporting", default="stop", choices=FAILURE_KINDS,
        bound_text="only with `announced = false`"),
)  # fmt: skip
FAILURE_KEYS: Final = (
    Key("response", "string", "what the flight does once it detects a motor failure (see Failures): fly the plan "
        "on; divert to the secure site (the land phase's `at`) and land there; land where it is",
        default="continue", choices=RESPONSES),
    Key("model_free", "string", "whether a detection by the model-free detector alone (no verdict of the "
        "autopilot's, no ESC telemetry) triggers the response, or only says so", default="respond",
        choices=MODEL_FREE_ACTIONS),
    Key("altitude_m", "number", "divert: the altitude it flies to the site at, climbing to it (or holding its "
        "own when higher)", unit="m", default=None, default_text="the plan's where the land phase begins",
        above=0.0, at_most=MAX_ALTITUDE_M, bound_text="below the geofence's ceiling"),
    Key("speed_mps", "number", "divert: its speed to the site (one the damaged vehicle can hold)", unit="m/s",
        default=DEFAULT_DIVERT_SPEED_MPS, above=0.0, at_most=MAX_HORIZONTAL_SPEED_MPS,
        bound_text="within MPC_XY_VEL_MAX"),
    Key("hover_s", "number", "divert and land: how long it holds over the site (or where it is) before it "
        "descends at the land phase's `descent_mps`", unit="s", default=DEFAULT_DIVERT_HOVER_S, at_least=0.0,
        at_most=MAX_DIVERT_HOVER_S),
)  # fmt: skip

MISSION_KEYS: Final = (
    Key("name", "string", "the mission's name: names the log folder", default=None, default_text="the file's stem",
        max_items=MAX_NAME_CHARS, bound_text="letters, digits, `.`, `-`, `_`"),
    Key("settings", "table", "how the mission is flown", default=None, keys=SETTINGS_KEYS),
    Key("vehicle", "table", "the built-in vehicle (a real autopilot ignores it, with a warning)", default=None,
        keys=VEHICLE_KEYS),
    Key("autopilot", "table", "what the mission needs of the autopilot, whichever flies it", default=None,
        keys=AUTOPILOT_KEYS),
    Key("geofence", "table", "a cylinder around home that every point of the plan must be inside", default=None,
        keys=GEOFENCE_KEYS),
    Key("phase", "tables", "the phases, in order: a takeoff first, a land last (below)", default=None,
        min_items=2, max_items=MAX_PHASES),
    Key("failure", "table", "what the flight does once it detects a motor failure", default=None,
        keys=FAILURE_KEYS),
    Key("event", "tables", "motor failures and restores (below)", default=None, max_items=MAX_EVENTS),
)  # fmt: skip
