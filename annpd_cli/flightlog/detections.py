"""summary.json's ``detection``, ``response`` and ``takeover``: what the flight found, did, and who took over.

From flight.csv's events (docs/contracts.md §5): ``failure_detected:<by>[:<motor>]`` (each
detector's first finding), ``failure_response:<action>`` and ``px4_takeover:<mode>``. A
detection's latency is measured from the failure when annpd knows when it came:

- a failure the mission scripted (the first ``motor_failure`` event, which annpd commanded): its
  mission time;
- a failure the built-in vehicle made happen unannounced: the line it wrote to its log when it
  happened (``vehicle.log`` beside flight.csv: ``sim: motor N ... (kind K) at t=<s> s, ...``,
  ``t`` its clock, the time base of ``time_boot_ms``; docs/contracts.md §2).

What annpd commanded (the summary's ``failure``: Table 1's row) and what it detected stay apart:
neither is computed from the other.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from annpd_cli.files import read_file_at_most
from annpd_cli.flightlog.reader import FlightRows

DETECTED_EVENT = "failure_detected"
RESPONSE_EVENT = "failure_response"
TAKEOVER_EVENT = "px4_takeover"
VEHICLE_LOG = "vehicle.log"
MAX_VEHICLE_LOG_BYTES = 16 << 20  # the vehicle writes a few lines per flight
_VEHICLE_FAILURE = re.compile(r"^sim: motor (\d+) .*\(kind (\w+)\) at t=(\d+(?:\.\d+)?) s", re.MULTILINE)


def vehicle_failures(log_dir: Path) -> list[dict[str, Any]]:
    """The failures the built-in vehicle logged in ``log_dir``'s vehicle.log, in order:
    ``{"motor", "kind", "vehicle_t_s"}``; none without the file."""
    try:
        data = read_file_at_most(log_dir / VEHICLE_LOG, MAX_VEHICLE_LOG_BYTES)
    except OSError:
        return []
    text = (data or b"").decode("utf-8", errors="replace")
    return [
        {"motor": int(motor), "kind": kind, "vehicle_t_s": float(t_s)}
        for motor, kind, t_s in _VEHICLE_FAILURE.findall(text)
    ]


def _mission_offset_s(rows: FlightRows) -> float | None:
    """Vehicle time (s) at mission time 0, from the first mission row; None before the mission."""
    mission = np.flatnonzero(rows["t_s"] >= 0.0)
    if not mission.size:
        return None
    first = int(mission[0])
    return float(rows["time_boot_ms"][first]) * 1e-3 - float(rows["t_s"][first])


def _failure_reference(
    rows: FlightRows, scripted: dict[str, Any] | None, logged: list[dict[str, Any]]
) -> dict[str, Any] | None:
    """The failure a detection is timed from: the vehicle's own log first (it is exact), else the
    mission's scripted failure; None when annpd knows of none."""
    offset_s = _mission_offset_s(rows)
    if logged and offset_s is not None:
        first = logged[0]
        return {**first, "t_s": first["vehicle_t_s"] - offset_s, "from": "vehicle log"}
    if scripted is not None:
        return {"motor": scripted["motor"], "t_s": scripted["t_s"], "from": "mission event"}
    return None


def detection_summary(
    rows: FlightRows, events: list[tuple[int, str]], scripted: dict[str, Any] | None, logged: list[dict[str, Any]]
) -> dict[str, Any] | None:
    """summary.json's ``detection``: the first detection (``t_s``, ``by``, ``motor``, ``latency_s``),
    the ``failure`` it is timed from, and every detector's first (``detectors``); None without one.

    ``events``: (row, token) of the log; ``scripted``: the summary's ``failure`` (None: nothing
    scripted); ``logged``: :func:`vehicle_failures`.
    """
    reference = _failure_reference(rows, scripted, logged)
    detectors = []
    for index, token in events:
        name, _, rest = token.partition(":")
        if name != DETECTED_EVENT:
            continue
        by, _, motor = rest.partition(":")
        t_s = float(rows["t_s"][index])
        detectors.append(
            {
                "by": by,
                "t_s": t_s,
                "motor": int(motor) if motor.isdecimal() else None,
                "latency_s": t_s - reference["t_s"] if reference is not None else None,
            }
        )
    if not detectors:
        return None
    return {**detectors[0], "failure": reference, "detectors": detectors}


def response_summary(rows: FlightRows, events: list[tuple[int, str]]) -> dict[str, Any] | None:
    """summary.json's ``response``: ``{"action", "t_s"}`` of the first ``failure_response``
    that changed the flight (a ``warn`` only if nothing else came), or None."""
    found = None
    for index, token in events:
        name, _, action = token.partition(":")
        if name == RESPONSE_EVENT and (found is None or found["action"] == "warn"):
            found = {"action": action, "t_s": float(rows["t_s"][index])}
    return found


def takeover_summary(rows: FlightRows, events: list[tuple[int, str]]) -> dict[str, Any] | None:
    """summary.json's ``takeover``: ``{"t_s", "mode"}`` when PX4 (or someone) took the vehicle
    out of OFFBOARD, or None."""
    for index, token in events:
        name, _, mode = token.partition(":")
        if name == TAKEOVER_EVENT:
            return {"t_s": float(rows["t_s"][index]), "mode": mode}
    return None
