"""Motor failures in the ESCs' telemetry (ESC_STATUS, ESC_INFO): each motor against the others.

A multirotor's motors turn the same propellers on the same battery, so in flight they agree on
how much current a given speed draws (the propeller's load: power ∝ rpm³) and none of them is at
rest while the others carry the vehicle. What a failure shows (docs/vehicle.md, "Motors and
ESCs"; PX4's own detector reads the same quantities, ``FailureDetector.cpp``):

- a motor that stops though commanded: rpm and current fall to zero while the others turn
  (``stopped``: rpm below :data:`STOPPED_RPM_FRACTION` of the others' median);
- a lost propeller: the motor spins up unloaded and draws only its no-load current
  (``unloaded``: current / rpm³ below :data:`UNLOADED_LOAD_FRACTION` of the others' median);
- an ESC that dies: it stops reporting (``silent``: ESC_INFO's online bit clears, or its last
  report is :data:`SILENT_AFTER_S` older than the others', PX4's ESC timeout).

The motor's command is not compared: SERVO_OUTPUT_RAW's unit is the output driver's (PWM
microseconds, DShot, 0..1000), which would need calibrating per vehicle, while the other motors
are a reference that needs none. A condition must hold :data:`HOLD_S` (two of PX4's 10 Hz
reports) in flight, with the others turning faster than :data:`MIN_RUNNING_RPM`; each motor is
judged only once it has reported a speed (as PX4 waits for a current).

Measured on the built-in vehicle (paper.toml, 5 m/s wind, light turbulence, the three
controllers): in fault-free flight each motor's rpm stays within 0.76-1.31 of the others' median
and its current / rpm³ within 0.98-1.02 of theirs; a stopped motor reads 0, one without its
propeller 0.02-0.04.
"""

from __future__ import annotations

from collections.abc import Sequence

from ...link.telemetry import EscReport
from .findings import Finding

STOPPED_RPM_FRACTION = 0.3
UNLOADED_LOAD_FRACTION = 0.5
SILENT_AFTER_S = 0.3  # PX4: an esc_report older than 300 ms has timed out
HOLD_S = 0.15
MIN_RUNNING_RPM = 1000.0


def _median(values: list[float]) -> float:
    ordered = sorted(values)
    middle = len(ordered) // 2
    return ordered[middle] if len(ordered) % 2 else 0.5 * (ordered[middle - 1] + ordered[middle])


def _load(report: EscReport) -> float:
    """Current per rpm³ (A / krpm³): what the propeller's load draws at that speed."""
    krpm = max(report.rpm, 1) / 1000.0
    return report.current_a / (krpm * krpm * krpm)


class EscCheck:
    """The ESC telemetry of the first ``motors`` ESCs, judged once per state sample (module docstring)."""

    def __init__(self, motors: int) -> None:
        self.motors = motors
        self._heard = [False] * motors  # reported a speed once
        self._since: list[float | None] = [None] * motors  # when its condition began
        self._reported = False

    def check(self, t_s: float, reports: Sequence[EscReport], in_air: bool) -> Finding | None:
        """At vehicle time ``t_s``: the first motor whose report has shown a failure for
        :data:`HOLD_S` (at once for an ESC gone offline or silent), once; ``reports`` by ESC number."""
        if self._reported or len(reports) < self.motors:
            return None
        reports = reports[: self.motors]
        for index, report in enumerate(reports):
            self._heard[index] = self._heard[index] or report.rpm > 0
        newest_us = max(report.time_us for report in reports)
        for index in range(self.motors):
            what = self._condition(index, reports, newest_us) if in_air and self._heard[index] else None
            if what is None:
                self._since[index] = None
                continue
            since = self._since[index]
            if since is None:
                self._since[index] = since = t_s
            if what.startswith(("offline", "silent")) or t_s - since >= HOLD_S:  # silence is timed already
                self._reported = True
                return Finding(index + 1, f"ESC {index + 1} {what}")
        return None

    def _condition(self, index: int, reports: Sequence[EscReport], newest_us: int) -> str | None:
        """What is wrong with ESC ``index``'s report against the others', in words, or None."""
        report = reports[index]
        if not report.online:
            return "offline (ESC_INFO)"
        if newest_us - report.time_us > SILENT_AFTER_S * 1e6:
            return f"silent for {(newest_us - report.time_us) / 1e6:.2f} s"
        others = [other for number, other in enumerate(reports) if number != index]
        others_rpm = _median([float(other.rpm) for other in others])
        if others_rpm < MIN_RUNNING_RPM:
            return None
        if report.rpm < STOPPED_RPM_FRACTION * others_rpm:
            return f"stopped: {report.rpm} rpm, the others {others_rpm:.0f}"
        others_load = _median([_load(other) for other in others])
        if _load(report) < UNLOADED_LOAD_FRACTION * others_load:
            return f"unloaded (a lost propeller?): {report.current_a:.1f} A at {report.rpm} rpm"
        return None
