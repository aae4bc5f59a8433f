"""One flight as a child process: ``annpd fly --speed max --json`` on its own built-in vehicle.

A :class:`FlightJob` is plain, picklable data; :func:`run_flight_job` flies it and returns a
:class:`FlightResult`; :func:`run_flight_jobs` flies many in parallel. Every flight is a separate
``annpd fly`` process with its own built-in vehicle and ports (the instance is claimed by binding
its client port, so parallel flights never share one), so a flight that crashes, hangs up or is
killed takes nothing else with it. ``annpd compare`` uses these, and so do the engines of
``annpd sweep`` and ``annpd tune`` (``annpd_cli.study``). A flight cancelled (Ctrl-C, a study
stopped) is sent SIGINT, as a terminal would: ``annpd fly`` lands, stops its vehicle and exits.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from annpd_cli.flight.processes import stop_process


@dataclass(frozen=True, slots=True)
class FlightJob:
    """What one ``annpd fly`` child process is asked to fly.

    Attributes:
        mission_path: the mission file.
        controller: the controller's name (``annpd``, ``pid``, ``fcu``, a plug-in's).
        seed: the vehicle seed (``--seed``: wind, turbulence, sensor noise).
        log_root: the folder the flight's log folder is made in (``--log-dir``); one per job, so
            that the job's log folder is the newest one in it.
        speed: the built-in vehicle's ``--speed``: ``"max"`` (lockstep), ``"N"`` or ``"1"``.
        gains_path: a ``--gains`` file, or None for the default gains.
        controller_ref: what the child's ``--controller`` loads the controller by when its name
            alone does not (``MODULE:CLASS``, an absolute ``FILE.py:CLASS``); None: the name.
    """

    mission_path: Path
    controller: str
    seed: int
    log_root: Path
    speed: str = "max"
    gains_path: Path | None = None
    controller_ref: str | None = None

    def command(self) -> list[str]:
        """The child's command line (this Python, ``-m annpd_cli fly ... --quiet --json``)."""
        command = [
            sys.executable,
            "-m",
            "annpd_cli",
            "fly",
            str(self.mission_path),
            "--controller",
            self.controller_ref or self.controller,
            "--seed",
            str(self.seed),
            "--speed",
            self.speed,
            "--log-dir",
            str(self.log_root),
            "--quiet",
            "--json",
        ]
        if self.gains_path is not None:
            command += ["--gains", str(self.gains_path)]
        return command


@dataclass(frozen=True, slots=True)
class FlightResult:
    """What one flight produced.

    Attributes:
        job: the job flown.
        summary: its ``summary.json`` as printed by ``--json``, or None when it printed none (the
            flight never began, or the process died).
        log_dir: its log folder (the newest folder with a ``flight.csv`` in ``job.log_root``), or
            None when none was made.
        error: the last line of its stderr when it exited non-zero (``"exit status N"`` when it
            said nothing), else None. A flight that ran but did not complete exits 1 and has both
            a summary and an error.
        returncode: the child's exit status (``annpd fly``'s: 1 the flight did not succeed, 3 the
            link was lost, 130 interrupted; negative: killed by that signal).
    """

    job: FlightJob
    summary: dict[str, Any] | None
    log_dir: Path | None
    error: str | None
    returncode: int = 0


POLL_S = 0.25  # how often a running flight looks at its cancel event
CANCEL_GRACE_S = 10.0  # from SIGINT to SIGKILL: landing and stopping the vehicle take a few seconds


def run_flight_job(job: FlightJob, cancel: threading.Event | None = None) -> FlightResult:
    """Fly ``job`` in a child process and wait for it; never raises for a failed flight.

    When ``cancel`` is set the child gets SIGINT (and SIGKILL after ``CANCEL_GRACE_S``); it then
    prints no summary, so the result has none. An exception here (KeyboardInterrupt in a worker)
    stops the child the same way before it propagates.
    """
    with subprocess.Popen(
        job.command(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True
    ) as process:
        cancelled_at: float | None = None
        try:
            while True:
                try:
                    stdout, stderr = process.communicate(timeout=POLL_S)
                    break
                except subprocess.TimeoutExpired:
                    if cancelled_at is None and cancel is not None and cancel.is_set():
                        process.send_signal(signal.SIGINT)
                        cancelled_at = time.monotonic()
                    elif cancelled_at is not None and time.monotonic() - cancelled_at > CANCEL_GRACE_S:
                        process.kill()
        except BaseException:
            stop_process(process, signal.SIGINT, CANCEL_GRACE_S)
            raise
    return flight_result(job, process.returncode, stdout, stderr)


def flight_result(job: FlightJob, returncode: int, stdout: str, stderr: str) -> FlightResult:
    """The result of ``job`` from what its ``annpd fly`` printed and its exit status."""
    error = None
    if returncode != 0:
        error = (stderr.strip().splitlines() or [f"exit status {returncode}"])[-1]
    return FlightResult(job, _last_json_object(stdout), newest_log_dir(job.log_root), error, returncode)


def run_flight_jobs(
    jobs: Sequence[FlightJob], workers: int, on_done: Callable[[FlightResult], None] | None = None
) -> list[FlightResult]:
    """Fly ``jobs``, up to ``workers`` (at least 1) at a time; the results in the order of ``jobs``.

    ``on_done(result)`` is called for each result in that order, as soon as it and every earlier
    one is in (a progress bar). On KeyboardInterrupt the flights not begun are dropped, those in
    progress cancelled (``run_flight_job``), and the interrupt propagates once they have ended.
    """
    results: list[FlightResult] = []
    cancel = threading.Event()
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = [pool.submit(run_flight_job, job, cancel) for job in jobs]
        try:
            for future in futures:
                result = future.result()
                results.append(result)
                if on_done is not None:
                    on_done(result)
        except KeyboardInterrupt:
            cancel.set()
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    return results


def _last_json_object(stdout: str) -> dict[str, Any] | None:
    """The JSON object on the last line of ``stdout``, or None."""
    lines = stdout.strip().splitlines()
    if not lines:
        return None
    try:
        value = json.loads(lines[-1])
    except json.JSONDecodeError:
        return None
    return value if isinstance(value, dict) else None


def newest_log_dir(log_root: Path) -> Path | None:
    """The last (by name: the UTC stamp) folder in ``log_root`` that holds a ``flight.csv``."""
    if not log_root.is_dir():
        return None
    logs = sorted(path for path in log_root.glob("*") if (path / "flight.csv").is_file())
    return logs[-1] if logs else None
