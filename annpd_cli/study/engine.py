"""Where a study's flights run: one interface (``Engine``), a local process pool here, Ray in
``ray_engine``; ``engine_choice.make_engine`` picks one for ``--jobs`` and ``--ray``.

A flight of a study is plain data (``StudyFlight``: its mission bundle, controller, seed, gains
text) that pickles to any worker; ``fly_study_flight`` flies it there as ``annpd fly --speed max``
with its own built-in vehicle, ports and log folder. By default in a warm worker
(``annpd_cli.flight.worker``: one process that keeps its imports and its vehicle process across
flights; one per slot); with ``ANNPD_STUDY_WORKERS=cold`` as a fresh child process pair per flight
(``annpd_cli.flight.job``), as ``annpd compare`` flies one, the same results bit for bit at about
a third of the speed. The engine only decides where. Each flight's summary comes back to
the caller (``FlownFlight``); its log folder is made under the study's output folder when the
worker can write there, else under the worker's temporary folder (a Ray node then sends it to the
caller, ``ray_engine``), and the result names the host and the path.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import hashlib
import json
import os
import socket
import tempfile
import threading
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from annpd_cli.flight.job import FlightJob, FlightResult, run_flight_job
from annpd_cli.flight.worker import FlightWorker
from annpd_cli.study.bundle import MissionBundle
from annpd_cli.study.files import write_text_atomically

FLIGHT_ABORTED = 1
"""``annpd fly``'s exit status for a flight that did not succeed (cli.EXIT_FAILED)."""

WORKERS_ENV = "ANNPD_STUDY_WORKERS"
"""Environment variable: ``cold`` flies every study flight as a fresh process pair; else warm workers."""

FlightRunner = Callable[[FlightJob, threading.Event | None], FlightResult]
"""Flies one job and waits for it: ``run_flight_job`` or a warm worker's ``FlightWorker.run``."""


def warm_workers() -> bool:
    """True unless ``ANNPD_STUDY_WORKERS=cold`` asks for a fresh process pair per flight."""
    return os.environ.get(WORKERS_ENV, "warm") != "cold"


class EngineError(RuntimeError):
    """An engine that cannot start (no Ray; ``ray_engine`` has the cluster's errors); the message is one line."""


@dataclass(frozen=True, slots=True)
class StudyFlight:
    """One flight of a study or a tune, as plain data.

    Attributes:
        tag: the caller's name for it (unique within a run; returned with the result).
        mission: the mission to fly, after the grid's overrides.
        controller: the controller's name (``annpd``, ``pid``, ``fcu``, a plug-in's).
        seed: the vehicle seed.
        gains_toml: the controller's gains file text, or None for its defaults.
        out_dir: the study's output folder on the caller (absolute).
        log_subdir: where under the output folder the flight's log folder goes (relative).
        study_name: names the temporary folder of a worker that cannot write to ``out_dir``.
        controller_ref: how the worker's ``annpd fly`` loads the controller when its name alone
            does not (``FlightJob.controller_ref``): the worker must reach it (docs/writing-a-controller.md,
            "On a cluster").
    """

    tag: str
    mission: MissionBundle
    controller: str
    seed: int
    gains_toml: str | None
    out_dir: str
    log_subdir: str
    study_name: str
    controller_ref: str | None = None


@dataclass(frozen=True, slots=True)
class FlownFlight:
    """What came back from a flight: its ``summary`` (None when it printed none: it never flew,
    was cancelled or its worker was lost), ``error`` (the child's last stderr line when it exited
    non-zero, or why the worker failed), the ``host`` that flew it (with a Ray cluster's node id:
    ``HOST/NODE``) and its ``log_dir`` there; ``log_archive``: the log folder itself, packed
    (``ray_engine.pack_log_dir``), on its way from a node that could not write the output folder."""

    flight: StudyFlight
    summary: dict[str, Any] | None
    error: str | None
    host: str
    log_dir: str | None
    log_archive: bytes | None = None


def fly_study_flight(
    flight: StudyFlight, cancel: threading.Event | None = None, runner: FlightRunner = run_flight_job
) -> FlownFlight:
    """Fly ``flight`` here: write its mission (and gains) files, run ``annpd fly`` on them with
    ``runner`` (a fresh process, or a warm worker's), wait.

    Never raises for a failed flight (files that cannot be written are its error too); ``cancel``
    stops it (``run_flight_job``).
    """
    host = socket.gethostname()
    try:
        base = _work_dir(flight)
        mission_path = flight.mission.write(base / "missions" / flight.mission.digest)
        gains_path = None
        if flight.gains_toml is not None:
            digest = hashlib.sha256(flight.gains_toml.encode("utf-8")).hexdigest()[:16]
            gains_path = base / "gains" / f"{digest}.toml"
            if not (gains_path.is_file() and gains_path.read_text(encoding="utf-8") == flight.gains_toml):
                write_text_atomically(gains_path, flight.gains_toml)
    except OSError as exc:
        return FlownFlight(flight, None, f"cannot write the flight's files on {host}: {exc}", host, None)
    job = FlightJob(
        mission_path,
        flight.controller,
        flight.seed,
        base / flight.log_subdir,
        "max",
        gains_path,
        controller_ref=flight.controller_ref,
    )
    result = runner(job, cancel)
    summary = result.summary
    if summary is None and result.returncode == FLIGHT_ABORTED and result.log_dir is not None:
        summary = _summary_of_aborted_flight(result.log_dir)
    log_dir = str(result.log_dir) if result.log_dir is not None else None
    return FlownFlight(flight, summary, result.error, host, log_dir)


_process_worker: FlightWorker | None = None


def fly_study_flight_in_process_worker(flight: StudyFlight) -> FlownFlight:
    """``fly_study_flight`` in this process's own warm worker (unless ``warm_workers()`` says no),
    for an engine whose worker processes run one flight at a time (a Ray worker): started at the
    first flight, ended with this process."""
    global _process_worker
    if not warm_workers():
        return fly_study_flight(flight)
    if _process_worker is None:
        _process_worker = FlightWorker()
        atexit.register(_process_worker.close)
    return fly_study_flight(flight, None, _process_worker.run)


def _summary_of_aborted_flight(log_dir: Path) -> dict[str, Any] | None:
    """The summary.json a flight aborted in the air left (geofence left, no touchdown after the
    plan, out of OFFBOARD): ``annpd fly`` prints none then, but the flight flew and did not complete,
    which is a result (``completed`` false), not a flight to fly again."""
    try:
        summary = json.loads((log_dir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary, dict) and summary.get("completed") is False else None


def _work_dir(flight: StudyFlight) -> Path:
    """The study's output folder when this host can write there, else one under its temporary folder."""
    out_dir = Path(flight.out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        if os.access(out_dir, os.W_OK):
            return out_dir
    except OSError:
        pass
    fallback = Path(tempfile.gettempdir()) / "annpd-studies" / flight.study_name
    fallback.mkdir(parents=True, exist_ok=True)
    return fallback


class Engine(ABC):
    """Runs flights somewhere, ``slots`` at a time; flights are queued in the order submitted.

    Use as a context manager (``close`` on the way out). ``submit`` queues a flight; ``wait``
    blocks until at least one flight is done, or ``timeout_s`` has passed, and returns every
    flight done since the last call (empty when nothing is pending or none ended in time);
    ``cancel`` drops the queued flights, stops those in progress and returns once they have
    ended, with every flight that came back: those stopped have no summary, and one that ended
    before it could be stopped, or before ``wait`` returned it, has its own.
    """

    slots: int
    """Flights run at once."""
    where: str
    """One line for the user: where the flights run."""

    @abstractmethod
    def submit(self, flight: StudyFlight) -> None: ...

    @abstractmethod
    def wait(self, timeout_s: float | None = None) -> list[FlownFlight]: ...

    @property
    @abstractmethod
    def pending(self) -> int:
        """Flights submitted and not yet returned by ``wait``."""

    @abstractmethod
    def cancel(self) -> list[FlownFlight]: ...

    @abstractmethod
    def close(self) -> None:
        """Release the engine's resources (its pool, its Ray connection)."""

    def __enter__(self) -> Engine:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        if kind is not None:
            self.cancel()
        self.close()


class LocalEngine(Engine):
    """Flights in child processes of this machine, ``jobs`` at a time (a thread waits on each): one
    warm worker per slot (``warm_workers()``), else a fresh process pair per flight."""

    def __init__(self, jobs: int) -> None:
        self.slots = max(1, jobs)
        warm = warm_workers()
        self.where = f"{self.slots} local {'warm worker' if warm else 'process'}{'s' if self.slots > 1 else ''}"
        self._cancel = threading.Event()
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=self.slots, thread_name_prefix="flight")
        self._running: set[concurrent.futures.Future[FlownFlight]] = set()
        self._queue: deque[StudyFlight] = deque()
        self._workers = [FlightWorker() for _ in range(self.slots)] if warm else []
        self._idle = list(self._workers)  # a flight takes one and gives it back (a slot has one at most)

    def _fly(self, flight: StudyFlight, cancel: threading.Event) -> FlownFlight:
        if not self._workers:
            return fly_study_flight(flight, cancel)
        worker = self._idle.pop()
        try:
            return fly_study_flight(flight, cancel, worker.run)
        finally:
            self._idle.append(worker)

    def submit(self, flight: StudyFlight) -> None:
        self._queue.append(flight)
        self._fill()

    def _fill(self) -> None:
        while self._queue and len(self._running) < self.slots:
            self._running.add(self._pool.submit(self._fly, self._queue.popleft(), self._cancel))

    @property
    def pending(self) -> int:
        return len(self._queue) + len(self._running)

    def wait(self, timeout_s: float | None = None) -> list[FlownFlight]:
        if not self._running:
            return []
        done, _ = concurrent.futures.wait(
            self._running, timeout=timeout_s, return_when=concurrent.futures.FIRST_COMPLETED
        )
        self._running -= done
        self._fill()
        return [future.result() for future in done]

    def cancel(self) -> list[FlownFlight]:
        self._queue.clear()
        self._cancel.set()
        concurrent.futures.wait(self._running)
        flown = [future.result() for future in self._running]
        self._running.clear()
        self._cancel = threading.Event()
        return flown

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        for worker in self._workers:
            worker.close()
