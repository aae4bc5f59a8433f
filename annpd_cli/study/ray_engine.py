"""The Ray engine: one Ray task per flight, on a local Ray instance or an existing cluster.

``--ray auto`` starts a Ray instance on this machine for the run (``ray.init(address="local")``,
whatever ``RAY_ADDRESS`` says) and stops it at the end; ``--ray ADDRESS`` joins a running cluster
(``HOST:PORT`` of its head, or ``ray://HOST:PORT`` for Ray Client) and leaves it running. Each task
asks for one CPU and flies one flight on the node it lands on, in its Ray worker's own warm worker
(``engine.fly_study_flight_in_process_worker``):
the mission and gains texts travel in the task's arguments, the summary comes back with the node's
id (in ``host``: ``HOST/NODE``). A node that can write the study's output folder (a shared file
system, or the head's own node) makes the flight's log folder there; one that cannot makes it in
its temporary folder and sends it back packed with the summary, and the head unpacks it where it
would have been (``runs/...`` in the output folder), so that every log folder ends up on the head.
Every node needs this package installed (``pip install 'annpd[cluster]'``),
and every controller the flights name that is not built in: its package installed there, or its
file at the same absolute path (docs/writing-a-controller.md, "Where it runs").
A task whose worker is lost is retried by Ray (``TASK_RETRIES``); one that still fails comes back
as a flight without a summary.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import io
import logging
import os
import shutil
import socket
import tarfile
from collections import deque
from pathlib import Path
from typing import Any

from annpd_cli.study.engine import Engine, EngineError, FlownFlight, StudyFlight, fly_study_flight_in_process_worker

CLUSTER_EXTRA = "pip install 'annpd[cluster]'"
NODE_ID_CHARS = 12  # of a Ray node id (56 hex digits) in a flight's host: enough to tell nodes apart
TASK_RETRIES = 2  # a lost worker or node: the flight is flown again from the start elsewhere
REACH_TIMEOUT_S = 5.0  # to open a TCP connection to the cluster's address before Ray tries
LOCAL_OBJECT_STORE_BYTES = 200 * 1024 * 1024  # summaries are small: Ray's default (30 % of RAM) is waste


def _import_ray() -> Any:
    """The ``ray`` module (imported by name: annpd installs and type-checks without the extra)."""
    try:
        return importlib.import_module("ray")
    except ImportError:
        raise EngineError(f"--ray needs Ray, the cluster extra: {CLUSTER_EXTRA}") from None


def fly_on_node(flight: StudyFlight) -> FlownFlight:
    """The Ray task: fly ``flight`` on this node (``fly_study_flight_in_process_worker``), name the
    node in ``host``, and pack the log folder when it is not in the output folder (this node could
    not write there); the packed copy here is removed."""
    flown = fly_study_flight_in_process_worker(flight)
    node_id = _import_ray().get_runtime_context().get_node_id()
    flown = dataclasses.replace(flown, host=f"{flown.host}/{node_id[:NODE_ID_CHARS]}")
    if flown.log_dir is None or Path(flown.log_dir).is_relative_to(flight.out_dir):
        return flown
    archive = pack_log_dir(Path(flown.log_dir))
    shutil.rmtree(flown.log_dir, ignore_errors=True)
    return dataclasses.replace(flown, log_archive=archive)


def pack_log_dir(log_dir: Path) -> bytes:
    """``log_dir`` as a gzipped tar archive whose one member is that folder (by its name)."""
    packed = io.BytesIO()
    with tarfile.open(fileobj=packed, mode="w:gz") as archive:
        archive.add(log_dir, arcname=log_dir.name)
    return packed.getvalue()


def unpack_log_dir(flown: FlownFlight) -> FlownFlight:
    """A flight whose log folder came packed: unpacked under the output folder, where a node that
    could write there would have made it; ``log_dir`` names it there. One that cannot be unpacked
    keeps the node's path, with the reason added to its error."""
    if flown.log_archive is None or flown.log_dir is None:
        return flown
    parent = Path(flown.flight.out_dir) / flown.flight.log_subdir
    try:
        parent.mkdir(parents=True, exist_ok=True)
        with tarfile.open(fileobj=io.BytesIO(flown.log_archive), mode="r:gz") as archive:
            archive.extractall(parent, filter="data")
    except (OSError, tarfile.TarError) as exc:
        error = f"{flown.error + '; ' if flown.error else ''}its log folder could not be unpacked: {exc}"
        return dataclasses.replace(flown, log_archive=None, error=error)
    return dataclasses.replace(flown, log_dir=str(parent / Path(flown.log_dir).name), log_archive=None)


class RayAddressError(EngineError, ValueError):
    """A ``--ray`` value that is neither ``auto`` nor a cluster's address (bad input)."""


class ClusterUnreachable(EngineError):
    """The Ray cluster at the address given cannot be reached or joined (its link never came up)."""


def split_address(address: str) -> tuple[str, int]:
    """The host and port of a cluster's address (``HOST:PORT`` or ``ray://HOST:PORT``).

    Raises:
        RayAddressError: not of that form.
    """
    host, colon, port_text = address.removeprefix("ray://").rpartition(":")
    if not colon or not host or not port_text.isdecimal() or not 0 < int(port_text) < 65536:
        raise RayAddressError(f"--ray {address}: use auto, HOST:PORT or ray://HOST:PORT")
    return host.strip("[]"), int(port_text)


def check_reachable(address: str) -> None:
    """Open (and close) a TCP connection to the cluster's ``address`` (``split_address``).

    Raises:
        RayAddressError: not an address.
        ClusterUnreachable: nothing accepts connections there.
    """
    try:
        with socket.create_connection(split_address(address), timeout=REACH_TIMEOUT_S):
            pass
    except OSError as exc:
        raise ClusterUnreachable(f"--ray {address}: no Ray cluster reachable there ({exc.strerror or exc})") from None


class RayEngine(Engine):
    """Flights as Ray tasks, at most ``jobs`` at once (default: the cluster's CPUs)."""

    def __init__(self, address: str, jobs: int | None) -> None:
        ray = _import_ray()
        self._ray = ray
        self._started_here = address == "auto"
        if self._started_here:
            cpus = jobs if jobs is not None else os.cpu_count() or 1
            ray.init(
                address="local",
                num_cpus=cpus,
                include_dashboard=False,
                log_to_driver=False,
                logging_level=logging.WARNING,
                object_store_memory=LOCAL_OBJECT_STORE_BYTES,
            )
        else:
            check_reachable(address)
            try:
                ray.init(address=address, log_to_driver=False, logging_level=logging.WARNING)
            except Exception as exc:  # noqa: BLE001 (Ray raises many kinds; each is one line for the user)
                raise ClusterUnreachable(
                    f"--ray {address}: {(str(exc).strip().splitlines() or [type(exc).__name__])[0]}"
                ) from None
        cluster_cpus = int(ray.cluster_resources().get("CPU", 1))
        self.slots = max(1, jobs if jobs is not None else cluster_cpus)
        nodes = sum(1 for node in ray.nodes() if node.get("Alive"))
        self.where = (
            f"Ray {'started here' if self._started_here else f'at {address}'}: {nodes} node(s), {cluster_cpus} CPU(s), "
            f"{self.slots} flight(s) at once"
        )
        self._remote = ray.remote(num_cpus=1, max_retries=TASK_RETRIES)(fly_on_node)
        self._queue: deque[StudyFlight] = deque()
        self._running: dict[Any, StudyFlight] = {}

    def submit(self, flight: StudyFlight) -> None:
        self._queue.append(flight)
        self._fill()

    def _fill(self) -> None:
        while self._queue and len(self._running) < self.slots:
            flight = self._queue.popleft()
            self._running[self._remote.remote(flight)] = flight

    @property
    def pending(self) -> int:
        return len(self._queue) + len(self._running)

    def wait(self, timeout_s: float | None = None) -> list[FlownFlight]:
        if not self._running:
            return []
        ray = self._ray
        ready, _ = ray.wait(list(self._running), num_returns=1, timeout=timeout_s)
        if not ready:
            return []
        others = [ref for ref in self._running if ref not in ready]
        if others:
            more, _ = ray.wait(others, num_returns=len(others), timeout=0)
            ready += more
        results = []
        for ref in ready:
            flight = self._running.pop(ref)
            try:
                results.append(unpack_log_dir(ray.get(ref)))
            except ray.exceptions.RayError as exc:  # the worker or node was lost, the task failed
                message = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
                results.append(FlownFlight(flight, None, f"Ray: {message}", "?", None))
        self._fill()
        return results

    def cancel(self) -> list[FlownFlight]:
        self._queue.clear()
        ray = self._ray
        for ref in self._running:
            ray.cancel(ref)  # KeyboardInterrupt in the task: run_flight_job stops its child
        flown = []
        for ref in self._running:
            with contextlib.suppress(ray.exceptions.RayError):  # stopped: no result
                flown.append(unpack_log_dir(ray.get(ref)))
        self._running.clear()
        return flown

    def close(self) -> None:
        if self._ray.is_initialized():
            self._ray.shutdown()
