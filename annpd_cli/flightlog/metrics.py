"""The metrics of one flight (the paper's Table 1 and more), from the columns of flight.csv.

Pure functions of ``FlightRows`` (or plain arrays): no I/O. ``build_summary`` assembles them into
summary.json; ``annpd_cli.report`` plots the same quantities, so a figure and a number never
disagree. Frames: local NED (x north, y east, z down), metres, m/s, seconds.

The *mission window* is every row from mission time t = 0 up to and including touchdown (or the
last row when the log shows no touchdown); all tracking, speed and acceleration metrics use it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from annpd_cli.flightlog.columns import CONTROLLER_FAULT_EVENT, EVENT_SEPARATOR
from annpd_cli.flightlog.reader import FlightRows

MOTOR_FAILURE_EVENT = "motor_failure"
MOTOR_RESTORE_EVENT = "motor_restore"
TOUCHDOWN_EVENT = "touchdown"
# ``landing_fallback:<mode>``: no touchdown in time, the flight loop commanded <mode> (AUTO.LAND).
LANDING_FALLBACK_EVENT = "landing_fallback"
# A mission in which one of these happened did not complete as planned (``geofence``: the flight
# runner's token for leaving the mission's geofence; ``controller_fault``: the control step's guard
# stopped the controller; ``px4_takeover``: PX4 took the vehicle out of OFFBOARD, a failsafe;
# docs/contracts.md §5 lists every token).
ABORT_EVENTS = ("geofence", CONTROLLER_FAULT_EVENT, "px4_takeover")


@dataclass(frozen=True, slots=True)
class MetricsParams:
    """Tunable definitions of the metrics; the defaults are what summary.json reports."""

    # Acceleration = (v(t) - v(t - W)) / W over a baseline of W seconds of the logged velocity
    # estimate: a boxcar average of the instantaneous acceleration over W. A plain difference of
    # the 50 Hz estimate is dominated by its noise; W = 0.2 s puts the boxcar's first null at 5 Hz,
    # PX4's own velocity-derivative low-pass (MPC_VELD_LP, mc_pos_control_params.c).
    accel_window_s: float = 0.2
    # The altitude drop after a failure is looked for in this many seconds after it.
    failure_window_s: float = 5.0
    # Touchdown counts as a crash when the vehicle descended faster than this (m/s) ...
    crash_descent_mps: float = 2.0
    # ... at any sample in this many seconds before touchdown (or before a ground contact).
    crash_window_s: float = 1.0
    # A ground contact: estimated height above the ground level (``ground_level_m``) at or below
    # this (m) outside the takeoff and land phases, ...
    ground_contact_altitude_m: float = 0.1
    # ... once the vehicle has been higher than this above it (m), so a slow lift-off is not one.
    airborne_altitude_m: float = 0.5


# The definitions summary.json reports (frozen, so safe as a shared default argument).
DEFAULT_METRICS_PARAMS = MetricsParams()


@dataclass(frozen=True, slots=True)
class FailureSegment:
    """The first motor failure of a flight: the rows it spans and when.

    ``start_index`` is the row with the ``motor_failure:<motor>`` event; ``end_index`` (exclusive)
    is the row of the matching ``motor_restore`` event, or one past the mission window.
    """

    motor: int
    t_s: float
    start_index: int
    end_index: int
    restore_t_s: float | None


def events(rows: FlightRows) -> list[tuple[int, str]]:
    """Every event token as ``(row index, token)``, in log order (``;`` separates several)."""
    found = []
    for index in np.flatnonzero(rows["event"] != ""):
        for token in str(rows["event"][index]).split(EVENT_SEPARATOR):
            if token:
                found.append((int(index), token))
    return found


def touchdown_index(rows: FlightRows, params: MetricsParams = DEFAULT_METRICS_PARAMS) -> int | None:
    """The row of touchdown, or None when the log shows none.

    Touchdown is the earlier of the first mission row (t_s >= 0) carrying the ``touchdown``
    event and the first row of a ``land`` phase at which the vehicle, once airborne (above
    ``params.airborne_altitude_m``), is down to ``params.ground_contact_altitude_m`` above the
    ground level (``ground_level_m``).
    The second is the physical contact: the landed detector behind the event (EXTENDED_SYS_STATE)
    confirms it only seconds later, while the land reference keeps descending below the ground,
    and those seconds on the ground are not tracking. In a log with neither, touchdown is the
    first mission row whose ``landed_state`` is ``ON_GROUND`` after one that was ``IN_AIR``.
    """
    t_s = rows["t_s"]
    candidates = [index for index, token in events(rows) if token == TOUCHDOWN_EVENT and t_s[index] >= 0.0][:1]
    airborne = _first_airborne_index(rows, params)
    if airborne is not None:
        height_m = height_above_ground_m(rows)
        at_ground = (rows["phase_type"] == "land") & (height_m <= params.ground_contact_altitude_m)
        at_ground[:airborne] = False
        candidates += [int(index) for index in np.flatnonzero(at_ground)[:1]]
    if candidates:
        return min(candidates)
    in_air = np.flatnonzero((rows["landed_state"] == "IN_AIR") & (t_s >= 0.0))
    if in_air.size == 0:
        return None
    on_ground_after = np.flatnonzero(rows["landed_state"][in_air[0] :] == "ON_GROUND")
    return int(in_air[0] + on_ground_after[0]) if on_ground_after.size else None


def ground_level_m(rows: FlightRows) -> float:
    """Estimated altitude (m, up, relative to home) of the ground the vehicle stood on.

    The median estimate over the rows before the mission (the vehicle waits on the ground while
    setpoints stream), which takes out the estimator's offset at rest (about 6 cm on the built-in
    vehicle); 0 (home) when the log has no such rows. A landing site higher or lower than the
    take-off point on a real field shifts it.
    """
    before = ~(rows["t_s"] >= 0.0) & np.isfinite(rows["est_z_m"])
    if not before.any():
        return 0.0
    # np.median's value, without its NaN check (which loads numpy.ma: 20 ms at the end of every flight).
    ordered = np.sort(rows["est_z_m"][before])
    middle = ordered.size // 2
    median = ordered[middle] if ordered.size % 2 else (ordered[middle - 1] + ordered[middle]) / 2.0
    return float(-median)


def height_above_ground_m(rows: FlightRows) -> np.ndarray:
    """Estimated height above ``ground_level_m`` per row, metres (up)."""
    return -rows["est_z_m"] - ground_level_m(rows)


def _first_airborne_index(rows: FlightRows, params: MetricsParams) -> int | None:
    """The first mission row higher than ``params.airborne_altitude_m`` above the ground, or None."""
    airborne = np.flatnonzero((rows["t_s"] >= 0.0) & (height_above_ground_m(rows) > params.airborne_altitude_m))
    return int(airborne[0]) if airborne.size else None


def mission_mask(rows: FlightRows, touchdown: int | None) -> np.ndarray:
    """Boolean ``(n_rows,)`` mask of the mission window: t_s >= 0 up to row ``touchdown``."""
    mask = rows["t_s"] >= 0.0
    if touchdown is not None:
        mask[touchdown + 1 :] = False
    return mask


def tracking_metrics(err_ned_m: np.ndarray) -> dict[str, Any]:
    """Tracking metrics of position errors ``err_ned_m``, shape ``(N, 3)``, metres, NED.

    Each row is one control step's ``err = ref - est``; steps are equally weighted (the control
    rate is fixed). Returns

    - ``mean_error_m``: mean over steps of the Euclidean error norm ||e||;
    - ``mae_m``: ``{"x", "y", "z"}``, mean absolute error per axis (north, east, down);
    - ``rmse_m``: sqrt(mean ||e||^2), the root-mean-square of the Euclidean error;
    - ``max_error_m``: the largest ||e||.

    Rows with NaN are left out; with no rows every value is None.
    """
    err = np.asarray(err_ned_m, dtype=np.float64).reshape(-1, 3)
    err = err[np.isfinite(err).all(axis=1)]
    if err.shape[0] == 0:
        return {"mean_error_m": None, "mae_m": {"x": None, "y": None, "z": None}, "rmse_m": None, "max_error_m": None}
    norm_m = np.sqrt(np.einsum("ij,ij->i", err, err))
    mae_m = np.abs(err).mean(axis=0)
    return {
        "mean_error_m": float(norm_m.mean()),
        "mae_m": {"x": float(mae_m[0]), "y": float(mae_m[1]), "z": float(mae_m[2])},
        "rmse_m": float(np.sqrt(np.mean(norm_m**2))),
        "max_error_m": float(norm_m.max()),
    }


def ground_speed_mps(rows: FlightRows) -> np.ndarray:
    """Horizontal speed of the velocity estimate, sqrt(vx^2 + vy^2), m/s, one per row."""
    speed_mps: np.ndarray = np.hypot(rows["est_vx_mps"], rows["est_vy_mps"])
    return speed_mps


def acceleration_mps2(time_s: np.ndarray, velocity_ned_mps: np.ndarray, window_s: float) -> np.ndarray:
    """Magnitude of the 3-D acceleration from a velocity estimate, m/s^2, one per sample.

    ``time_s`` ``(N,)`` increasing; ``velocity_ned_mps`` ``(N, 3)``. Sample i uses the latest
    sample j with t_j <= t_i - ``window_s`` and returns ||v_i - v_j|| / (t_i - t_j): the mean
    acceleration over the last window (a boxcar filter). NaN for the first window's samples.
    """
    # The 1e-9 s slack keeps a sample exactly one window back despite float rounding of t - W.
    base = np.searchsorted(time_s, time_s - window_s + 1e-9, side="right") - 1
    accel = np.full(time_s.shape, np.nan)
    valid = base >= 0
    index = np.flatnonzero(valid)
    dv = velocity_ned_mps[index] - velocity_ned_mps[base[valid]]
    accel[index] = np.sqrt(np.einsum("ij,ij->i", dv, dv)) / (time_s[index] - time_s[base[valid]])
    return accel


def vehicle_time_s(rows: FlightRows) -> np.ndarray:
    """The vehicle's clock of each row in seconds (``time_boot_ms`` / 1000), for derivatives."""
    return rows["time_boot_ms"] * 1e-3


def failure_segment(rows: FlightRows, mission: np.ndarray) -> FailureSegment | None:
    """The first motor failure inside the mission window ``mission`` (a mask), or None."""
    failure = None
    for index, token in events(rows):
        name = token.partition(":")[0]
        if failure is None and name == MOTOR_FAILURE_EVENT and mission[index]:
            failure = (index, _motor(rows, index, token))
        elif failure is not None and name == MOTOR_RESTORE_EVENT and _motor(rows, index, token) == failure[1]:
            return FailureSegment(
                failure[1], float(rows["t_s"][failure[0]]), failure[0], index, float(rows["t_s"][index])
            )
    if failure is None:
        return None
    end = int(np.flatnonzero(mission)[-1]) + 1
    return FailureSegment(failure[1], float(rows["t_s"][failure[0]]), failure[0], end, None)


def _motor(rows: FlightRows, index: int, token: str) -> int:
    """The motor number of a ``motor_failure:<n>`` or ``motor_restore:<n>`` token at row ``index``."""
    _, _, argument = token.partition(":")
    if not argument.isdecimal() or len(argument) > 3:
        raise rows.error(index, "event", f"{token[:40]!r}: expected {token.partition(':')[0]}:<motor number>")
    return int(argument)


def altitude_drop_m(rows: FlightRows, failure: FailureSegment, mission: np.ndarray, window_s: float) -> float:
    """Largest altitude below the reference, metres, in ``window_s`` after the failure.

    max(0, max(est_z - ref_z)) over mission rows from the failure up to ``window_s`` later (NED z
    is down, so est_z - ref_z > 0 means below the reference). Measured against the reference, not
    the altitude at the failure instant, because the reference itself climbs and descends during
    mapping; the same definition holds for every controller.
    """
    t_s = rows["t_s"]
    window = mission.copy()
    window[: failure.start_index] = False
    window &= t_s <= failure.t_s + window_s
    below_m = rows["est_z_m"][window] - rows["ref_z_m"][window]
    below_m = below_m[np.isfinite(below_m)]
    return float(max(0.0, below_m.max())) if below_m.size else 0.0


def descent_before_mps(rows: FlightRows, index: int, window_s: float) -> float | None:
    """Fastest descent (largest est_vz, NED down, m/s) in the ``window_s`` seconds up to row ``index``."""
    t_s = rows["t_s"]
    before = rows["est_vz_mps"][: index + 1][t_s[: index + 1] >= t_s[index] - window_s]
    before = before[np.isfinite(before)]
    return float(before.max()) if before.size else None


def ground_contact_index(rows: FlightRows, mission: np.ndarray, params: MetricsParams) -> int | None:
    """The first row at which the vehicle met the ground where it should be flying, or None.

    That is a mission row outside the takeoff and land phases whose estimated height above
    ``ground_level_m`` is at most ``params.ground_contact_altitude_m``, or whose ``landed_state``
    is ``ON_GROUND``, after the vehicle had climbed above ``params.airborne_altitude_m``. (The
    landed detector alone misses a short contact: it needs the vehicle to stay put.)
    """
    height_m = height_above_ground_m(rows)
    airborne = _first_airborne_index(rows, params)
    if airborne is None:
        return None
    flying = mission & ~np.isin(rows["phase_type"], ("takeoff", "land"))
    flying[:airborne] = False
    contact = flying & ((height_m <= params.ground_contact_altitude_m) | (rows["landed_state"] == "ON_GROUND"))
    found = np.flatnonzero(contact)
    return int(found[0]) if found.size else None


def climbs_back_after(rows: FlightRows, contact: int, mission: np.ndarray, params: MetricsParams) -> bool:
    """Whether the vehicle rose above ``params.airborne_altitude_m`` again after the ground contact
    at row ``contact``, before a land phase began (mission window rows only)."""
    after = mission.copy()
    after[: contact + 1] = False
    land = np.flatnonzero(after & (rows["phase_type"] == "land"))
    if land.size:
        after[land[0] :] = False
    return bool((height_above_ground_m(rows)[after] > params.airborne_altitude_m).any())
