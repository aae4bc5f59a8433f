"""summary.json: the verdict and metrics of one flight, recomputed from flight.csv + meta.json.

``params`` below is :func:`build_summary`'s :class:`~annpd_cli.flightlog.metrics.MetricsParams`.

Verdicts:

- ``landed``: the log shows touchdown (``metrics.touchdown_index``: the vehicle at the ground
  in the land phase, or the ``touchdown`` event, whichever comes first); ``duration_s`` is
  its mission time.
- ``ground_contact``: the first *unplanned* ground contact, the vehicle meeting the ground
  outside the takeoff and land phases (``metrics.ground_contact_index``): ``{"t_s", "phase",
  "phase_type", "descent_mps"}`` with the fastest descent in ``params.crash_window_s`` before
  it; None when it never did. (The ``ground_contact`` *event* of flight.csv is the land
  phase's planned contact, which this does not report; the key keeps its name for readers.)
- ``crashed``: a ground contact or a touchdown after a descent faster than
  ``params.crash_descent_mps`` within ``params.crash_window_s``; a ground contact after which
  the vehicle does not climb back above ``params.airborne_altitude_m`` before the land phase;
  or touchdown in a phase that is not ``land`` (the vehicle settled on the ground before its
  planned descent). ``crash_reason`` says which, else None. A slower ground contact from
  which the vehicle climbs back is reported in ``ground_contact`` but is not a crash.
- ``completed``: landed, touchdown in the plan's last phase (meta.json's ``phases``: the plan
  flown, a failure's response included), a disarmed row at or after touchdown, no ``geofence``,
  ``controller_fault`` or ``px4_takeover`` event (``metrics.ABORT_EVENTS``), and not crashed. A
  touchdown where PX4's failsafe landed the vehicle, outside a land phase, is no crash.
- ``controller_fault``: present only when the control step's guard stopped the controller (its
  ``controller_fault:<step>`` event): ``{"step", "t_s", "reason"}``, the reason from that row's
  ``fault``. The autopilot then landed the vehicle where it was, so coming down or touching down
  outside the land phase after it is no crash (the descent rule still holds).

Metrics, over the mission window (t = 0 to touchdown; see ``annpd_cli.flightlog.metrics``):
``tracking`` (``tracking_metrics``), ``max_speed_mps`` (horizontal speed of the estimate),
``max_accel_mps2`` (``acceleration_mps2`` with ``params.accel_window_s``), ``landing``
(touchdown position vs meta's ``landing_target_ne_m``, horizontal distance; ``fallback``: the
mode the flight loop fell back to when touchdown did not come in time, e.g. ``"AUTO.LAND"``,
from its ``landing_fallback:<mode>`` event, else None: such a flight still completes),
``failure`` (the first ``motor_failure`` event, a failure annpd commanded: ``altitude_drop_m``
per ``metrics.altitude_drop_m``, ``mean_error_after_m`` = mean Euclidean error from the failure to
its restore or touchdown; None when nothing failed), ``detection``, ``response`` and ``takeover``
(what the failure monitor found, what the mission did, whether PX4 took over:
``annpd_cli.flightlog.detections``), ``phases`` (the time span and mean Euclidean error of each phase
as flown; ``t_end_s`` is when the next phase began), ``events`` (every event token with its
mission time, null before t = 0). Values that cannot be computed (e.g. a log killed before
t = 0) are null, and so is any that comes out NaN or infinite from the log's numbers (JSON has
neither).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from annpd_cli.flightlog.columns import CONTROLLER_FAULT_EVENT
from annpd_cli.flightlog.detections import detection_summary, response_summary, takeover_summary, vehicle_failures
from annpd_cli.flightlog.meta import load_meta_json
from annpd_cli.flightlog.metrics import (
    ABORT_EVENTS,
    DEFAULT_METRICS_PARAMS,
    LANDING_FALLBACK_EVENT,
    FailureSegment,
    MetricsParams,
    acceleration_mps2,
    altitude_drop_m,
    climbs_back_after,
    descent_before_mps,
    events,
    failure_segment,
    ground_contact_index,
    ground_speed_mps,
    mission_mask,
    touchdown_index,
    tracking_metrics,
    vehicle_time_s,
)
from annpd_cli.flightlog.reader import FlightRows, read_flight_csv
from annpd_cli.flightlog.writer import FLIGHT_CSV, META_JSON


def read_meta(log_dir: Path | str) -> dict[str, Any]:
    """The meta.json of a log directory (see ``FlightLog.create`` for its keys), checked as
    ``flightlog.meta`` says (raises :class:`FlightLogError` naming meta.json and the key)."""
    return load_meta_json(Path(log_dir) / META_JSON)


def build_summary(
    log_dir: Path | str,
    params: MetricsParams = DEFAULT_METRICS_PARAMS,
    rows: FlightRows | None = None,
) -> dict[str, Any]:
    """Recompute the summary of the flight logged in ``log_dir``: its verdicts and metrics (the
    module docstring says what each is).

    ``rows``: the log's flight.csv rows if already at hand (``FlightLog.rows_written`` of the flight
    just flown), else it is read.
    """
    log_dir = Path(log_dir)
    meta = read_meta(log_dir)
    if rows is None:
        rows = read_flight_csv(log_dir / FLIGHT_CSV)
    touchdown = touchdown_index(rows, params)
    mission = mission_mask(rows, touchdown)
    mission_rows = np.flatnonzero(mission)
    err_m = rows.vector("err_")
    failure = failure_segment(rows, mission) if mission_rows.size else None

    speed_mps = ground_speed_mps(rows)[mission]
    accel_mps2 = acceleration_mps2(vehicle_time_s(rows), rows.vector("est_v", "_mps"), params.accel_window_s)[mission]
    contact = ground_contact_index(rows, mission, params)
    all_events = events(rows)
    fault = _controller_fault(rows, all_events)
    takeover = takeover_summary(rows, all_events)
    crash_reason = _crash_reason(rows, mission, touchdown, contact, params, fault is not None or takeover is not None)
    n_phases = len(meta["phases"])
    completed = _completed(rows, touchdown, crash_reason, n_phases, all_events)
    scripted = _failure(rows, failure, mission, err_m, params)
    summary = {
        "mission": meta["mission"],
        "controller": meta["controller"],
        "seed": meta["seed"],
        "vehicle": meta["vehicle"],
        "completed": bool(completed),
        "landed": touchdown is not None,
        "crashed": crash_reason is not None,
        "crash_reason": crash_reason,
        "ground_contact": _ground_contact(rows, contact, params),
        "duration_s": float(rows["t_s"][mission_rows[-1]]) if mission_rows.size else 0.0,
        "tracking": tracking_metrics(err_m[mission]),
        "max_speed_mps": _max_or_none(speed_mps),
        "max_accel_mps2": _max_or_none(accel_mps2),
        "landing": _landing(rows, touchdown, meta["landing_target_ne_m"], all_events),
        "failure": scripted,
        "detection": detection_summary(rows, all_events, scripted, vehicle_failures(log_dir)),
        "response": response_summary(rows, all_events),
        "takeover": takeover,
        "phases": _phases(rows, mission_rows, err_m, meta["phases"]),
        "events": [{"t_s": _finite_or_none(rows["t_s"][index]), "event": token} for index, token in all_events],
        "rows": rows.n_rows,
        "truncated": rows.truncated,
        "log_dir": str(log_dir),
        "metrics_params": dataclasses.asdict(params),
    }
    if fault is not None:
        summary["controller_fault"] = fault
    return _json_safe(summary)


def _controller_fault(rows: FlightRows, all_events: list[tuple[int, str]]) -> dict[str, Any] | None:
    """The ``controller_fault`` object of summary.json (module docstring), or None."""
    for index, token in all_events:
        name, _, step = token.partition(":")
        if name == CONTROLLER_FAULT_EVENT:
            return {
                "step": int(step) if step.isdecimal() else None,
                "t_s": _finite_or_none(rows["t_s"][index]),
                "reason": str(rows["fault"][index]),
            }
    return None


def _completed(
    rows: FlightRows, touchdown: int | None, crash_reason: str | None, n_phases: int, all_events: list[tuple[int, str]]
) -> bool:
    """The ``completed`` verdict (module docstring)."""
    return (
        touchdown is not None
        and crash_reason is None
        and int(rows["phase"][touchdown]) == n_phases
        and not rows["armed"][touchdown:].all()
        and not any(token.partition(":")[0] in ABORT_EVENTS for _, token in all_events)
    )


def _crash_reason(
    rows: FlightRows,
    mission: np.ndarray,
    touchdown: int | None,
    contact: int | None,
    params: MetricsParams,
    handed_over: bool,
) -> str | None:
    """Why the flight counts as crashed (see ``build_summary``), or None; ``handed_over``: the
    autopilot flew the end of the flight (it landed the vehicle after a controller fault, or PX4's
    failsafe landed it where it chose): a touchdown in any phase is then planned."""
    limit = f"(limit {params.crash_descent_mps} m/s)"
    if contact is not None:
        phase = f"phase {int(rows['phase'][contact])} ({rows['phase_type'][contact]})"
        where = f"in {phase} at t = {rows['t_s'][contact]:.2f} s"
        descent_mps = descent_before_mps(rows, contact, params.crash_window_s)
        if descent_mps is not None and descent_mps > params.crash_descent_mps:
            return f"hit the ground {where}, descending at {descent_mps:.2f} m/s {limit}"
        if not handed_over and not climbs_back_after(rows, contact, mission, params):
            return f"came down {where} and did not climb back"
    if touchdown is None:
        return None
    phase_type = str(rows["phase_type"][touchdown])
    if phase_type != "land" and not handed_over:
        return f"touchdown in phase {int(rows['phase'][touchdown])} ({phase_type or 'none'}), not in a land phase"
    descent_mps = descent_before_mps(rows, touchdown, params.crash_window_s)
    if descent_mps is not None and descent_mps > params.crash_descent_mps:
        return f"descending at {descent_mps:.2f} m/s just before touchdown {limit}"
    return None


def _ground_contact(rows: FlightRows, contact: int | None, params: MetricsParams) -> dict[str, Any] | None:
    """The ``ground_contact`` object of summary.json (``metrics.ground_contact_index``), or None."""
    if contact is None:
        return None
    return {
        "t_s": float(rows["t_s"][contact]),
        "phase": int(rows["phase"][contact]),
        "phase_type": str(rows["phase_type"][contact]),
        "descent_mps": descent_before_mps(rows, contact, params.crash_window_s),
    }


def _landing(
    rows: FlightRows, touchdown: int | None, target_ne_m: list[float] | None, all_events: list[tuple[int, str]]
) -> dict[str, Any]:
    """Touchdown position (north, east, m) against the landing target; error = horizontal distance;
    the fallback mode, if the flight loop fell back to one."""
    position = None if touchdown is None else [float(rows["est_x_m"][touchdown]), float(rows["est_y_m"][touchdown])]
    error_m = None
    if position is not None and target_ne_m is not None:
        error_m = float(np.hypot(position[0] - target_ne_m[0], position[1] - target_ne_m[1]))
    fallback = None
    for _, token in all_events:
        name, _, mode = token.partition(":")
        if name == LANDING_FALLBACK_EVENT:
            fallback = mode
            break
    return {
        "target": target_ne_m,
        "position": position,
        "error_m": error_m,
        "fallback": fallback,
    }


def _failure(
    rows: FlightRows, failure: FailureSegment | None, mission: np.ndarray, err_m: np.ndarray, params: MetricsParams
) -> dict[str, Any] | None:
    """The ``failure`` object of summary.json, or None when no motor failed."""
    if failure is None:
        return None
    after = tracking_metrics(
        err_m[failure.start_index : failure.end_index][mission[failure.start_index : failure.end_index]]
    )
    return {
        "motor": failure.motor,
        "t_s": failure.t_s,
        "restore_t_s": failure.restore_t_s,
        "altitude_drop_m": altitude_drop_m(rows, failure, mission, params.failure_window_s),
        "mean_error_after_m": after["mean_error_m"],
    }


def _phases(
    rows: FlightRows, mission_rows: np.ndarray, err_m: np.ndarray, planned: list[dict[str, Any]]
) -> list[dict[str, Any]]:
    """Per flown phase: index, type, start/end mission time, mean Euclidean error, planned times."""
    if mission_rows.size == 0:
        return []
    phase = rows["phase"][mission_rows]
    t_s = rows["t_s"]
    result = []
    # Not np.unique: it loads numpy.ma (20 ms at the end of every flight) to ask whether the array is masked.
    for number in sorted(set(phase[phase >= 1].tolist())):
        in_phase = mission_rows[phase == number]
        after = mission_rows[mission_rows > in_phase[-1]]
        plan = planned[number - 1] if number <= len(planned) else {}
        result.append(
            {
                "index": int(number),
                "type": str(rows["phase_type"][in_phase[0]]),
                "t_start_s": float(t_s[in_phase[0]]),
                "t_end_s": float(t_s[after[0]] if after.size else t_s[in_phase[-1]]),
                "mean_error_m": tracking_metrics(err_m[in_phase])["mean_error_m"],
                "planned_t_start_s": plan.get("t_start_s"),
                "planned_t_end_s": plan.get("t_end_s"),
            }
        )
    return result


def _json_safe(value: Any) -> Any:
    """``value`` (nested dicts and lists) with every NaN or infinite float replaced by None."""
    if isinstance(value, dict):
        return {key: _json_safe(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_json_safe(item) for item in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _finite_or_none(value: float) -> float | None:
    """``value`` as a float, or None when it is NaN (an empty field: JSON has no NaN)."""
    return float(value) if np.isfinite(value) else None


def _max_or_none(values: np.ndarray) -> float | None:
    """The largest finite value, or None when there is none."""
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else None
