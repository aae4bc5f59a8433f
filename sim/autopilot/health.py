"""PX4's health and arming report for the motors: the checks, their events and legacy STATUSTEXTs.

As PX4's ``src/modules/commander/HealthAndArmingChecks`` (``HealthAndArmingChecks.cpp``,
``Common.cpp`` ``Report``, ``checks/escCheck.cpp``, ``checks/failureDetectorCheck.cpp``) of
2026-03, for the checks this vehicle models:

- ESC telemetry (``escCheck``): with a sample younger than 700 ms the motors/ESCs component is
  present; an ESC that is offline is a health failure "ESC {n} offline" (it blocks arming only
  with COM_ARM_CHK_ESCS); with COM_ARM_CHK_ESCS and no telemetry 5 s after boot, "ESC telemetry
  missing" (blocks arming).
- the failure detector (``failureDetectorCheck``): its motor flag is the health failure "Motor
  failure detected", blocking arming in every mode.

The checks run at 10 Hz and at once when the motor flag changes (Commander runs them on a status
change). A report goes out only when the
results differ from the previous run's, at most every 2 s (a difference in between waits for the
next report) or at once when forced (an arming request): the arming summary event, each failure's
event, the health summary event, and each failure's legacy STATUSTEXT (PX4 runs the checks a
second time to print those). Pure: it writes into the autopilot's :class:`~sim.autopilot.state.Report`.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot import events
from sim.autopilot.events import Log
from sim.autopilot.state import Report
from sim.physics.motors import EscReport

MOTORS_ESCS_INDEX = 8  # health_component_t motors_escs = 1 << 8
MOTORS_ESCS = 1 << MOTORS_ESCS_INDEX
#: health_component_t bits of the sensors and systems the vehicle has (PX4 SITL reports these):
#: absolute_pressure, gps, battery, communication_links, local_position_estimate, magnetometer,
#: accel, gyro.
PRESENT_WITHOUT_MOTORS = 0x3802180A
ALL_MODES = 0xFFFFFFFF  # NavModes::All
REPORT_INTERVAL_US = 2_000_000  # Report's minimum reporting interval
CHECK_INTERVAL_US = 100_000  # Commander runs the checks every 100 ms (and on a status change)
ESC_DATA_TIMEOUT_US = 700_000  # escCheck: telemetry older than this is missing
TELEMETRY_MISSING_AFTER_US = 5_000_000  # escCheck waits this long after boot for the ESCs
_CRITICAL_LEVELS = events.log_levels(Log.CRITICAL)
_PROTOCOL_LEVELS = events.log_levels(Log.PROTOCOL)
_CRITICAL = mavlink.MAV_SEVERITY_CRITICAL


class HealthChecks:
    """The checks above; :meth:`run` each commander tick, then read :attr:`error`, :attr:`present`
    and :meth:`can_arm`.

    ``report`` receives the events and texts.
    """

    def __init__(self, report: Report) -> None:
        self._report = report
        self._next_check_us = 0
        self._last_report_us = 0
        self._unreported = False
        self._results: tuple[object, ...] = ()
        self._motor_failure = False
        #: health_component_t bits present / in error at the last check.
        self.present = PRESENT_WITHOUT_MOTORS
        self.error = 0
        #: navigation_mode_group_t bits a health failure keeps from arming.
        self.arming_blocked = 0

    def due(self, now_us: int, motor_failure: bool) -> bool:
        """Whether :meth:`run` would check now: 100 ms after the last check, or the motor flag changed."""
        return now_us >= self._next_check_us or motor_failure != self._motor_failure

    def can_arm(self, can_run: int) -> int:
        """The modes (navigation_mode_group_t bits) the vehicle may arm in, of those that can run."""
        return can_run & ~self.arming_blocked

    def run(
        self,
        now_us: int,
        armed: bool,
        can_run: int,
        esc_reports: tuple[EscReport, ...] | None,
        motor_failure: bool,
        escs_required: bool,
        force: bool = False,
    ) -> None:
        """Run the checks if due: every 100 ms, at once when the motor flag changed, and with
        ``force`` (an arming request) at once with a report whatever changed.

        ``esc_reports``: each ESC's latest report in motor order, None without ESC telemetry;
        ``motor_failure``: the failure detector's motor flag; ``escs_required``: COM_ARM_CHK_ESCS;
        ``can_run``: the modes (navigation_mode_group_t bits) that can run now.
        """
        if not (force or self.due(now_us, motor_failure)):
            return
        self._motor_failure = motor_failure
        self._next_check_us = now_us + CHECK_INTERVAL_US
        failures: list[tuple[int, bytes]] = []  # (event id, arguments)
        texts: list[str] = []
        present = PRESENT_WITHOUT_MOTORS
        error = 0
        blocked = 0
        newest_us = -1 if esc_reports is None else max(r.timestamp_us for r in esc_reports)
        if esc_reports is not None and now_us - newest_us < ESC_DATA_TIMEOUT_US:
            present |= MOTORS_ESCS
            offline = [n + 1 for n, r in enumerate(esc_reports) if not r.online]
            if offline:
                error |= MOTORS_ESCS
                if escs_required:
                    blocked = ALL_MODES
                failures += [
                    (events.ESC_OFFLINE, events.health_failure_arguments(ALL_MODES, MOTORS_ESCS_INDEX, n))
                    for n in offline
                ]
                names = "".join(f"ESC{n} " for n in offline)
                texts.append(f"{names}offline. {'Land now!' if armed else ''}\t")
        elif escs_required and now_us > TELEMETRY_MISSING_AFTER_US:
            error |= MOTORS_ESCS
            blocked = ALL_MODES
            failures.append(
                (events.ESC_TELEMETRY_MISSING, events.health_failure_arguments(ALL_MODES, MOTORS_ESCS_INDEX))
            )
            texts.append("Preflight Fail: ESC telemetry missing")
        if motor_failure:
            error |= MOTORS_ESCS
            blocked = ALL_MODES
            failures.append((events.MOTOR_FAILURE, events.health_failure_arguments(ALL_MODES, MOTORS_ESCS_INDEX)))
            texts.append("Preflight Fail: Motor failure detected")
        self.present, self.error, self.arming_blocked = present, error, blocked
        results = (present, error, can_run & ~blocked, can_run, tuple(failures))
        changed = results != self._results
        self._results = results
        if now_us < self._last_report_us + REPORT_INTERVAL_US and not force:
            self._unreported = self._unreported or changed
            return
        if not (changed or self._unreported or force):
            return
        self._last_report_us = now_us
        self._unreported = False
        report = self._report
        time_ms = now_us // 1000
        # PX4 logs the legacy texts as it runs the checks a second time, before sending the events.
        for text in texts:
            report.text(_CRITICAL, text)
        summary = events.arming_summary_arguments(0, 0, can_run & ~blocked, can_run)
        report.event(events.ARMING_CHECK_SUMMARY, _PROTOCOL_LEVELS, summary, time_ms)
        for event_id, arguments in failures:
            report.event(event_id, _CRITICAL_LEVELS, arguments, time_ms)
        report.event(
            events.HEALTH_SUMMARY, _PROTOCOL_LEVELS, events.health_summary_arguments(present, error, 0), time_ms
        )
