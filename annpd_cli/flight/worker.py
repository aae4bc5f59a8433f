"""A warm worker: one process that flies ``annpd fly`` command lines one after another.

A study's flight as its own ``annpd fly`` process (``job.run_flight_job``) pays two Python
start-ups (annpd's and its vehicle's: numpy, pymavlink, rich, typer) for a lockstep loop that is
often shorter. A :class:`FlightWorker` instead starts ``python -m annpd_cli.flight.worker_process``
once:
that process keeps its imports and its vehicle (``builtin_vehicle.keep_vehicles_warm``: the
vehicle serves one command line after another, each from a fresh boot state) and flies each
:class:`~annpd_cli.flight.job.FlightJob` in itself, as ``annpd fly`` would (``cli.run_command``):
the same options, its own ports, log folder and summary, the same exit status.

The protocol, one JSON line each way: the worker reads a job's ``annpd`` arguments on stdin and
answers ``{"returncode": N, "stdout": ..., "stderr": ...}`` with what that flight printed. A
worker that dies (a crash) or is cancelled costs the flight it was flying: the flight comes back
with an error and the next one starts a new worker. ``annpd fly`` itself never uses one.
"""

from __future__ import annotations

import contextlib
import json
import signal
import subprocess
import sys
import tempfile
import threading
import time
from typing import IO

from annpd_cli.flight.job import CANCEL_GRACE_S, POLL_S, FlightJob, FlightResult, flight_result, newest_log_dir
from annpd_cli.flight.processes import LineReader, stop_process

WORKER_COMMAND = [sys.executable, "-m", "annpd_cli.flight.worker_process"]  # its other side


class FlightWorker:
    """The parent's side of one warm worker process; started at its first flight, replaced after a
    flight that crashed it or was cancelled. Not thread-safe: one flight at a time."""

    def __init__(self) -> None:
        self._process: subprocess.Popen[bytes] | None = None
        self._stderr: IO[bytes] | None = None
        self._stdout = LineReader()

    def run(self, job: FlightJob, cancel: threading.Event | None = None) -> FlightResult:
        """Fly ``job`` in the worker and wait for it; never raises for a failed flight. ``cancel``
        works as in ``run_flight_job``: SIGINT (the flight lands), SIGKILL after ``CANCEL_GRACE_S``."""
        process = self._started()
        try:
            assert process.stdin is not None  # stdin=PIPE
            process.stdin.write(json.dumps([str(arg) for arg in job.command()[3:]]).encode() + b"\n")
            process.stdin.flush()
            line, cancelled = self._answer(process, cancel)
        except BaseException:
            self.close(signal.SIGINT)
            raise
        if line is None:
            error = "cancelled" if cancelled else self._death(process)
            self.close(signal.SIGINT)
            return FlightResult(job, None, newest_log_dir(job.log_root), error, process.returncode or 1)
        if cancelled:
            self.close(signal.SIGINT)  # what the interruption left behind goes with it
        answer = json.loads(line)
        return flight_result(job, answer["returncode"], answer["stdout"], answer["stderr"])

    def _started(self) -> subprocess.Popen[bytes]:
        if self._process is None or self._process.poll() is not None:
            self.close()
            self._stderr = tempfile.TemporaryFile()  # noqa: SIM115 (held as long as the worker)
            self._process = subprocess.Popen(
                WORKER_COMMAND, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr
            )
            self._stdout = LineReader()
        return self._process

    def _answer(self, process: subprocess.Popen[bytes], cancel: threading.Event | None) -> tuple[bytes | None, bool]:
        """The worker's answer line (None: it died first) and whether the flight was cancelled."""
        cancelled_at: float | None = None
        while True:
            line = self._stdout.read_line(process, time.monotonic() + POLL_S)
            if line is not None or process.poll() is not None:
                return line, cancelled_at is not None
            if cancelled_at is None and cancel is not None and cancel.is_set():
                process.send_signal(signal.SIGINT)
                cancelled_at = time.monotonic()
            elif cancelled_at is not None and time.monotonic() - cancelled_at > CANCEL_GRACE_S:
                process.kill()

    def _death(self, process: subprocess.Popen[bytes]) -> str:
        """Why the worker ended mid-flight: its last stderr line, else its exit status."""
        status = process.wait()
        said: list[str] = []
        if self._stderr is not None:
            self._stderr.seek(0)
            said = self._stderr.read().decode(errors="replace").strip().splitlines()
        return f"the flight's worker died ({said[-1] if said else f'exit status {status}'})"

    def close(self, signal_number: int = signal.SIGTERM) -> None:
        """End the worker (end of input; ``signal_number`` and then SIGKILL if it does not go)."""
        process, self._process = self._process, None
        if process is not None:
            with contextlib.suppress(OSError):
                assert process.stdin is not None
                process.stdin.close()
            try:
                process.wait(CANCEL_GRACE_S if signal_number == signal.SIGTERM else 0.0)
            except subprocess.TimeoutExpired:
                stop_process(process, signal_number, CANCEL_GRACE_S)
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
